#include "umbrella/design/topology.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

#include "umbrella/core/error.hpp"
#include "umbrella/design/grid.hpp"
#include "umbrella/design/heights.hpp"

namespace umbrella::design {
using core::Joint;
using core::JointKind;
using core::Segment;
using core::SegmentKind;
using core::Vec2;
using core::Vec3;

const char* to_string(BoundaryArms b) {
  return b == BoundaryArms::Keep ? "keep" : "drop";
}

BoundaryArms boundary_arms_from_string(const std::string& s) {
  if (s == "keep") return BoundaryArms::Keep;
  if (s == "drop") return BoundaryArms::Drop;
  throw InvalidInput(str_cat("unknown boundary-arms policy \"", s, "\" (expected keep or drop)"));
}

std::vector<bool> checkerboard_flips(const std::vector<std::array<int, 3>>& faces,
                                     const std::vector<double>& sigma) {
  const int n = static_cast<int>(faces.size());
  UMBRELLA_REQUIRE(sigma.size() == faces.size(), "checkerboard: ", sigma.size(), " scale factors for ", n,
                   " cells");
  std::vector<std::vector<int>> nb(n);
  for (const auto& p : grid_adjacency(faces).neighbours) {
    nb[p[0]].push_back(p[1]);
    nb[p[1]].push_back(p[0]);
  }
  std::vector<int> colour(n, -1);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  // Seeding each group at its smallest σ (AUM get_checkerboard) fixes which colour is "flipped".
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sigma[a] < sigma[b]; });
  for (int s : order) {
    if (colour[s] >= 0) continue;
    colour[s] = 1;
    std::queue<int> q;
    q.push(s);
    while (!q.empty()) {
      const int c = q.front();
      q.pop();
      for (int d : nb[c]) {
        if (colour[d] < 0) {
          colour[d] = 1 - colour[c];
          q.push(d);
        } else if (colour[d] == colour[c]) {
          throw InvalidInput(
              str_cat("footprint cells ", c, " and ", d,
                      " are neighbours of the same checkerboard colour: the grid is not 2-colourable"));
        }
      }
    }
  }
  std::vector<bool> flips(n);
  for (int i = 0; i < n; ++i) flips[i] = colour[i] == 1;
  return flips;
}

namespace {

Vec3 lift3(const Vec2& v) {
  return {v.x(), v.y(), 0.0};
}

struct EdgeFrame {
  Vec2 mid, nu, tau;  // footprint edge midpoint, outward normal, counter-clockwise direction
};

struct Builder {
  const TopologyInput& in;
  const core::DesignParameters& p;
  core::Design d;
  int nu = 0;
  double pivot = 1, R = 0, r = 0;
  std::vector<Vec2> centre;
  std::vector<std::array<EdgeFrame, 3>> edges;
  std::vector<std::array<int, 3>> pt, pb, pt_rod, pb_rod;  // joint / plate-rod indices per (u, k)
  std::vector<bool> flip;

  Builder(const TopologyInput& i, const core::DesignParameters& pp) : in(i), p(pp) {}

  void check_input() {
    nu = static_cast<int>(in.footprint.faces.size());
    UMBRELLA_REQUIRE(nu > 0, "footprint has no cells");
    UMBRELLA_REQUIRE(in.top_heights.size() == static_cast<std::size_t>(nu) &&
                         in.bottom_heights.size() == static_cast<std::size_t>(nu) &&
                         in.scale_factors.size() == static_cast<std::size_t>(nu),
                     "topology: expected ", nu, " top heights, bottom heights and scale factors, got ",
                     in.top_heights.size(), ", ", in.bottom_heights.size(), " and ", in.scale_factors.size());
    const double L = rest_footprint_edge(p);
    const int nv = static_cast<int>(in.footprint.vertices.size());
    for (int u = 0; u < nu; ++u) {
      const auto& f = in.footprint.faces[u];
      for (int v : f)
        UMBRELLA_REQUIRE(v >= 0 && v < nv, "footprint face ", u, " names vertex ", v, " of ", nv);
      const Vec2 a = in.footprint.vertices[f[0]].head<2>(), b = in.footprint.vertices[f[1]].head<2>(),
                 c = in.footprint.vertices[f[2]].head<2>();
      const double area = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
      UMBRELLA_REQUIRE(area > 0, "footprint face ", u, " is not counter-clockwise");
      for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
        UMBRELLA_REQUIRE(
            std::abs((y - x).norm() - L) < 1e-6 * L, "footprint face ", u, " has an edge of ", (y - x).norm(),
            " mm; the rest footprint edge must be m + 2√3·margin (+ √3·t with pivots) = ", L, " mm");
      const double min_h = p.pivots ? p.thickness : 0.0;
      UMBRELLA_REQUIRE(in.top_heights[u] > min_h && in.bottom_heights[u] > min_h, "umbrella ", u,
                       ": heights (", in.top_heights[u], ", ", in.bottom_heights[u], ") mm must exceed ",
                       min_h, " mm");
    }
  }

  void frames() {
    pivot = p.pivots ? 1.0 : 0.0;
    const double L = rest_footprint_edge(p);
    R = L * std::sqrt(3.0) / 6.0;
    r = R - pivot * 0.5 * p.thickness;  // = m√3/6 + margin: the plate-side hinge line
    centre.resize(nu);
    edges.resize(nu);
    for (int u = 0; u < nu; ++u) {
      const auto& f = in.footprint.faces[u];
      Vec2 v[3];
      for (int k = 0; k < 3; ++k) v[k] = in.footprint.vertices[f[k]].head<2>();
      centre[u] = (v[0] + v[1] + v[2]) / 3.0;
      for (int k = 0; k < 3; ++k) {
        const Vec2 dir = (v[(k + 1) % 3] - v[k]).normalized();
        edges[u][k] = {0.5 * (v[k] + v[(k + 1) % 3]), Vec2(dir.y(), -dir.x()), dir};
      }
    }
  }

  int add_joint(JointKind kind, const char* label, const Vec3& pos, const Vec3& b, const Vec3& n,
                std::vector<int> umbrellas) {
    Joint j;
    j.kind = kind;
    j.label = label;
    j.position = pos;
    j.frame.b = b;
    j.frame.n = n;
    j.umbrellas = std::move(umbrellas);
    if (kind == JointKind::TJoint || kind == JointKind::PlateEdgeRigid) j.bounds = {0.0, M_PI / 2};
    if (kind == JointKind::XJoint) j.bounds = {0.0, M_PI};
    d.joints.push_back(std::move(j));
    return static_cast<int>(d.joints.size()) - 1;
  }

  int add_segment(SegmentKind kind, const char* label, int j0, int j1, const Vec3& normal) {
    Segment s;
    s.kind = kind;
    s.label = label;
    s.joints = {j0, j1};
    s.normal = normal;
    s.width = p.width;
    s.thickness = p.thickness;
    s.material = kind == SegmentKind::Arm ? 0 : 1;
    d.segments.push_back(std::move(s));
    return static_cast<int>(d.segments.size()) - 1;
  }

  void plates(const std::map<std::pair<int, int>, int>& neighbour_of) {
    pt.resize(nu);
    pb.resize(nu);
    pt_rod.resize(nu);
    pb_rod.resize(nu);
    d.umbrellas.resize(nu);
    const double t2 = 0.5 * p.thickness * pivot;
    const double a = p.arm_plate_edge_offset;
    for (int u = 0; u < nu; ++u) {
      const double Ht = in.top_heights[u], Hb = in.bottom_heights[u];
      auto& um = d.umbrellas[u];
      um.top_height = Ht;
      um.bottom_height = Hb;
      um.scale_factor = in.scale_factors[u];
      um.flip = flip[u];
      const Vec3 c3(centre[u].x(), centre[u].y(), 0.0);
      for (int top = 1; top >= 0; --top) {
        const double zc = top ? Ht : -Hb;
        const int oc = add_joint(JointKind::PlateCenter, top ? "OT" : "OB", c3 + Vec3(0, 0, zc),
                                 Vec3::UnitX(), top ? Vec3::UnitZ() : Vec3(-Vec3::UnitZ()), {u});
        (top ? um.top_joint : um.bottom_joint) = oc;
        for (int k = 0; k < 3; ++k) {
          const EdgeFrame& e = edges[u][k];
          auto it = neighbour_of.find({u, k});
          const bool neighbour = it != neighbour_of.end();
          const bool arm = neighbour || in.boundary_arms == BoundaryArms::Keep;
          const double side = top ? 1.0 : -1.0;  // PT shifted +a·τ, PB −a·τ
          const Vec2 xy = centre[u] + (arm ? r : R) * e.nu + side * a * e.tau;
          const double z = side * ((top ? Ht : Hb) - (arm ? t2 : 0.0));
          std::vector<int> uid{u};
          if (neighbour) uid.push_back(it->second);
          const int j = add_joint(arm ? JointKind::TJoint : JointKind::PlateEdgeRigid, top ? "PT" : "PB",
                                  Vec3(xy.x(), xy.y(), z), Vec3(0, 0, -side), -side * lift3(e.tau), uid);
          const int s = add_segment(SegmentKind::Plate, top ? "PT" : "PB", oc, j, side * Vec3::UnitZ());
          d.joints[oc].leaf_a.push_back({s, Vec3::Zero()});
          d.joints[j].leaf_a.push_back({s, Vec3(0, 0, arm ? side * t2 : 0.0)});
          (top ? pt : pb)[u][k] = j;
          (top ? pt_rod : pb_rod)[u][k] = s;
        }
      }
      if (in.lift) um.plate_target = in.lift(centre[u]);
    }
  }

  /// Attaches an arm segment to the leaf B of a plate-edge T-joint of umbrella u, edge k.
  void attach_to_plate(int joint, int segment, int u, int k) {
    d.joints[joint].leaf_b.push_back({segment, pivot * 0.5 * p.thickness * lift3(edges[u][k].nu)});
  }

  void x_joint(int u1, int k1, int u2, int k2) {
    const EdgeFrame& e1 = edges[u1][k1];
    const EdgeFrame& e2 = edges[u2][k2];
    const Vec2 unflipped_nu = flip[u1] ? e2.nu : e1.nu;  // points towards the flipped umbrella
    const Vec3 e = lift3(e1.mid);
    const Vec3 x = e + pivot * 0.5 * p.thickness * lift3(unflipped_nu);
    const Vec3 tau1 = lift3(e1.tau);
    const int xj = add_joint(JointKind::XJoint, "AAM", x, -Vec3::UnitZ(), tau1, {u1, u2});
    const int ta1 = add_segment(SegmentKind::Arm, "TA", pt[u1][k1], xj, lift3(e1.nu));
    const int anb1 = add_segment(SegmentKind::Arm, "ANB", xj, pb[u2][k2], lift3(e1.nu));
    const int ta2 = add_segment(SegmentKind::Arm, "TA", pt[u2][k2], xj, lift3(e2.nu));
    const int anb2 = add_segment(SegmentKind::Arm, "ANB", xj, pb[u1][k1], lift3(e2.nu));
    const Vec3 off_a = e + p.arm_joint_offset * tau1 - x, off_b = e - p.arm_joint_offset * tau1 - x;
    auto& j = d.joints[xj];
    j.leaf_a = {{ta1, off_a}, {anb1, off_a}};
    j.leaf_b = {{ta2, off_b}, {anb2, off_b}};
    if (in.lift) j.target = in.lift(e1.mid);
    attach_to_plate(pt[u1][k1], ta1, u1, k1);
    attach_to_plate(pb[u2][k2], anb1, u2, k2);
    attach_to_plate(pt[u2][k2], ta2, u2, k2);
    attach_to_plate(pb[u1][k1], anb2, u1, k1);
  }

  void boundary_arm(int u, int k) {
    const EdgeFrame& ef = edges[u][k];
    const Vec3 e = lift3(ef.mid);
    const Vec3 x = e + (flip[u] ? -1.0 : 1.0) * pivot * 0.5 * p.thickness * lift3(ef.nu);
    const Vec3 tau = lift3(ef.tau);
    const int xj = add_joint(JointKind::XJoint, "AAM", x, -Vec3::UnitZ(), tau, {u});
    const int ta = add_segment(SegmentKind::Arm, "TA", pt[u][k], xj, lift3(ef.nu));
    const int anb = add_segment(SegmentKind::Arm, "ANB", xj, pb[u][k], lift3(ef.nu));
    auto& j = d.joints[xj];
    j.leaf_a = {{ta, e + p.arm_joint_offset * tau - x}};
    j.leaf_b = {{anb, e - p.arm_joint_offset * tau - x}};
    j.boundary = true;
    if (in.lift) {
      j.target = in.lift(ef.mid);
      if (!d.umbrellas[u].boundary_target) d.umbrellas[u].boundary_target = j.target;
    }
    attach_to_plate(pt[u][k], ta, u, k);
    attach_to_plate(pb[u][k], anb, u, k);
  }
};

}  // namespace

core::Design build_topology(const TopologyInput& input, const core::DesignParameters& params,
                            const std::string& name) {
  Builder b(input, params);
  b.check_input();
  b.frames();
  b.flip = checkerboard_flips(input.footprint.faces, input.scale_factors);
  // Edge adjacency: (u, k) -> neighbour umbrella, and the matching local edge.
  std::map<std::pair<int, int>, std::pair<int, int>> twin;
  std::map<std::pair<int, int>, std::pair<int, int>> by_edge;
  for (int u = 0; u < b.nu; ++u)
    for (int k = 0; k < 3; ++k) {
      const auto& f = input.footprint.faces[u];
      const int v0 = f[k], v1 = f[(k + 1) % 3];
      auto it = by_edge.find({v1, v0});
      if (it != by_edge.end()) {
        twin[{u, k}] = it->second;
        twin[it->second] = {u, k};
      }
      UMBRELLA_REQUIRE(by_edge.emplace(std::make_pair(v0, v1), std::make_pair(u, k)).second,
                       "footprint edge (", v0, ", ", v1, ") is used twice in the same direction (cell ", u,
                       ")");
    }
  std::map<std::pair<int, int>, int> neighbour_of;
  for (const auto& [uk, vk] : twin) neighbour_of[uk] = vk.first;

  b.d.name = name;
  b.d.source = {"design", name, 0.0};
  b.d.params = params;
  b.d.materials = {{"arm-polypropylene", 1400.0, 0.35, 905.0}, {"plate-stiff", 14000.0, 0.35, 1180.0}};
  b.plates(neighbour_of);
  for (const auto& [uk, vk] : twin) {
    const int u1 = std::max(uk.first, vk.first);
    if (uk.first != u1) continue;  // each shared edge once, from the larger index (uid[0])
    b.x_joint(uk.first, uk.second, vk.first, vk.second);
  }
  if (input.boundary_arms == BoundaryArms::Keep)
    for (int u = 0; u < b.nu; ++u)
      for (int k = 0; k < 3; ++k)
        if (!neighbour_of.count({u, k})) b.boundary_arm(u, k);
  b.d.footprint = input.footprint;
  for (auto& v : b.d.footprint.vertices) v.z() = 0.0;
  return std::move(b.d);
}

}  // namespace umbrella::design
