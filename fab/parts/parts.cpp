#include "umbrella/fab/parts/parts.hpp"

#include <cmath>
#include <cstdio>
#include <map>

#include "polygon_ops.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::fab {

using core::Vec2;
using core::Vec3;

const char* to_string(PartKind k) {
  switch (k) {
    case PartKind::PlateTop:
      return "plate-top";
    case PartKind::PlateBottom:
      return "plate-bottom";
    case PartKind::ArmPair:
      return "arm-pair";
    case PartKind::Spacer:
      return "spacer";
  }
  return "?";
}
const char* to_string(MaterialRole m) {
  switch (m) {
    case MaterialRole::Arm:
      return "arm";
    case MaterialRole::Plate:
      return "plate";
    case MaterialRole::Spacer:
      return "spacer";
  }
  return "?";
}

std::string umbrella_label(int u) {
  char b[16];
  std::snprintf(b, sizeof b, "U%03d", u);
  return b;
}
std::string x_label(int ordinal) {
  char b[16];
  std::snprintf(b, sizeof b, "X%03d", ordinal);
  return b;
}

double Part::analytic_volume() const {
  double v = io::area(outline) * thickness();
  for (const auto& p : pockets) v -= p.removed_area_mm2 * p.depth_mm;
  return v;
}

const Part* PartSet::find(const std::string& name) const {
  for (const auto& p : parts)
    if (p.name == name) return &p;
  return nullptr;
}

namespace {

// Tolerance for "vertical" arms and coplanar beams in the rest state, mm.
constexpr double kRestTolerance = 1e-3;
// How far a pocket's machining region runs past an open side, beyond the tool radius, mm.
constexpr double kOpenSideOverrun = 1.0;
// How far a lug reaches into its plate's triangle, mm (a solid overlap, not a touching edge).
constexpr double kLugOverlap = 1.0;

Vec2 xy(const Vec3& v) {
  return {v.x(), v.y()};
}

const core::LeafAttachment& attachment(const core::Joint& j, int segment) {
  for (const auto* leaf : {&j.leaf_a, &j.leaf_b})
    for (const auto& a : *leaf)
      if (a.segment == segment) return a;
  throw GeometryError(str_cat("segment ", segment, " is not attached to its joint"));
}

Vec3 end_point(const core::Design& d, int joint, int segment) {
  return d.joints[joint].position + attachment(d.joints[joint], segment).offset;
}

int other_end(const core::Segment& s, int joint) {
  return s.joints[0] == joint ? s.joints[1] : s.joints[0];
}

// A beam during construction.
struct BeamGeom {
  Beam info;
  Vec3 foot;  // terminal-edge midpoint at the X-joint (beam centreline at z ≈ 0)
  double width = 0;
  double top_hinge_z = 0, bottom_hinge_z = 0;  // design T-joint heights
  Vec3 top_t_pos, bottom_t_pos;                // T-joint (pivot) positions
};

struct ArmFrame {
  Vec3 center, e, normal;  // e: X axis (from beam 1 to beam 2), normal = e × z
};

struct Lug {
  int plate_umbrella;
  bool top;
  Vec2 center;
  Vec2 u, v;
  double hu, hv;
};

struct PlateBuild {
  int umbrella;
  bool top;
  Vec3 center;
  std::vector<const BeamGeom*> attached;
  std::vector<Lug> lugs;
};

class Builder {
 public:
  Builder(const core::Design& d, const ProcessProfile& p, const PartOptions& o) : d_(d), p_(p), o_(o) {}

  PartSet run() {
    p_.validate_for(d_);
    core::validate(d_);
    out_.design_name = d_.name;
    out_.process = p_.process;
    t_ = p_.arm_thickness(d_);
    out_.arm_thickness_mm = t_;
    tool_r_ = p_.process == Process::Cnc ? 0.5 * p_.tool.diameter_mm : 0.0;
    collect_beams();
    build_arm_pairs();
    build_plates();
    if (o_.spacers) build_spacers();
    for (auto& b : beams_) out_.beams.push_back(b.info);
    return std::move(out_);
  }

 private:
  const core::Design& d_;
  const ProcessProfile& p_;
  const PartOptions& o_;
  PartSet out_;
  double t_ = 3, tool_r_ = 0;
  std::vector<BeamGeom> beams_;
  std::map<int, std::vector<int>> beams_of_x_;     // X joint -> beam indices
  std::map<int, std::vector<int>> x_of_umbrella_;  // umbrella -> X joints
  std::map<int, ArmFrame> frames_;                 // X joint -> frame
  std::map<int, int> x_ordinal_;

  double plate_z(int u, bool top) const {
    const auto& um = d_.umbrellas[u];
    return d_.joints[top ? um.top_joint : um.bottom_joint].position.z();
  }

  void collect_beams() {
    int ordinal = 0;
    for (int ji = 0; ji < static_cast<int>(d_.joints.size()); ++ji) {
      const auto& j = d_.joints[ji];
      if (j.kind != core::JointKind::XJoint) continue;
      const std::string xl = x_label(ordinal);
      x_ordinal_[ji] = ordinal++;
      // Gather (leaf, TA, ANB) per leaf; a valence-2 boundary X has TA and ANB on different leaves.
      std::vector<std::pair<int, int>> pairs;
      int ta_lone = -1, anb_lone = -1;
      for (const auto* leaf : {&j.leaf_a, &j.leaf_b}) {
        int ta = -1, anb = -1;
        for (const auto& a : *leaf) {
          const auto& s = d_.segments[a.segment];
          if (s.kind != core::SegmentKind::Arm) continue;
          if (s.label == "TA")
            ta = a.segment;
          else if (s.label == "ANB")
            anb = a.segment;
        }
        if (ta >= 0 && anb >= 0)
          pairs.emplace_back(ta, anb);
        else if (ta >= 0)
          ta_lone = ta;
        else if (anb >= 0)
          anb_lone = anb;
      }
      if (pairs.empty() && ta_lone >= 0 && anb_lone >= 0) pairs.emplace_back(ta_lone, anb_lone);
      UMBRELLA_REQUIRE_AS(GeometryError, !pairs.empty(), xl, " (joint ", ji,
                          "): no TA/ANB beam found on its hinge leaves");
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        BeamGeom b;
        const auto [ta, anb] = pairs[k];
        b.info.part = xl + "/arm-pair";
        b.info.name = xl + "/beam-" + std::to_string(k + 1);
        b.info.x_joint = ji;
        b.info.top_segment = ta;
        b.info.bottom_segment = anb;
        b.info.top_t_joint = other_end(d_.segments[ta], ji);
        b.info.bottom_t_joint = other_end(d_.segments[anb], ji);
        const auto& pt = d_.joints[b.info.top_t_joint];
        const auto& pb = d_.joints[b.info.bottom_t_joint];
        UMBRELLA_REQUIRE_AS(GeometryError, !pt.umbrellas.empty() && !pb.umbrellas.empty(), b.info.name,
                            ": T-joint without an owning umbrella");
        b.info.top_umbrella = pt.umbrellas[0];
        b.info.bottom_umbrella = pb.umbrellas[0];
        b.info.top_rest_length_mm = core::segment_rest_length(d_, ta);
        b.info.bottom_rest_length_mm = core::segment_rest_length(d_, anb);
        b.foot = end_point(d_, ji, ta);
        const Vec3 top = end_point(d_, b.info.top_t_joint, ta);
        const Vec3 bot = end_point(d_, b.info.bottom_t_joint, anb);
        const Vec3 foot_b = end_point(d_, ji, anb);
        const double off = std::max(
            {(xy(top) - xy(b.foot)).norm(), (xy(bot) - xy(b.foot)).norm(), (xy(foot_b) - xy(b.foot)).norm()});
        UMBRELLA_REQUIRE_AS(GeometryError, off < kRestTolerance, b.info.name,
                            ": arms are not vertical in the rest state (", off,
                            " mm off); fabrication needs the zero-energy rest state (method-notes 1.5)");
        b.width = d_.segments[ta].width;
        b.top_hinge_z = top.z();
        b.bottom_hinge_z = bot.z();
        b.top_t_pos = pt.position;
        b.bottom_t_pos = pb.position;
        beams_of_x_[ji].push_back(static_cast<int>(beams_.size()));
        beams_.push_back(b);
      }
      for (int u : j.umbrellas) x_of_umbrella_[u].push_back(ji);
    }
  }

  // Flexure pocket across [x0, x1] × [y0, y1]; open sides are extended for the tool.
  Pocket make_pocket(const std::string& kind, double x0, double y0, double x1, double y1, bool open_x,
                     bool positive_face, const io::Region2& outline) const {
    Pocket pk;
    pk.kind = kind;
    pk.depth_mm = t_ - p_.hinge_thickness_mm;
    pk.from_positive_face = positive_face;
    pk.region.outer = poly::rect(x0, y0, x1, y1);
    const double ext = tool_r_ + kOpenSideOverrun;
    pk.machining_region.outer =
        open_x ? poly::rect(x0 - ext, y0, x1 + ext, y1) : poly::rect(x0, y0 - ext, x1, y1 + ext);
    pk.removed_area_mm2 = poly::intersection_area(pk.machining_region, outline);
    return pk;
  }

  void build_arm_pairs() {
    for (const auto& [xj, idx] : beams_of_x_) {
      const auto& j = d_.joints[xj];
      const std::string xl = x_label(x_ordinal_.at(xj));
      ArmFrame f;
      f.e = Vec3(j.frame.n.x(), j.frame.n.y(), 0);
      UMBRELLA_REQUIRE_AS(GeometryError, f.e.norm() > 0.5, xl, ": X-joint hinge axis is not horizontal");
      f.e.normalize();
      const BeamGeom& b1 = beams_[idx[0]];
      if (idx.size() == 2) {
        const BeamGeom& b2 = beams_[idx[1]];
        if ((b2.foot - b1.foot).dot(f.e) < 0) f.e = -f.e;
        f.center = 0.5 * (b1.foot + b2.foot);
      } else {
        f.center = b1.foot;
      }
      f.center.z() = 0;
      f.normal = f.e.cross(Vec3::UnitZ());
      frames_[xj] = f;

      Part part;
      part.name = xl + "/arm-pair";
      part.kind = PartKind::ArmPair;
      part.material = MaterialRole::Arm;
      part.x_joint = xj;
      part.placement.origin = f.center;
      part.placement.x_axis = f.e;
      part.placement.y_axis = Vec3::UnitZ();
      part.z0 = -0.5 * t_;
      part.z1 = 0.5 * t_;
      const double Tp = p_.plate_thickness_mm;
      std::vector<io::Polygon2> pieces;
      std::vector<double> xs;
      for (int bi : idx) {
        BeamGeom& b = beams_[bi];
        const double plane_off = (b.foot - f.center).dot(f.normal);
        UMBRELLA_REQUIRE_AS(GeometryError, std::abs(plane_off) < kRestTolerance, b.info.name,
                            ": beams of an X-joint are not coplanar (", plane_off, " mm)");
        const double x = (b.foot - f.center).dot(f.e);
        // The beam runs `wall` past the outer plate faces so the clip windows are closed.
        const double y_top = plate_z(b.info.top_umbrella, true) + 0.5 * Tp + p_.slot_wall_mm;
        const double y_bot = plate_z(b.info.bottom_umbrella, false) - 0.5 * Tp - p_.slot_wall_mm;
        b.info.piece_length_mm = y_top - y_bot;
        b.info.foot = b.foot;
        b.info.axis = f.e;
        b.info.normal = f.normal;
        b.info.width_mm = b.width;
        b.info.thickness_mm = t_;
        b.info.z_bottom = y_bot;
        b.info.z_top = y_top;
        pieces.push_back(poly::rect(x - 0.5 * b.width, y_bot, x + 0.5 * b.width, y_top));
        xs.push_back(x);
      }
      const double w = beams_[idx[0]].width;
      const double Lx = p_.x_hinge_length_mm;
      if (idx.size() == 2) {
        UMBRELLA_REQUIRE_AS(GeometryError, xs[1] - xs[0] > w + 1e-6, xl, ": the two beams overlap (spacing ",
                            xs[1] - xs[0], " mm, width ", w, " mm)");
        pieces.push_back(poly::rect(xs[0] + 0.5 * w, -0.5 * Lx, xs[1] - 0.5 * w, 0.5 * Lx));
      }
      auto regions = poly::unite(pieces);
      UMBRELLA_REQUIRE_AS(GeometryError, regions.size() == 1, part.name, ": outline is not one piece (",
                          regions.size(), " regions)");
      part.outline = regions[0];
      add_windows(part, idx, xs);
      // The X flexure stays on the side of the X-joint's hinge axis (the design's pivot side).
      const bool x_web_positive = (j.position - f.center).dot(f.normal) >= 0;
      if (idx.size() == 2)
        part.pockets.push_back(make_pocket("x-hinge", xs[0] + 0.5 * w, -0.5 * Lx, xs[1] - 0.5 * w, 0.5 * Lx,
                                           false, !x_web_positive, part.outline));
      else
        part.pockets.push_back(make_pocket("x-hinge", xs[0] - 0.5 * w, -0.5 * Lx, xs[0] + 0.5 * w, 0.5 * Lx,
                                           true, !x_web_positive, part.outline));
      if (p_.t_hinge_pockets) add_t_pockets(part, idx, xs, f);
      out_.parts.push_back(std::move(part));
    }
  }

  // Windows through each beam at its two plates, for the plates' clip tongues (friction fit),
  // with dogbones in the corners when milled.
  void add_windows(Part& part, const std::vector<int>& idx, const std::vector<double>& xs) const {
    const double Tp = p_.plate_thickness_mm, fit = p_.slot_fit_mm;
    std::vector<io::Polygon2> holes;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const BeamGeom& b = beams_[idx[k]];
      const double hw = 0.5 * (window_width(b.width) + fit), hh = 0.5 * (Tp + fit);
      for (const double yc : {plate_z(b.info.top_umbrella, true), plate_z(b.info.bottom_umbrella, false)}) {
        const io::Polygon2 slot = poly::rect(xs[k] - hw, yc - hh, xs[k] + hw, yc + hh);
        std::vector<io::Polygon2> hole{slot};
        if (p_.process == Process::Cnc && p_.dogbones) {
          const int n = 8;  // octagon: few B-rep faces, still contains the tool circle
          const double rr = tool_r_ / std::cos(M_PI / n);  // polygon circumscribes the tool circle
          const Vec2 sc(xs[k], yc);
          for (const auto& q : slot.points)
            hole.push_back(poly::regular_polygon(q + tool_r_ * (sc - q).normalized(), rr, n));
        }
        for (const auto& h : poly::unite(hole)) holes.push_back(h.outer);
      }
    }
    auto regions = poly::subtract({part.outline}, holes);
    UMBRELLA_REQUIRE_AS(GeometryError, regions.size() == 1 && regions[0].holes.size() == holes.size(),
                        part.name,
                        ": clip windows do not fit inside the beams (slot_wall_mm too large or too small?)");
    part.outline = regions[0];
  }

  void add_t_pockets(Part& part, const std::vector<int>& idx, const std::vector<double>& xs,
                     const ArmFrame& f) {
    const double Tp = p_.plate_thickness_mm, Lt = p_.t_hinge_length_mm, Lx = p_.x_hinge_length_mm;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const BeamGeom& b = beams_[idx[k]];
      const double w = b.width;
      // Centred on the design's T hinge unless that lies inside the plate: then just below it.
      const double top_face =
          plate_z(b.info.top_umbrella, true) - 0.5 * (Tp + std::abs(p_.slot_fit_mm)) - 0.5;
      const double bot_face =
          plate_z(b.info.bottom_umbrella, false) + 0.5 * (Tp + std::abs(p_.slot_fit_mm)) + 0.5;
      const double yt = std::min(b.top_hinge_z, top_face - 0.5 * Lt);
      const double yb = std::max(b.bottom_hinge_z, bot_face + 0.5 * Lt);
      UMBRELLA_REQUIRE_AS(GeometryError, yt - 0.5 * Lt > 0.5 * Lx + 1.0 && yb + 0.5 * Lt < -0.5 * Lx - 1.0,
                          b.info.name, ": arm too short for its T and X flexures");
      const bool top_web_pos = (b.top_t_pos - f.center).dot(f.normal) >= (b.foot - f.center).dot(f.normal);
      const bool bot_web_pos = (b.bottom_t_pos - f.center).dot(f.normal) >= (b.foot - f.center).dot(f.normal);
      part.pockets.push_back(make_pocket("t-hinge", xs[k] - 0.5 * w, yt - 0.5 * Lt, xs[k] + 0.5 * w,
                                         yt + 0.5 * Lt, true, !top_web_pos, part.outline));
      part.pockets.push_back(make_pocket("t-hinge", xs[k] - 0.5 * w, yb - 0.5 * Lt, xs[k] + 0.5 * w,
                                         yb + 0.5 * Lt, true, !bot_web_pos, part.outline));
    }
  }

  // Triangle of the plate, parallel to footprint face u, with inradius r, in plate-local coords.
  io::Polygon2 plate_triangle(int u, double r) const {
    const auto& F = d_.footprint;
    UMBRELLA_REQUIRE_AS(GeometryError, u < static_cast<int>(F.faces.size()), umbrella_label(u),
                        ": the design has no footprint face for this umbrella");
    const auto& f = F.faces[u];
    const Vec2 a = xy(F.vertices[f[0]]), b = xy(F.vertices[f[1]]), c = xy(F.vertices[f[2]]);
    const Vec2 g = (a + b + c) / 3.0;
    const Vec2 ab = (b - a).normalized();
    const double r_fp = std::abs((g - a).x() * ab.y() - (g - a).y() * ab.x());
    io::Polygon2 tri{{(a - g) * (r / r_fp), (b - g) * (r / r_fp), (c - g) * (r / r_fp)}};
    if (io::signed_area(tri) < 0) tri = poly::reversed(tri);
    return tri;
  }

  // Width of the window in a beam that the plate's clip tongue passes through.
  double window_width(double beam_width) const { return beam_width - 2.0 * p_.slot_wall_mm; }

  void build_plates() {
    const double c = p_.clearance_mm, wall = p_.slot_wall_mm;
    std::vector<PlateBuild> plates;
    for (int u = 0; u < static_cast<int>(d_.umbrellas.size()); ++u)
      for (bool top : {true, false}) {
        PlateBuild pb;
        pb.umbrella = u;
        pb.top = top;
        pb.center = d_.joints[top ? d_.umbrellas[u].top_joint : d_.umbrellas[u].bottom_joint].position;
        for (const auto& b : beams_)
          if ((top ? b.info.top_umbrella : b.info.bottom_umbrella) == u) pb.attached.push_back(&b);
        plates.push_back(std::move(pb));
      }
    // Inradius: the design's, reduced to keep clearance to every beam on the umbrella's edges.
    std::vector<double> inradius(plates.size());
    for (std::size_t i = 0; i < plates.size(); ++i) {
      auto& pb = plates[i];
      double r = d_.params.plate_edge * std::sqrt(3.0) / 6.0;
      for (int xj : x_of_umbrella_[pb.umbrella])
        for (int bi : beams_of_x_[xj]) {
          const double dist = std::abs((beams_[bi].foot - pb.center).dot(frames_.at(xj).normal));
          r = std::min(r, dist - 0.5 * t_ - c);
        }
      UMBRELLA_REQUIRE_AS(GeometryError, r > 1.0, umbrella_label(pb.umbrella), "/",
                          pb.top ? "plate-top" : "plate-bottom", ": no room for a plate (inradius ", r,
                          " mm) with clearance_mm ", c);
      inradius[i] = r;
      // Clip tongue: from inside the triangle, through the beam's window, `wall` beyond the beam.
      for (const BeamGeom* b : pb.attached) {
        const ArmFrame& f = frames_.at(b->info.x_joint);
        Lug lug;
        lug.plate_umbrella = pb.umbrella;
        lug.top = pb.top;
        const Vec2 bc = xy(b->foot) - xy(pb.center);
        lug.u = xy(f.e).normalized();
        Vec2 n = xy(f.normal).normalized();
        if (n.dot(bc) < 0) n = -n;  // outward
        lug.v = n;
        const double gap = std::abs(n.dot(bc)) - r;  // triangle edge to beam centreline
        const double v_in = gap + kLugOverlap, v_out = 0.5 * t_ + wall;
        lug.hu = 0.5 * window_width(b->width);
        lug.hv = 0.5 * (v_in + v_out);
        lug.center = bc + n * (0.5 * (v_out - v_in));
        pb.lugs.push_back(lug);
      }
    }
    for (std::size_t i = 0; i < plates.size(); ++i) out_.parts.push_back(make_plate(plates, i, inradius[i]));
  }

  Part make_plate(const std::vector<PlateBuild>& plates, std::size_t i, double r) const {
    const PlateBuild& pb = plates[i];
    const double Tp = p_.plate_thickness_mm, c = p_.clearance_mm;
    Part part;
    part.name = umbrella_label(pb.umbrella) + (pb.top ? "/plate-top" : "/plate-bottom");
    part.kind = pb.top ? PartKind::PlateTop : PartKind::PlateBottom;
    part.material = MaterialRole::Plate;
    part.umbrella = pb.umbrella;
    part.placement.origin = pb.center;
    part.z0 = -0.5 * Tp;
    part.z1 = 0.5 * Tp;
    std::vector<io::Polygon2> pieces{plate_triangle(pb.umbrella, r)};
    for (const auto& lug : pb.lugs)
      pieces.push_back(poly::oriented_rect(lug.center, lug.u, lug.hu, lug.v, lug.hv));
    std::vector<io::Region2> regions = poly::unite(pieces);
    // Notches where a neighbouring plate's tongue tip (at an overlapping height) reaches over.
    std::vector<io::Polygon2> notches;
    const double reach = 4.0 * d_.params.plate_edge + 2.0 * t_;
    for (std::size_t k = 0; k < plates.size(); ++k) {
      if (k == i || plates[k].top != pb.top) continue;
      if ((xy(plates[k].center) - xy(pb.center)).norm() > reach) continue;
      if (std::abs(plates[k].center.z() - pb.center.z()) >= Tp + c) continue;
      for (const auto& lug : plates[k].lugs) {
        const Vec2 cw = lug.center + xy(plates[k].center) - xy(pb.center);
        notches.push_back(poly::oriented_rect(cw, lug.u, lug.hu + c, lug.v, lug.hv + c));
      }
    }
    if (!notches.empty()) regions = poly::subtract(regions, notches);
    UMBRELLA_REQUIRE_AS(GeometryError, regions.size() == 1 && regions[0].holes.empty(), part.name,
                        ": outline is not one simple piece (", regions.size(), " regions)");
    part.outline = regions[0];
    if (p_.spacer_socket_depth_mm > 0) part.pockets.push_back(spacer_socket(part, pb.top, r));
    return part;
  }

  // The round socket that locates the spacer's end, in the plate's inner face (the bottom face of
  // a top plate), centred on the plate centre where the spacer stands. Round, not hexagonal: a
  // milling tool leaves round inside corners anyway, and the spacer may turn in it.
  Pocket spacer_socket(const Part& plate, bool top, double inradius) const {
    const double R = socket_radius();
    UMBRELLA_REQUIRE_AS(GeometryError, R + p_.slot_wall_mm <= inradius, plate.name,
                        ": no room for the spacer ", "socket (radius ", R, " mm, ", p_.slot_wall_mm,
                        " mm wall) in a plate of inradius ", inradius, " mm");
    Pocket pk;
    pk.kind = "spacer-socket";
    pk.region.outer = poly::regular_polygon(Vec2::Zero(), R, 48);
    pk.machining_region = pk.region;
    pk.depth_mm = p_.spacer_socket_depth_mm;
    pk.from_positive_face = !top;
    pk.removed_area_mm2 = io::area(pk.region);
    return pk;
  }
  // Circumscribes the hexagonal spacer (corner radius = across-flats / √3) with the clearance,
  // the 48-gon's flats included.
  double socket_radius() const {
    return (p_.spacer_width_mm / std::sqrt(3.0) + p_.spacer_socket_clearance_mm) /
           std::cos(std::acos(-1.0) / 48);
  }

  void build_spacers() {
    const double Tp = p_.plate_thickness_mm;
    const double s = d_.params.target_spacing();
    const double L = s - Tp;
    UMBRELLA_REQUIRE(L > 0, "target spacing s = ", s, " mm leaves no room for a spacer between plates ", Tp,
                     " mm thick (plate_thickness_mm)");
    // Its ends sit in the plates' sockets, when there are any.
    const double d = p_.spacer_socket_depth_mm;
    out_.spacer_length_mm = L + 2 * d;
    for (int u = 0; u < static_cast<int>(d_.umbrellas.size()); ++u) {
      const double H = plate_z(u, true) - plate_z(u, false);
      UMBRELLA_REQUIRE_AS(GeometryError, L + d < H - Tp, umbrella_label(u), "/spacer: longer (", L + d,
                          " mm above the bottom plate) than the rest-state gap between the plates (", H - Tp,
                          " mm)");
      Part part;
      part.name = umbrella_label(u) + "/spacer";
      part.kind = PartKind::Spacer;
      part.material = MaterialRole::Spacer;
      part.umbrella = u;
      const Vec3 c = d_.joints[d_.umbrellas[u].bottom_joint].position;
      part.placement.origin = c + Vec3(0, 0, 0.5 * Tp - d);
      part.z0 = 0;
      part.z1 = L + 2 * d;
      part.outline.outer = poly::regular_polygon(Vec2::Zero(), p_.spacer_width_mm / std::sqrt(3.0), 6);
      out_.parts.push_back(std::move(part));
    }
  }
};

}  // namespace

PartSet build_parts(const core::Design& d, const ProcessProfile& profile, const PartOptions& options) {
  PartSet set = Builder(d, profile, options).run();
  // Milled parts carry their engraved ID a tool radius clear of what the tool cuts.
  if (profile.process == Process::Cnc) label_parts(set, 0.5 * profile.tool.diameter_mm);
  return set;
}

std::vector<io::Solid> build_solids(const PartSet& set) {
  std::vector<io::Solid> out;
  out.reserve(set.parts.size());
  for (const auto& p : set.parts) {
    io::Solid s = io::extrude(p.outline, p.placement, p.z0, p.z1, p.name);
    std::vector<io::Solid> tools;
    for (const auto& pk : p.pockets) {
      // The cutter prism overshoots the open face by 1 mm so no face of the cut is coplanar.
      const double z0 = pk.from_positive_face ? p.z1 - pk.depth_mm : p.z0 - 1.0;
      const double z1 = pk.from_positive_face ? p.z1 + 1.0 : p.z0 + pk.depth_mm;
      tools.push_back(
          io::extrude(pk.machining_region, p.placement, z0, z1, p.name + " " + pk.kind + " pocket"));
    }
    s = io::subtract(s, tools, p.name);
    UMBRELLA_REQUIRE_AS(GeometryError, s.valid(), p.name, ": invalid solid (BRepCheck_Analyzer)");
    out.push_back(std::move(s));
  }
  return out;
}

const MaterialSpec& material_of(const ProcessProfile& prof, const Part& p) {
  switch (p.material) {
    case MaterialRole::Arm:
      return prof.arm_material;
    case MaterialRole::Plate:
      return prof.plate_material;
    default:
      return prof.spacer_material;
  }
}

}  // namespace umbrella::fab
