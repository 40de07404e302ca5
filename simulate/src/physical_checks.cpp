#include "umbrella/simulate/physical_checks.hpp"

#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate {

PhysicalCheck check_physical(const Model& m, const DeploymentReport& r, double tol,
                             const PhysicalCheckOptions& o) {
  PhysicalCheck c;
  auto fail = [&](std::string what) {
    c.ok = false;
    c.failures.push_back(std::move(what));
  };

  // Finite numbers everywhere a result is read from.
  bool energies_finite = true;
  for (const auto& [name, e] : r.energies)
    if (!std::isfinite(e)) {
      energies_finite = false;
      fail(str_cat("energy term ", name, " is ", e));
    }
  const bool x_finite = m.x().allFinite();
  if (!x_finite) fail("the state vector holds NaN or Inf");
  if (!std::isfinite(r.gradient_norm)) fail(str_cat("gradient norm is ", r.gradient_norm));
  if (!std::isfinite(r.deviation.max_rel) || !std::isfinite(r.deviation.mean_rel))
    fail(str_cat("deviation is not finite (max ", r.deviation.max_rel, ", mean ", r.deviation.mean_rel, ")"));
  c.finite =
      energies_finite && x_finite && std::isfinite(r.gradient_norm) && std::isfinite(r.deviation.max_rel);

  if (r.converged) {
    if (!(r.gradient_norm <= tol)) fail(str_cat("converged, but |g| = ", r.gradient_norm, " > ", tol));
  } else if (r.reason.empty() || r.reason == "converged") {
    fail("not converged, and the report does not say why");
  }
  if (!x_finite) return c;  // geometry of a non-finite state means nothing

  // Rod edges: lengths against rest lengths, and no edge folded back onto its neighbour.
  const RodGeometry g = m.rod_geometry();
  c.min_edge_ratio = 1e300;
  c.max_edge_ratio = 0;
  for (std::size_t s = 0; s < g.vertices.size(); ++s) {
    const auto& V = g.vertices[s];
    const double rest = m.segments()[s].rest_edge_length;
    Vec3 prev = Vec3::Zero();
    for (std::size_t e = 0; e + 1 < V.size(); ++e) {
      const Vec3 t = V[e + 1] - V[e];
      const double ratio = t.norm() / rest;
      if (!std::isfinite(ratio)) {
        fail(str_cat("segment ", s, " edge ", e, " has a non-finite length"));
        continue;
      }
      c.min_edge_ratio = std::min(c.min_edge_ratio, ratio);
      c.max_edge_ratio = std::max(c.max_edge_ratio, ratio);
      if (e > 0 && prev.norm() > 0 && t.norm() > 0) {
        const double cosang = std::clamp(prev.dot(t) / (prev.norm() * t.norm()), -1.0, 1.0);
        c.max_turning_angle = std::max(c.max_turning_angle, std::acos(cosang));
      }
      prev = t;
    }
  }
  if (c.min_edge_ratio < o.min_edge_ratio)
    fail(str_cat("a rod edge shrank to ", c.min_edge_ratio, " of its rest length (collapsed edge)"));
  if (c.max_edge_ratio > 1 / o.min_edge_ratio)
    fail(str_cat("a rod edge stretched to ", c.max_edge_ratio, " times its rest length"));
  if (c.max_turning_angle > o.max_turning_angle)
    fail(str_cat("a rod folds back on itself (turning angle ", c.max_turning_angle, " rad between edges)"));

  // Hinge angles within their bounds (up to the barrier's soft excursion).
  for (std::size_t j = 0; j < m.joints().size(); ++j) {
    if (!m.joints()[j].hinge) continue;
    const auto& b = m.design().joints[j].bounds;
    const double a = m.joint_angle(static_cast<int>(j));
    const double v = std::max(b.lo - a, a - b.hi);
    c.max_bound_violation = std::max(c.max_bound_violation, v);
    c.hinges_out_of_bounds += v > o.max_bound_violation;
  }
  if (c.hinges_out_of_bounds > 0)
    fail(str_cat(c.hinges_out_of_bounds, " hinge angle(s) leave their bounds by more than ",
                 o.max_bound_violation, " rad (up to ", c.max_bound_violation, " rad)"));

  // Plates: the top plate stays above the bottom plate along the umbrella's axis.
  c.min_plate_separation_mm = 1e300;
  for (std::size_t u = 0; u < m.design().umbrellas.size(); ++u) {
    const auto& um = m.design().umbrellas[u];
    const Vec3 nt = m.joint_normal(um.top_joint), nb = m.joint_normal(um.bottom_joint);
    const Vec3 axis = (nt - nb).normalized();
    const double sep =
        m.length_scale() * axis.dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
    c.min_plate_separation_mm = std::min(c.min_plate_separation_mm, sep);
    if (!(sep > 0) || nt.dot(nb) > 0) ++c.inverted_umbrellas;
  }
  if (c.inverted_umbrellas > 0)
    fail(str_cat(c.inverted_umbrellas, " umbrella(s) inverted (plates crossed or turned the same way)"));
  else if (c.min_plate_separation_mm < m.design().params.thickness)
    fail(str_cat("plates overlap: separation ", c.min_plate_separation_mm, " mm < thickness ",
                 m.design().params.thickness, " mm"));
  return c;
}

}  // namespace umbrella::simulate
