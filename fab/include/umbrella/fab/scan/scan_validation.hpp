#pragma once
// Validation of a physical model against its target from a (photogrammetry) scan.
//
// Pipeline (paper §6.2 compares a scan of the saddle prototype with its target: max 5.1 %, mean
// 1.3 % of the bounding-box diagonal):
//  1. registration of the scan onto the target with a similarity x ↦ s R x + t: a global initial
//     alignment by PCA (all 4 proper sign choices of the principal axes, each also turned about the
//     normal axis), then trimmed ICP — point-to-point (Umeyama closed form) for the first steps,
//     linearised point-to-plane with scale afterwards — on a voxel-downsampled copy of the scan
//     (dense voxels only), and a final Levenberg–Marquardt stage on the scan points themselves;
//  2. signed point-to-surface distance of every scan point (AABB tree; sign from the target's
//     angle-weighted pseudo-normals, the target is an open surface);
//  3. statistics relative to the target's bounding-box diagonal and in mm, coverage of the target.
// Registration that is ambiguous (two different poses fit about equally well and are not related
// by a symmetry of the target) or that fails (too little overlap, residual too large) throws
// umbrella::SolverError: no deviation number is reported for a pose we cannot trust.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "umbrella/core/geometry.hpp"

namespace umbrella::fab {

/// How the scale of the scan is chosen (in order of trust: known distance, known dimension,
/// automatic). `Fixed` is for metric scans (scale 1).
enum class ScaleMode { Automatic, Fixed, KnownDistance, KnownDimension };

struct ScaleSource {
  ScaleMode mode = ScaleMode::Automatic;
  /// KnownDistance: two points picked in the scan (scan units) and their true distance (mm).
  core::Vec3 point_a = core::Vec3::Zero(), point_b = core::Vec3::Zero();
  double true_distance_mm = 0;
  /// KnownDimension: a length measured in the scan (scan units) and the model's length (mm).
  double scan_length = 0, model_length_mm = 0;
  /// The scale s (mm per scan unit) this source fixes; only for non-Automatic modes.
  double scale() const;
  std::string name() const;
};

/// x_target = scale · rotation · x_scan + translation (mm).
struct Similarity {
  double scale = 1;
  core::Mat3 rotation = core::Mat3::Identity();
  core::Vec3 translation = core::Vec3::Zero();
  core::Vec3 apply(const core::Vec3& p) const { return scale * (rotation * p) + translation; }
};

struct ScanValidationOptions {
  ScaleSource scale;  ///< default: automatic (free similarity fit)
  /// Bounds of the fitted scale, expressed as (bbox diagonal of the scaled scan) / (target bbox
  /// diagonal). A partial scan is smaller than the target, background and outliers make it
  /// larger; a scan smaller than 1/5 of it or larger than 2.5 times cannot be registered reliably.
  /// Default [0.2, 2.5].
  double min_extent_ratio = 0.2;
  double max_extent_ratio = 2.5;
  /// Points used for registration after voxel-grid downsampling (weighted centroids of the dense
  /// voxels: sparse ones, stray outliers, are left out). Default 2000.
  int registration_points = 2000;
  /// Scan points (every k-th) of the final ICP stage, which refines the pose found on the voxel
  /// sample. Default 30000.
  int final_points = 30000;
  /// The final stage ignores points farther from the target than this many robust standard
  /// deviations (1.4826 × median distance) at its starting pose. Tighter than outlier_sigma: the
  /// outliers that fall near the surface pull the weakly constrained directions of a partial scan.
  /// Default 3.
  double final_outlier_sigma = 3;
  /// Fraction of the worst correspondences (by weight) ignored in every ICP step on the voxel
  /// sample. Default 0.10.
  double trim_fraction = 0.10;
  /// Points closer than this × target diagonal are never trimmed (see scan_registration.cpp).
  /// Default 0.01.
  double keep_distance_rel = 0.01;
  /// ICP iterations of the candidates' refinement on the voxel sample: first
  /// `point_to_point_iterations` Umeyama steps, then point-to-plane.
  int max_iterations = 20;             ///< default 20
  int point_to_point_iterations = 10;  ///< default 10
  int final_max_iterations = 30;       ///< correspondence passes of the final stage at most; default 30
  double convergence_rel = 1e-6;       ///< stop when the pose moves less than this × diagonal; default 1e-6
  /// Overlap: share of (downsampled, weighted) scan points within overlap_distance_rel × target
  /// diagonal of the target after registration. Registration fails below min_overlap. Defaults 0.02, 0.5.
  double overlap_distance_rel = 0.02;
  double min_overlap = 0.5;
  /// Registration fails when the trimmed RMS residual exceeds this × target diagonal. Default 0.03.
  double max_rmse_rel = 0.03;
  /// Candidates are ranked by the share of points within 3 × (best trimmed RMSE) of the target
  /// (a partial scan slid along a curved target loses its points beyond the rim). Two poses are
  /// ambiguous when they differ, are not related by a symmetry of the target, the runner-up's
  /// share is within `ambiguity_share` of the best and its RMSE within `ambiguity_ratio` of the
  /// best. Defaults 1.25 and 0.005.
  double ambiguity_ratio = 1.25;
  double ambiguity_share = 0.005;
  /// Points farther than outlier_sigma robust standard deviations (1.4826 × median |d|) from the
  /// target are counted as outliers (trimmed) in the deviation statistics. Default 4.
  double outlier_sigma = 4;
  /// Tolerance for "share of points beyond tolerance", × target diagonal. Default 0.01.
  double tolerance_rel = 0.01;
  /// Coverage: share of target area within coverage_tolerance_rel × diagonal of some scan point,
  /// estimated with `coverage_samples` area-uniform samples. Defaults 0.01, 20000.
  double coverage_tolerance_rel = 0.01;
  int coverage_samples = 20000;
  /// A sample only counts as covered where the scan is dense: at least this × the 90th percentile
  /// of the local scan density over the samples (points within 3 × 3 × 3 cells of the coverage
  /// tolerance; floor 1 point). Stray outliers near an unscanned part are far sparser; without the
  /// floor their number, growing with the scan's size, made the coverage depend on the size.
  /// 0: any point counts. Default 0.05.
  double coverage_min_density = 0.05;
  unsigned seed = 1;  ///< for the coverage samples; default 1
  void validate() const;
};

struct RegistrationReport {
  Similarity transform;
  double rmse_mm = 0;  ///< RMS distance of the final stage's points, each capped at its outlier threshold, mm
  double rmse_rel = 0;           ///< rmse_mm / target bbox diagonal
  double overlap = 0;            ///< see ScanValidationOptions::overlap_distance_rel (voxel sample)
  int iterations = 0;            ///< ICP iterations of the chosen candidate on the voxel sample
  bool converged = false;        ///< the final stage converged (no step lowers its cost any more)
  int final_iterations = 0;      ///< correspondence passes of the final stage
  std::size_t final_points = 0;  ///< scan points of the final stage
  int candidates = 0;            ///< initial poses tried
  double runner_up_ratio = 0;    ///< score (rmse / scaled scan size) of the runner-up / best (0: none)
  double tight_share = 0;        ///< share of points within 3 × rmse of the target
  double runner_up_tight_share = 0;
  int symmetric_candidates = 0;  ///< equally good poses related by a symmetry of the target
};

/// Deviation statistics of a set of unsigned distances (mm) and the same relative to the diagonal.
struct DeviationStats {
  std::size_t count = 0;
  double max = 0, mean = 0, rms = 0, p50 = 0, p95 = 0, p99 = 0;  ///< mm, of |d|
  double mean_signed = 0;                                        ///< mm
  double share_beyond_tolerance = 0;
};

/// Wall-clock seconds of the stages of validate_scan (what `bench validate` reports; not written to
/// the report file, which stays reproducible).
struct ScanValidationTimings {
  double input = 0;       ///< checks of the scan (finite coordinates, extent)
  double target = 0;      ///< AABB tree and pseudo-normals of the target
  double downsample = 0;  ///< voxel grid of the scan for registration
  double global = 0;      ///< initial poses: PCA candidates and their coarse ICP
  double icp = 0;         ///< candidates' ICP refinement, ambiguity checks, final stage (and free fit)
  double distances = 0;   ///< transform and signed distance of every scan point
  double statistics = 0;  ///< outlier threshold and deviation statistics
  double coverage = 0;    ///< target→scan coverage
  double total() const {
    return input + target + downsample + global + icp + distances + statistics + coverage;
  }
};

struct ScanValidationReport {
  std::string scale_source;         ///< ScaleSource::name()
  RegistrationReport registration;  ///< at the chosen scale: the pose the deviations are measured in
  RegistrationReport similarity;    ///< free similarity fit (scale fitted), for comparison
  double bbox_diagonal = 0;         ///< target bbox diagonal, mm
  double tolerance_mm = 0;
  double outlier_threshold_mm = 0;
  DeviationStats deviation;      ///< scan→target, points_used (outliers excluded)
  DeviationStats deviation_all;  ///< scan→target, every point including the trimmed ones
  double coverage = 0;           ///< target→scan: share of target area within coverage tolerance
  double coverage_tolerance_mm = 0;
  double coverage_min_density = 0;  ///< ScanValidationOptions::coverage_min_density used
  std::size_t points_total = 0, points_used = 0, points_trimmed = 0, registration_points = 0;
  std::vector<core::Vec3> aligned_points;  ///< scan in the target frame, mm
  std::vector<double> signed_distance;     ///< per scan point, mm (positive on the normal side)
  std::vector<std::uint8_t> trimmed;       ///< per scan point: 1 when counted as an outlier
  double color_range_mm = 0;               ///< heatmap colours saturate at ±color_range_mm
  ScanValidationTimings timings;
};

/// Registers `scan` (scan units) onto `target` (mm) and measures the deviations.
/// Throws InvalidInput for bad options/empty or non-finite input, SolverError when registration
/// is ambiguous or fails.
ScanValidationReport validate_scan(const std::vector<core::Vec3>& scan, const core::TriangleMesh& target,
                                   const ScanValidationOptions& options = {});

/// The report file (units "mm"; every *_rel value is a fraction of the target bbox diagonal).
nlohmann::json to_json(const ScanValidationReport& r);

/// Blue–white–red colour of a signed distance, saturating at ±range.
std::array<std::uint8_t, 3> deviation_color(double distance, double range);

/// Scan coloured by deviation, with per-point `distance` and `trimmed` properties (atomic PLY).
void write_heatmap(const std::string& path, const ScanValidationReport& r);

/// Histogram of signed distances of the used points (mm) as an SVG (atomic).
void write_histogram_svg(const std::string& path, const ScanValidationReport& r, int bins = 60);

}  // namespace umbrella::fab
