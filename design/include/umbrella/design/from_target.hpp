#pragma once
// The geometry-based initialisation of paper §5.1 (Fig. 9, first half): target surface ->
// conformal flattening -> equilateral grid overlay -> per-cell scale factors -> heights -> rest
// geometry. The result is a complete design in the same conventions as import-reference.
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/design/flatten.hpp"
#include "umbrella/design/grid.hpp"
#include "umbrella/design/target_surface.hpp"
#include "umbrella/design/topology.hpp"

namespace umbrella::design {

enum class ScalePolicy {
  /// Default, the authors' convention (AUM getTargetScaling): the free-boundary map fixes σ only up
  /// to a global factor, so the target is scaled uniformly until the smallest cell gets the minimum
  /// height 2·params.min_height. The design's target is the input target times `target_scale`.
  FitMinHeight,
  /// Keep the target's size in mm: σ is the physical expansion of each rest footprint; cells that
  /// would be lower than the minimum height are clamped to it (and reported).
  KeepTargetSize,
};
const char* to_string(ScalePolicy s);
ScalePolicy scale_policy_from_string(const std::string& s);

struct DesignOptions {
  core::DesignParameters params;  ///< t, w, m, offsets, s/t, min height, pivots (core defaults)
  TargetCheckOptions check;
  FlattenOptions flatten;
  GridOptions grid;
  BoundaryArms boundary_arms = BoundaryArms::Drop;
  ScalePolicy scale_policy = ScalePolicy::FitMinHeight;
  std::string name = "design";
  void validate() const;
};

struct DesignReport {
  TargetCheckReport check;
  FlattenReport flatten;
  int cells = 0;
  int cells_outside = 0, cells_disconnected = 0;
  double cell_size_flat = 0;  ///< grid edge in flat units (mm on average)
  double rest_edge = 0;       ///< rest footprint edge, mm
  double target_scale = 1;    ///< factor applied to the input target (FitMinHeight)
  /// Translation applied after the scaling: it puts the mean of the umbrellas' plate targets at
  /// the origin, where the rest structure is centred, so the deployed mid-surface starts near the
  /// target without a registration. Design target = target_scale · input + target_translation.
  core::Vec3 target_translation = core::Vec3::Zero();
  double sigma_min = 0, sigma_max = 0;
  std::vector<int> clamped_cells;
  std::vector<std::string> warnings;
  double sigma_ratio() const { return sigma_min > 0 ? sigma_max / sigma_min : 0.0; }
};

struct DesignResult {
  core::Design design;
  DesignReport report;
  Flattening flat;
  GridOverlay grid;  ///< flat coordinates
};

/// Runs the whole initialisation. `target` is in mm. Throws GeometryError / InvalidInput.
DesignResult design_from_target(const core::TriangleMesh& target, const DesignOptions& options);

}  // namespace umbrella::design
