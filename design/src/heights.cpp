#include "umbrella/design/heights.hpp"

#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"

namespace umbrella::design {
namespace {
const double kSqrt3 = std::sqrt(3.0);
}

double rest_footprint_edge(const core::DesignParameters& p) {
  return p.plate_edge + 2 * kSqrt3 * p.margin + (p.pivots ? kSqrt3 * p.thickness : 0.0);
}

double full_height_from_scale(double sigma, const core::DesignParameters& p) {
  UMBRELLA_REQUIRE(std::isfinite(sigma) && sigma > 0, "scale factor must be > 0, got ", sigma);
  const double t = p.pivots ? p.thickness : 0.0;
  const double in_plane = (sigma - 1) * p.plate_edge / kSqrt3 + 2 * p.margin * sigma + sigma * t;
  const double gap = p.target_spacing() - p.thickness;  // pivot-to-pivot gap when deployed
  return std::sqrt(in_plane * in_plane + gap * gap) + t;
}

double min_height_scale(const core::DesignParameters& p) {
  const double h_min = 2 * p.min_height;
  const double gap = p.target_spacing() - p.thickness;
  UMBRELLA_REQUIRE(h_min > std::abs(gap), "min height (", h_min,
                   " mm full) must exceed the deployed plate gap s - t = ", gap, " mm");
  return (p.plate_edge + kSqrt3 * std::sqrt(h_min * h_min - gap * gap)) / rest_footprint_edge(p);
}

double cell_scale_factor(const core::Vec2& a, const core::Vec2& b, const core::Vec2& c, const core::Vec3& A,
                         const core::Vec3& B, const core::Vec3& C) {
  const double flat = 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  const double lifted = 0.5 * (B - A).cross(C - A).norm();
  UMBRELLA_REQUIRE(flat > 0, "degenerate footprint triangle");
  return std::sqrt(lifted / flat);
}

std::vector<double> heights_from_scales(std::vector<double>& sigma, const core::DesignParameters& p,
                                        HeightReport* report) {
  HeightReport rep;
  const double smin = min_height_scale(p);
  std::vector<double> h(sigma.size());
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    UMBRELLA_REQUIRE(std::isfinite(sigma[i]) && sigma[i] > 0, "cell ", i, ": scale factor must be > 0, got ",
                     sigma[i]);
    if (sigma[i] < smin * (1 - 1e-12)) {
      rep.clamped_cells.push_back(static_cast<int>(i));
      sigma[i] = smin;
    }
    h[i] = 0.5 * full_height_from_scale(sigma[i], p);
  }
  if (!sigma.empty()) {
    rep.sigma_min = *std::min_element(sigma.begin(), sigma.end());
    rep.sigma_max = *std::max_element(sigma.begin(), sigma.end());
  }
  if (report) *report = rep;
  return h;
}

}  // namespace umbrella::design
