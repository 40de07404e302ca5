#include "umbrella/design/from_target.hpp"

#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/heights.hpp"

namespace umbrella::design {
using core::Vec2;
using core::Vec3;

const char* to_string(ScalePolicy s) {
  return s == ScalePolicy::FitMinHeight ? "fit-min-height" : "keep-target-size";
}

ScalePolicy scale_policy_from_string(const std::string& s) {
  if (s == "fit-min-height") return ScalePolicy::FitMinHeight;
  if (s == "keep-target-size") return ScalePolicy::KeepTargetSize;
  throw InvalidInput(
      str_cat("unknown scale policy \"", s, "\" (expected fit-min-height or keep-target-size)"));
}

void DesignOptions::validate() const {
  const auto& p = params;
  UMBRELLA_REQUIRE(std::isfinite(p.thickness) && p.thickness > 0, "thickness must be > 0 mm, got ",
                   p.thickness);
  UMBRELLA_REQUIRE(std::isfinite(p.width) && p.width > 0, "width must be > 0 mm, got ", p.width);
  UMBRELLA_REQUIRE(std::isfinite(p.plate_edge) && p.plate_edge > 0, "plate edge must be > 0 mm, got ",
                   p.plate_edge);
  UMBRELLA_REQUIRE(std::isfinite(p.target_spacing_factor) && p.target_spacing_factor >= 1,
                   "spacing factor (s/t) must be >= 1, got ", p.target_spacing_factor);
  UMBRELLA_REQUIRE(std::isfinite(p.margin) && p.margin >= 0, "margin must be >= 0 mm");
  UMBRELLA_REQUIRE(std::isfinite(p.min_height) && p.min_height > 0, "min height must be > 0 mm");
  const double along = p.plate_edge / 2;
  UMBRELLA_REQUIRE(p.arm_plate_edge_offset >= 0 && p.arm_plate_edge_offset < along,
                   "arm plate-edge offset must lie in [0, m/2) = [0, ", along, ") mm, got ",
                   p.arm_plate_edge_offset);
  UMBRELLA_REQUIRE(p.arm_joint_offset >= 0 && p.arm_joint_offset < along,
                   "arm joint offset must lie in [0, m/2) mm");
  check.validate();
  flatten.validate();
  grid.validate();
}

namespace {
/// Moves the target (mesh and every joint/plate target) so the plate targets' mean is the origin.
void center_targets(core::Design& d, Vec3& shift) {
  Vec3 mean = Vec3::Zero();
  int n = 0;
  for (const auto& u : d.umbrellas)
    if (u.plate_target) {
      mean += *u.plate_target;
      ++n;
    }
  shift = n > 0 ? Vec3(-mean / n) : Vec3::Zero();
  for (auto& v : d.target.vertices) v += shift;
  for (auto& j : d.joints)
    if (j.target) *j.target += shift;
  for (auto& u : d.umbrellas) {
    if (u.plate_target) *u.plate_target += shift;
    if (u.boundary_target) *u.boundary_target += shift;
  }
}
}  // namespace

DesignResult design_from_target(const core::TriangleMesh& target, const DesignOptions& options) {
  options.validate();
  const auto& p = options.params;
  DesignResult res;
  auto& rep = res.report;
  const core::TriangleMesh surface = prepare_target(target, options.check, &rep.check);
  for (const auto& n : rep.check.notes) rep.warnings.push_back("target: " + n);
  res.flat = flatten_conformal(surface, options.flatten);
  rep.flatten = res.flat.report;
  const FlatMap fmap(res.flat);
  res.grid = overlay_grid(fmap, options.grid);
  const auto& g = res.grid;
  rep.cells = static_cast<int>(g.cells.size());
  rep.cells_outside = g.cells_outside;
  rep.cells_disconnected = g.cells_disconnected;
  rep.cell_size_flat = g.cell_size;
  if (g.cells_disconnected > 0)
    rep.warnings.push_back(str_cat("dropped ", g.cells_disconnected,
                                   " grid cells not edge-connected to the largest group of cells"));

  // Rest footprint = flat grid scaled so that every edge is the rest footprint edge L.
  rep.rest_edge = rest_footprint_edge(p);
  const double to_rest = rep.rest_edge / g.cell_size;
  core::TriangleMesh footprint;
  std::vector<Vec3> lifted;
  for (const auto& v : g.vertices) {
    footprint.vertices.emplace_back(to_rest * v.x(), to_rest * v.y(), 0.0);
    lifted.push_back(fmap.lift(v));
  }
  footprint.faces = g.cells;

  // σ per cell from the coarse lift f̃ through the three footprint vertices (paper §5.1).
  std::vector<double> sigma(g.cells.size());
  for (std::size_t c = 0; c < g.cells.size(); ++c) {
    const auto& f = g.cells[c];
    sigma[c] =
        cell_scale_factor(footprint.vertices[f[0]].head<2>(), footprint.vertices[f[1]].head<2>(),
                          footprint.vertices[f[2]].head<2>(), lifted[f[0]], lifted[f[1]], lifted[f[2]]);
  }
  const double geo_min = *std::min_element(sigma.begin(), sigma.end());
  rep.target_scale = options.scale_policy == ScalePolicy::FitMinHeight ? min_height_scale(p) / geo_min : 1.0;
  for (double& s : sigma) s *= rep.target_scale;

  HeightReport hrep;
  const std::vector<double> h = heights_from_scales(sigma, p, &hrep);
  rep.clamped_cells = hrep.clamped_cells;
  rep.sigma_min = hrep.sigma_min;
  rep.sigma_max = hrep.sigma_max;
  if (!rep.clamped_cells.empty()) {
    std::string list;
    for (std::size_t i = 0; i < rep.clamped_cells.size() && i < 20; ++i)
      list += str_cat(i ? ", " : "", rep.clamped_cells[i]);
    rep.warnings.push_back(str_cat(
        rep.clamped_cells.size(), " cell(s) would be lower than the minimum height ", 2 * p.min_height,
        " mm and were raised to it: ", list, rep.clamped_cells.size() > 20 ? ", ..." : ""));
  }

  TopologyInput in;
  in.footprint = footprint;
  in.top_heights = h;
  in.bottom_heights = h;
  in.scale_factors = sigma;
  in.boundary_arms = options.boundary_arms;
  const double k = rep.target_scale;
  in.lift = [&fmap, to_rest, k](const Vec2& rest_xy) -> Vec3 { return k * fmap.lift(rest_xy / to_rest); };
  res.design = build_topology(in, p, options.name);
  res.design.target = surface;
  for (auto& v : res.design.target.vertices) v *= k;
  center_targets(res.design, rep.target_translation);
  core::validate(res.design);
  return res;
}

}  // namespace umbrella::design
