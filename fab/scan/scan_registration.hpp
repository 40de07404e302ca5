#pragma once
// Private to fab/: voxel downsampling, PCA initial poses, trimmed ICP with scale on the voxel
// sample and the final Levenberg–Marquardt stage on scan points.
#include <cstddef>
#include <optional>
#include <vector>

#include "scan_target_surface.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"

namespace umbrella::fab::detail {

/// Points with weights; from voxel_downsample, the centroids of the dense voxels with
/// `weights[i]` = the number of scan points in voxel i.
struct WeightedPoints {
  std::vector<core::Vec3> points;
  std::vector<double> weights;
};

/// Voxel-grid centroids of the parts of the scan that are dense: voxels holding fewer than a fifth
/// of the points of the voxel around the median point are dropped (stray outliers, one per voxel),
/// the grid is sized so that about `target_count` voxels remain. Scans of at most target_count
/// points are returned as they are (weights 1).
WeightedPoints voxel_downsample(const std::vector<core::Vec3>& points, int target_count);

/// Every k-th scan point, at most max_count of them, weight 1: the points of the final ICP stage.
WeightedPoints every_kth_point(const std::vector<core::Vec3>& points, std::size_t max_count);

/// Residual figures of one pose (trimmed as in its ICP stage).
struct PoseFit {
  double rmse = 0;     ///< trimmed RMS distance to the target, mm
  double overlap = 0;  ///< weighted share of points within the overlap distance
  int iterations = 0;
  bool converged = false;
  bool scale_at_bound = false;
  double limit = 0;        ///< final_icp: its outlier threshold at the final pose, mm
  double robust_cost = 0;  ///< final_icp: Σ w ρ(e/σ) / Σ w (scale-free: σ in scan units)
};

/// Trimmed ICP from `pose`: point-to-point (weighted Umeyama) steps, then linearised
/// point-to-plane with scale (scale fixed when `fixed_scale`), on the voxel sample. The scale is
/// kept in [scale_min, scale_max].
PoseFit run_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                bool fixed_scale, double scale_min, double scale_max, int max_iterations, int p2p_iterations,
                Similarity& pose);

/// Noise σ of a scan (its units) from its own local scatter: the median distance of probed points to
/// the plane of their nearest neighbours. Independent of any pose, so a defect the pose absorbs
/// cannot inflate it. 0 when the scan is too small or too sparse to tell.
double scan_noise_scale(const std::vector<core::Vec3>& points);

/// Final stage on scan points (not voxel centroids: a voxel straddling the target's rim, or holding
/// an outlier, has its centroid off the surface): a robust M-estimate, Levenberg–Marquardt on
/// Tukey's biweight (cutoff final_outlier_sigma σ) of the distances to the target with the noise
/// scale `sigma_scan` (scan units; ≤ 0: 1.4826 × the median distance at `pose`), from `pose`, at
/// most final_max_iterations correspondence passes; `restart`: first the patch restarts, which
/// leave a pose that absorbed a coherent defect. PoseFit::limit: the cutoff c σ, mm.
PoseFit final_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                  bool fixed_scale, double scale_min, double scale_max, Similarity& pose, double sigma_scan,
                  bool restart = true);

/// Full registration: PCA candidates, coarse ICP on each, refinement of the best (and of the best on
/// the other side of the surface), ambiguity and failure checks (SolverError; AmbiguousSide when
/// two poses on opposite sides tie and o.side is Auto), the side chosen by o.side on a tie, and
/// among symmetric ties the pose nearest the input pose. `polish`, when given: every refined
/// candidate gets the final stage's robust fit on these scan points before candidates are compared
/// (ties: robust cost within 3 %), with the noise σ `*sigma_scan` (scan units; required with
/// `polish`), raised to a quarter of the robust spread of the distances at the best coarse pose where it is
/// below: on return, the σ for the final stage. `fixed_scale` set: rigid registration at that
/// scale. `timings`, when given: the seconds of the global stage (PCA candidates and their coarse
/// ICP) are added to `timings->global`.
RegistrationReport register_scan(const WeightedPoints& scan, const TargetSurface& target,
                                 const ScanValidationOptions& o, std::optional<double> fixed_scale,
                                 double scale_min, double scale_max, ScanValidationTimings* timings = nullptr,
                                 const WeightedPoints* polish = nullptr, double* sigma_scan = nullptr);

}  // namespace umbrella::fab::detail
