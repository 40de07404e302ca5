#pragma once
// The core of `umbrella-fab bench validate` (issue #8, "Benchmark: time for 100 k, 1 M and 5 M
// points"): one scan size on one target. A synthetic scan (fab::synthetic_scan: random similarity
// pose, noise, outliers, partial coverage, shuffled; its truth known) is generated once and written
// as a binary PLY (float x, y, z) with the target as OBJ into a work folder; then the code path of
// `umbrella-fab validate scan.ply --target target.obj --report … --heatmap … --histogram …` runs on
// those files and every stage is timed (wall clock, this thread):
//   read      io::read_point_cloud of the scan PLY (plus io::read_triangle_mesh of the target);
//   validate  fab::validate_scan, split by fab::ScanValidationTimings: input checks, target AABB tree,
//             downsampling, global registration (PCA candidates + coarse ICP), ICP refinement,
//             distances of every point, statistics, coverage;
//   write     report JSON (io::write_json), heatmap PLY (write_heatmap), histogram SVG.
// total = wall time of the whole path (the stages plus the glue between them). Generating and
// writing the synthetic scan are timed apart and are not part of the total.
// Accuracy against the truth: scale error s/s_true − 1, rotation error (angle of R R_trueᵀ), the
// RMS pose error over the scan points, and the mean deviation against the true mean |noise|.
// Memory: peak resident set size; see ScanBenchRow.
#include <cstddef>
#include <limits>
#include <string>

#include "umbrella/core/geometry.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"
#include "umbrella/fab/scan/synthetic_scan.hpp"

namespace umbrella::studies {

struct ScanBenchOptions {
  /// Noise, outliers, coverage and pose range of the synthetic scan (the tests' recipe by default:
  /// 0.2 % noise, 5 % outliers, 60 % coverage, scale 0.1..10). `inliers` is overwritten from the size.
  fab::SyntheticScanRecipe recipe;
  unsigned seed = 1;                      ///< of the synthetic scan; default 1
  fab::ScanValidationOptions validation;  ///< as `validate` with its defaults
  /// Folder for the scan, target, report, heatmap and histogram files. Empty (default): a fresh
  /// folder under the system temporary folder. The files are removed afterwards unless keep_files.
  std::string work_dir;
  bool keep_files = false;  ///< default false
  void validate() const;
};

struct ScanBenchRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string target;                                        ///< label given by the caller
  std::size_t points_requested = 0;                          ///< size asked for (inliers + outliers)
  std::size_t points = 0, inliers = 0, outliers = 0;         ///< of the generated scan
  std::size_t ply_bytes = 0, heatmap_bytes = 0;              ///< file sizes
  double generate_seconds = kNaN, write_ply_seconds = kNaN;  ///< set-up, not in total_seconds

  // The validate code path, s (NaN when it failed before the stage).
  double read_seconds = kNaN;         ///< io::read_point_cloud of the scan
  double target_read_seconds = kNaN;  ///< io::read_triangle_mesh of the target OBJ
  fab::ScanValidationTimings stages;  ///< the stages of validate_scan
  double validate_seconds = kNaN;     ///< wall time of validate_scan
  double report_seconds = kNaN, heatmap_seconds = kNaN, histogram_seconds = kNaN;
  double total_seconds = kNaN;  ///< wall time of the whole path
  /// CPU time (user + system) of the process over the path: ≈ total_seconds when the thread had a
  /// core to itself, less when other processes competed for the cores.
  double total_cpu_seconds = kNaN;
  double registration_seconds() const { return stages.downsample + stages.global + stages.icp; }
  double write_seconds() const { return report_seconds + heatmap_seconds + histogram_seconds; }
  double points_per_second = kNaN;           ///< points / total_seconds
  double distance_points_per_second = kNaN;  ///< points / stages.distances

  // Memory, MiB. getrusage's ru_maxrss is the process's peak so far (monotonic: a later, larger
  // case includes everything before it). On Linux the peak is also reset before the path
  // (/proc/self/clear_refs) and read back (VmHWM), so case_peak_rss_mb is this case's own peak;
  // NaN where that is not available. rss_before_mb: resident size when the path started.
  double peak_rss_mb = kNaN, case_peak_rss_mb = kNaN, rss_before_mb = kNaN;

  // Accuracy against the truth of the synthetic scan.
  double true_scale = kNaN, scale = kNaN;
  double scale_error = kNaN;         ///< scale / true_scale − 1
  double rotation_error_deg = kNaN;  ///< angle of R R_trueᵀ (a symmetric target: up to its symmetry)
  double pose_error_rel = kNaN;      ///< RMS |T(x) − T_true(x)| over the scan points / diagonal
  double rmse_mm = kNaN, rmse_rel = kNaN, overlap = kNaN;  ///< of the registration
  int iterations = 0;
  bool converged = false;
  double mean_deviation_mm = kNaN;       ///< reported mean |d| of the used points
  double true_mean_deviation_mm = kNaN;  ///< mean |noise| of the inliers
  double mean_deviation_error = kNaN;    ///< mean_deviation_mm / true_mean_deviation_mm − 1
  double max_deviation_mm = kNaN, p95_deviation_mm = kNaN;
  double coverage = kNaN;  ///< reported share of the target area covered (recipe: `coverage`)
  std::size_t points_trimmed = 0;
  double bbox_diagonal = kNaN;  ///< of the target, mm

  std::string error;  ///< what() when the validate path threw (then its figures are NaN)
  bool ok() const { return error.empty(); }
};

/// Runs one size: generates the scan of `target` (mm) with `points` points, writes the files and
/// times the validate code path on them (see the header comment). A failure of the validate path
/// (e.g. registration SolverError) is recorded in ScanBenchRow::error; invalid options or a failure
/// to generate or write the scan throw.
ScanBenchRow bench_scan_validation(const core::TriangleMesh& target, const std::string& label,
                                   std::size_t points, const ScanBenchOptions& options = {});

}  // namespace umbrella::studies
