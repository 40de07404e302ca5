#pragma once
// Private to fab/: voxel downsampling, PCA initial poses and trimmed ICP with scale.
#include <optional>
#include <vector>

#include "scan_target_surface.hpp"
#include "umbrella/fab/scan_validation.hpp"

namespace umbrella::fab::detail {

/// Weighted voxel-grid centroids: `weights[i]` is the number of scan points in voxel i, so
/// isolated outliers (one point per voxel) keep their true share of the scan.
struct WeightedPoints {
  std::vector<core::Vec3> points;
  std::vector<double> weights;
};
WeightedPoints voxel_downsample(const std::vector<core::Vec3>& points, int target_count);

/// Residual figures of one pose (trimmed by weight, as in ICP).
struct PoseFit {
  double rmse = 0;     ///< trimmed RMS point-to-plane residual, mm
  double overlap = 0;  ///< weighted share of points within the overlap distance
  int iterations = 0;
  bool converged = false;
  bool scale_at_bound = false;
};

/// Trimmed ICP from `start`: point-to-point (weighted Umeyama) steps, then linearised
/// point-to-plane with scale (scale fixed when `fixed_scale`). The scale is kept in
/// [scale_min, scale_max].
PoseFit run_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                bool fixed_scale, double scale_min, double scale_max, int max_iterations, int p2p_iterations,
                Similarity& pose);

/// Full registration: PCA candidates, coarse ICP on each, refinement of the best, ambiguity and
/// failure checks (SolverError). `fixed_scale` set: rigid registration at that scale.
/// `timings`, when given: the seconds of the global stage (PCA candidates and their coarse ICP)
/// are added to `timings->global`.
RegistrationReport register_scan(const WeightedPoints& scan, const TargetSurface& target,
                                 const ScanValidationOptions& o, std::optional<double> fixed_scale,
                                 double scale_min, double scale_max,
                                 ScanValidationTimings* timings = nullptr);

}  // namespace umbrella::fab::detail
