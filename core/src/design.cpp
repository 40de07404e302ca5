#include "umbrella/core/design.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "umbrella/core/error.hpp"

namespace umbrella::core {

const char* to_string(JointKind k) {
  switch (k) {
    case JointKind::PlateCenter:
      return "plate_center";
    case JointKind::PlateEdgeRigid:
      return "plate_edge_rigid";
    case JointKind::TJoint:
      return "t_joint";
    case JointKind::XJoint:
      return "x_joint";
  }
  return "?";
}

JointKind joint_kind_from_string(const std::string& s) {
  if (s == "plate_center") return JointKind::PlateCenter;
  if (s == "plate_edge_rigid") return JointKind::PlateEdgeRigid;
  if (s == "t_joint") return JointKind::TJoint;
  if (s == "x_joint") return JointKind::XJoint;
  throw InvalidInput(str_cat("unknown joint kind \"", s,
                             "\" (expected plate_center, plate_edge_rigid, t_joint or x_joint)"));
}

const char* to_string(SegmentKind k) {
  return k == SegmentKind::Arm ? "arm" : "plate";
}

SegmentKind segment_kind_from_string(const std::string& s) {
  if (s == "arm") return SegmentKind::Arm;
  if (s == "plate") return SegmentKind::Plate;
  throw InvalidInput(str_cat("unknown segment kind \"", s, "\" (expected arm or plate)"));
}

double Design::rest_bbox_diagonal() const {
  BoundingBox b;
  for (const auto& j : joints) b.extend(j.position);
  return b.diagonal();
}

double Design::target_bbox_diagonal() const {
  return bounding_box(target.vertices).diagonal();
}

std::vector<std::array<int, 2>> Design::umbrella_connectivity() const {
  std::set<std::array<int, 2>> pairs;
  for (const auto& j : joints) {
    if (j.kind != JointKind::XJoint || j.umbrellas.size() != 2) continue;
    const int a = std::min(j.umbrellas[0], j.umbrellas[1]);
    const int b = std::max(j.umbrellas[0], j.umbrellas[1]);
    if (a != b) pairs.insert({a, b});
  }
  return {pairs.begin(), pairs.end()};
}

std::size_t Design::count(JointKind k) const {
  return static_cast<std::size_t>(
      std::count_if(joints.begin(), joints.end(), [k](const Joint& j) { return j.kind == k; }));
}
std::size_t Design::count(SegmentKind k) const {
  return static_cast<std::size_t>(
      std::count_if(segments.begin(), segments.end(), [k](const Segment& s) { return s.kind == k; }));
}

namespace {
void require_finite(const Vec3& v, const std::string& what) {
  UMBRELLA_REQUIRE(v.allFinite(), what, ": not a finite vector");
}
void require_unit(const Vec3& v, const std::string& what) {
  require_finite(v, what);
  UMBRELLA_REQUIRE(std::abs(v.norm() - 1.0) < 1e-6, what, ": expected a unit vector, length is ", v.norm());
}
}  // namespace

void validate(const Design& d) {
  const int nj = static_cast<int>(d.joints.size());
  const int ns = static_cast<int>(d.segments.size());
  const int nu = static_cast<int>(d.umbrellas.size());
  const int nm = static_cast<int>(d.materials.size());
  UMBRELLA_REQUIRE(nj > 0, "design has no joints");
  UMBRELLA_REQUIRE(ns > 0, "design has no segments");
  UMBRELLA_REQUIRE(nm > 0, "design has no materials");
  const auto& p = d.params;
  UMBRELLA_REQUIRE(std::isfinite(p.thickness) && p.thickness > 0, "params.thickness must be > 0 mm");
  UMBRELLA_REQUIRE(std::isfinite(p.width) && p.width > 0, "params.width must be > 0 mm");
  UMBRELLA_REQUIRE(std::isfinite(p.plate_edge) && p.plate_edge > 0, "params.plate_edge must be > 0 mm");
  UMBRELLA_REQUIRE(std::isfinite(p.target_spacing_factor) && p.target_spacing_factor > 0,
                   "params.target_spacing_factor must be > 0");
  for (int m = 0; m < nm; ++m) {
    const auto& mat = d.materials[m];
    UMBRELLA_REQUIRE(std::isfinite(mat.young_modulus) && mat.young_modulus > 0, "materials[", m,
                     "].young_modulus_mpa must be > 0");
    UMBRELLA_REQUIRE(std::isfinite(mat.poisson_ratio) && mat.poisson_ratio > -1 && mat.poisson_ratio < 0.5,
                     "materials[", m, "].poisson_ratio must lie in (-1, 0.5)");
    UMBRELLA_REQUIRE(std::isfinite(mat.density) && mat.density >= 0, "materials[", m,
                     "].density must be >= 0");
  }
  // Segment ends first, so that a segment naming a missing joint is reported as such (and not as
  // a joint listing a segment whose ends do not match).
  for (int s = 0; s < ns; ++s)
    for (int e = 0; e < 2; ++e)
      UMBRELLA_REQUIRE(d.segments[s].joints[e] >= 0 && d.segments[s].joints[e] < nj, "segments[", s,
                       "].joints names joint ", d.segments[s].joints[e], " but the design has ", nj);
  std::vector<int> attached(ns, 0);
  for (int i = 0; i < nj; ++i) {
    const auto& j = d.joints[i];
    const std::string w = str_cat("joints[", i, "]");
    require_finite(j.position, w + ".position");
    require_unit(j.frame.b, w + ".bisector");
    require_unit(j.frame.n, w + ".normal");
    UMBRELLA_REQUIRE(std::abs(j.frame.b.dot(j.frame.n)) < 1e-6, w,
                     ": normal is not perpendicular to bisector");
    UMBRELLA_REQUIRE(std::isfinite(j.alpha), w, ".alpha is not finite");
    UMBRELLA_REQUIRE(j.valence() > 0, w, ": no segment attached");
    for (int u : j.umbrellas)
      UMBRELLA_REQUIRE(u >= 0 && u < nu, w, ".umbrellas names umbrella ", u, " but the design has ", nu);
    if (j.rigid()) UMBRELLA_REQUIRE(j.leaf_b.empty(), w, ": a rigid joint has segments on leaf B");
    if (!j.rigid()) {
      UMBRELLA_REQUIRE(!j.leaf_a.empty() && !j.leaf_b.empty(), w, ": a hinge needs segments on both leaves");
      UMBRELLA_REQUIRE(std::isfinite(j.bounds.lo) && std::isfinite(j.bounds.hi) && j.bounds.lo < j.bounds.hi,
                       w, ".angle_bounds must be finite with lo < hi");
    }
    if (j.target) require_finite(*j.target, w + ".target");
    for (int leaf = 0; leaf < 2; ++leaf) {
      const auto& atts = leaf == 0 ? j.leaf_a : j.leaf_b;
      for (std::size_t k = 0; k < atts.size(); ++k) {
        const auto& a = atts[k];
        UMBRELLA_REQUIRE(a.segment >= 0 && a.segment < ns, w, leaf == 0 ? ".segments_a[" : ".segments_b[", k,
                         "] names segment ", a.segment, " but the design has ", ns);
        require_finite(a.offset, str_cat(w, ".offsets[", k, "]"));
        const auto& s = d.segments[a.segment];
        UMBRELLA_REQUIRE(s.joints[0] == i || s.joints[1] == i, w, " lists segment ", a.segment,
                         " whose ends are joints ", s.joints[0], " and ", s.joints[1]);
        ++attached[a.segment];
      }
    }
  }
  for (int s = 0; s < ns; ++s) {
    const auto& seg = d.segments[s];
    const std::string w = str_cat("segments[", s, "]");
    for (int e = 0; e < 2; ++e)
      UMBRELLA_REQUIRE(seg.joints[e] >= 0 && seg.joints[e] < nj, w, ".joints names joint ", seg.joints[e],
                       " but the design has ", nj);
    UMBRELLA_REQUIRE(seg.joints[0] != seg.joints[1], w, ": both ends are joint ", seg.joints[0]);
    UMBRELLA_REQUIRE(attached[s] == 2, w, ": attached to ", attached[s], " joint leaves (expected 2)");
    require_unit(seg.normal, w + ".normal");
    UMBRELLA_REQUIRE(std::isfinite(seg.width) && seg.width > 0, w, ".width must be > 0");
    UMBRELLA_REQUIRE(std::isfinite(seg.thickness) && seg.thickness > 0, w, ".thickness must be > 0");
    UMBRELLA_REQUIRE(seg.material >= 0 && seg.material < nm, w, ".material names material ", seg.material);
  }
  for (int u = 0; u < nu; ++u) {
    const auto& um = d.umbrellas[u];
    const std::string w = str_cat("umbrellas[", u, "]");
    for (int jj : {um.top_joint, um.bottom_joint}) {
      UMBRELLA_REQUIRE(jj >= 0 && jj < nj, w, " names joint ", jj, " but the design has ", nj);
      UMBRELLA_REQUIRE(d.joints[jj].kind == JointKind::PlateCenter, w, ": joint ", jj,
                       " is not a plate centre");
    }
    UMBRELLA_REQUIRE(std::isfinite(um.top_height) && std::isfinite(um.bottom_height) && um.top_height > 0 &&
                         um.bottom_height > 0,
                     w, ": heights must be finite and > 0");
    UMBRELLA_REQUIRE(std::isfinite(um.scale_factor) && um.scale_factor > 0, w, ".scale_factor must be > 0");
    if (um.plate_target) require_finite(*um.plate_target, w + ".plate_target");
  }
  for (std::size_t i = 0; i < d.target.vertices.size(); ++i)
    require_finite(d.target.vertices[i], str_cat("target.vertices[", i, "]"));
  const int ntv = static_cast<int>(d.target.vertices.size());
  for (std::size_t f = 0; f < d.target.faces.size(); ++f)
    for (int v : d.target.faces[f])
      UMBRELLA_REQUIRE(v >= 0 && v < ntv, "target.faces[", f, "] names vertex ", v, " of ", ntv);
}

RestHeights measured_heights(const Design& d, int u) {
  const auto& um = d.umbrellas.at(u);
  return {d.joints.at(um.top_joint).position.z(), -d.joints.at(um.bottom_joint).position.z()};
}

double segment_rest_length(const Design& d, int s) {
  const auto& seg = d.segments.at(s);
  Vec3 ends[2];
  for (int e = 0; e < 2; ++e) {
    const auto& j = d.joints[seg.joints[e]];
    bool found = false;
    for (const auto* leaf : {&j.leaf_a, &j.leaf_b})
      for (const auto& a : *leaf)
        if (a.segment == s) {
          ends[e] = j.position + a.offset;
          found = true;
        }
    UMBRELLA_REQUIRE(found, "segment ", s, " is not attached to its joint ", seg.joints[e]);
  }
  return (ends[1] - ends[0]).norm();
}

void set_heights(Design& d, const std::vector<double>& top, const std::vector<double>& bottom) {
  const std::size_t nu = d.umbrellas.size();
  UMBRELLA_REQUIRE(top.size() == nu && bottom.size() == nu, "set_heights: expected ", nu,
                   " top and bottom heights, got ", top.size(), " and ", bottom.size());
  // Check every height before changing anything: a refused call leaves the design as it was.
  const double min_h = d.params.pivots ? d.params.thickness : 0.5 * d.params.thickness;
  for (std::size_t u = 0; u < nu; ++u) {
    UMBRELLA_REQUIRE(std::isfinite(top[u]) && std::isfinite(bottom[u]), "umbrella ", u,
                     ": height is not finite");
    UMBRELLA_REQUIRE(top[u] > min_h && bottom[u] > min_h, "umbrella ", u, ": heights (", top[u], ", ",
                     bottom[u], ") mm must exceed ", min_h, " mm");
  }
  // Each plate-centre joint and the plate-edge joints of its plate move rigidly in z.
  std::vector<double> shift(d.joints.size(), 0.0);
  for (std::size_t u = 0; u < nu; ++u) {
    auto& um = d.umbrellas[u];
    const RestHeights h = measured_heights(d, static_cast<int>(u));
    const double dt = top[u] - h.top, db = -(bottom[u] - h.bottom);
    for (int c : {um.top_joint, um.bottom_joint}) {
      const double dz = c == um.top_joint ? dt : db;
      shift[c] = dz;
      for (const auto& a : d.joints[c].leaf_a) {
        const auto& seg = d.segments[a.segment];
        const int other = seg.joints[0] == c ? seg.joints[1] : seg.joints[0];
        shift[other] = dz;  // plate-edge joint of this plate
      }
    }
    um.top_height = top[u];
    um.bottom_height = bottom[u];
  }
  for (std::size_t i = 0; i < d.joints.size(); ++i) d.joints[i].position.z() += shift[i];
}

}  // namespace umbrella::core
