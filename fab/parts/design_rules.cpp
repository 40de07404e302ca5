#include "umbrella/fab/parts/design_rules.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "polygon_ops.hpp"

namespace umbrella::fab {

using core::Vec2;

int DesignRuleReport::failures() const {
  return static_cast<int>(
      std::count_if(checks.begin(), checks.end(), [](const RuleCheck& c) { return !c.pass; }));
}

nlohmann::json DesignRuleReport::to_json() const {
  nlohmann::json j = {{"units", "mm"}, {"tolerance_mm", tolerance_mm}, {"failures", failures()}};
  j["checks"] = nlohmann::json::array();
  for (const auto& c : checks)
    j["checks"].push_back({{"part", c.part},
                           {"rule", c.rule},
                           {"measured_mm", c.measured_mm},
                           {"min_mm", c.limit_lo_mm},
                           {"max_mm", c.limit_hi_mm},
                           {"against", c.against},
                           {"pass", c.pass}});
  return j;
}

namespace {

io::Polygon2 world_outline(const Part& p) {
  io::Polygon2 w;
  for (const auto& q : p.outline.outer.points) {
    const core::Vec3 x = p.placement.to_world(q, 0);
    w.points.emplace_back(x.x(), x.y());
  }
  return w;
}

io::Polygon2 beam_section(const Beam& b) {
  const Vec2 c(b.foot.x(), b.foot.y());
  return poly::oriented_rect(c, Vec2(b.axis.x(), b.axis.y()).normalized(), 0.5 * b.width_mm,
                             Vec2(b.normal.x(), b.normal.y()).normalized(), 0.5 * b.thickness_mm);
}

double part_size(const Part& p) {
  core::BoundingBox bb;
  for (const auto& q : p.outline.outer.points) bb.extend({q.x(), q.y(), 0});
  return std::max({bb.hi.x() - bb.lo.x(), bb.hi.y() - bb.lo.y(), p.thickness()});
}

bool z_overlap(double a0, double a1, double b0, double b1) {
  return a0 < b1 && b0 < a1;
}

}  // namespace

DesignRuleReport check_design_rules(const PartSet& set, const ProcessProfile& prof) {
  const DesignRules& r = prof.rules;
  DesignRuleReport rep;
  rep.tolerance_mm = r.tolerance_mm;
  std::map<std::string, double> min_clear;  // part -> smallest clearance found
  std::map<std::string, std::string> min_against;
  std::map<std::string, double> size;
  for (const auto& p : set.parts) size[p.name] = part_size(p);
  auto note = [&](const std::string& a, const std::string& b, double d) {
    for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
      auto it = min_clear.find(x);
      if (it == min_clear.end() || d < it->second) {
        min_clear[x] = d;
        min_against[x] = y;
      }
    }
  };
  // Plates against beams that pass them (not their own) and against other plates.
  std::vector<const Part*> plates;
  for (const auto& p : set.parts)
    if (p.kind == PartKind::PlateTop || p.kind == PartKind::PlateBottom) plates.push_back(&p);
  for (const Part* p : plates) {
    const double z0 = p->placement.origin.z() + p->z0, z1 = p->placement.origin.z() + p->z1;
    const io::Polygon2 w = world_outline(*p);
    const Vec2 c(p->placement.origin.x(), p->placement.origin.y());
    const bool top = p->kind == PartKind::PlateTop;
    for (const auto& b : set.beams) {
      const int joined = top ? b.top_umbrella : b.bottom_umbrella;
      if (joined == p->umbrella) continue;
      if (!z_overlap(z0, z1, b.z_bottom, b.z_top)) continue;
      if ((Vec2(b.foot.x(), b.foot.y()) - c).norm() > 60.0) continue;
      note(p->name, b.part, poly::distance(w, beam_section(b)));
    }
    for (const Part* q : plates) {
      if (q <= p) continue;
      const double q0 = q->placement.origin.z() + q->z0, q1 = q->placement.origin.z() + q->z1;
      if (!z_overlap(z0, z1, q0, q1)) continue;
      if ((Vec2(q->placement.origin.x(), q->placement.origin.y()) - c).norm() > 80.0) continue;
      note(p->name, q->name, poly::distance(w, world_outline(*q)));
    }
  }
  for (const auto& p : set.parts) {
    // Walls: the thinnest full-thickness feature of each part.
    double wall = p.thickness();
    if (p.kind == PartKind::ArmPair) wall = std::min({wall, prof.slot_wall_mm, set.arm_thickness_mm});
    if (p.kind == PartKind::Spacer) wall = std::min(wall, prof.spacer_width_mm);
    rep.checks.push_back({p.name, "min_wall", wall, r.min_wall_mm, 0, "", wall >= r.min_wall_mm - 1e-9});
    for (const auto& pk : p.pockets) {
      if (pk.kind == "spacer-socket") {
        // The socket's floor is a wall of the plate.
        const double h = p.thickness() - pk.depth_mm;
        rep.checks.push_back(
            {p.name, "socket_floor", h, r.min_wall_mm, 0, pk.kind, h >= r.min_wall_mm - 1e-9});
        continue;
      }
      const double h = p.thickness() - pk.depth_mm;
      rep.checks.push_back({p.name, "living_hinge", h, r.hinge_min_mm, r.hinge_max_mm, pk.kind,
                            h >= r.hinge_min_mm - 1e-9 && h <= r.hinge_max_mm + 1e-9});
      break;  // all flexures of a part share the profile's hinge thickness
    }
    const auto it = min_clear.find(p.name);
    if (it != min_clear.end()) {
      const std::string& other = min_against[p.name];
      const double need = r.required_clearance(std::max(size[p.name], size.count(other) ? size[other] : 0.0));
      rep.checks.push_back({p.name, "clearance", it->second, need, 0, other, it->second >= need - 1e-6});
    }
  }
  return rep;
}

}  // namespace umbrella::fab
