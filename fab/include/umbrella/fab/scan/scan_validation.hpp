#pragma once
// Validation of a physical model against its target from a (photogrammetry) scan.
//
// Pipeline (paper §6.2 compares a scan of the saddle prototype with its target: max 5.1 %, mean
// 1.3 % of the bounding-box diagonal):
//  1. registration of the scan onto the target with a similarity x ↦ s R x + t: a global initial
//     alignment by PCA (all 4 proper sign choices of the principal axes, each also turned about the
//     normal axis), then trimmed ICP — point-to-point (Umeyama closed form) for the first steps,
//     linearised point-to-plane with scale afterwards — on a voxel-downsampled copy of the scan
//     (dense voxels only), and a final robust stage on the scan points themselves (Levenberg–
//     Marquardt on Tukey's biweight, noise scale from the data: a coherent defect — a sagging
//     region of up to 20 % of the surface — does not move the pose);
//  2. signed point-to-surface distance of every scan point (AABB tree; sign from the target's
//     angle-weighted pseudo-normals, the target is an open surface);
//  3. statistics relative to the target's bounding-box diagonal and in mm, coverage of the target.
// Registration that is ambiguous (two different poses fit about equally well and are not related
// by a symmetry of the target that keeps its orientation) or that fails (too little overlap,
// residual too large) throws umbrella::SolverError: no deviation number is reported for a pose we
// cannot trust. Two poses on opposite sides of the surface (mapped normals reversed: every signed
// deviation changes sign) that fit equally well throw AmbiguousSide unless options.side decides.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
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

/// Which side of the target the scan is put on when two poses on opposite sides fit equally well
/// (a target with a symmetry that reverses its normal, e.g. a saddle z = x² − y² turned 180° about
/// a line z = 0, x = ±y: every signed deviation changes sign between the two).
///  - Auto: decide from the data (the side that fits better); when both fit equally well the
///    registration is ambiguous (AmbiguousSide, exit 3).
///  - Keep: the side nearest the scan's input orientation: the pose that turns the surface's mean
///    normal least, i.e. the scan's coordinates are trusted to be the right way up.
///  - Flip: the other side.
/// Keep and Flip only decide a tie: when the data tells the sides apart the better fit is used.
enum class SidePolicy { Auto, Keep, Flip };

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
  /// The final stage is a robust M-estimate (Tukey's biweight) with the noise scale σ estimated
  /// from the residuals (MAD, refined by truncated moments); this is Tukey's cutoff c in units of
  /// σ: points farther than c σ from the target weigh nothing, so a coherent defect (a sagging
  /// region, a bent arm) well beyond the noise does not move the pose. Default 4.685 (95 %
  /// efficiency at Gaussian noise).
  double final_outlier_sigma = 4.685;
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
  /// Opposite-side ties (see SidePolicy); default Auto.
  SidePolicy side = SidePolicy::Auto;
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
  /// How the side of the surface was chosen: "data" (no pose on the other side fits as well),
  /// "keep" or "flip" (--side decided a tie).
  std::string side_decision = "data";
  /// The robust fit's noise scale σ (mm): the scan's local scatter, at least a quarter of the robust spread
  /// of the distances at the coarse pose; points beyond final_outlier_sigma σ weigh nothing.
  double noise_mm = 0;
  /// Best pose on the other side of the surface (when one was refined) and its score / the best's.
  bool has_opposite = false;
  Similarity opposite;
  double opposite_ratio = 0;
  /// Among equally good poses related by an orientation-preserving symmetry the one nearest the
  /// input pose (smallest rotation angle) is taken; true when that was not the best-scoring one.
  bool symmetric_choice_nearest_input = false;
};

/// Registration could not tell the two sides of the surface apart (SidePolicy::Auto and two poses
/// on opposite sides fit equally well): both poses and their RMS residuals.
class AmbiguousSide : public SolverError {
 public:
  AmbiguousSide(const std::string& message, const Similarity& a, double rmse_a, const Similarity& b,
                double rmse_b)
      : SolverError(message), poses{a, b}, rmse{rmse_a, rmse_b} {}
  std::array<Similarity, 2> poses;  ///< [0] the side nearest the input orientation (keep), [1] flip
  std::array<double, 2> rmse;       ///< their trimmed RMS residuals on the registration sample, mm
};

/// Deviation statistics of a set of unsigned distances (mm) and the same relative to the diagonal.
struct DeviationStats {
  std::size_t count = 0;
  double max = 0, mean = 0, rms = 0, p50 = 0, p95 = 0, p99 = 0;  ///< mm, of |d|
  double mean_signed = 0;                                        ///< mm
  double share_beyond_tolerance = 0;
  /// Largest and smallest signed distance (mm; > 0 on the target's normal side), where they are
  /// (the point in the target frame, mm: the heatmap's frame) and which scan point it is (index
  /// into the scan and the heatmap's vertices).
  double max_signed = 0, min_signed = 0;
  core::Vec3 max_signed_at = core::Vec3::Zero(), min_signed_at = core::Vec3::Zero();
  std::size_t max_signed_index = 0, min_signed_index = 0;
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
  std::string side_policy;          ///< "auto", "keep" or "flip" (ScanValidationOptions::side)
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

/// A pose as the report writes it: scale, rotation matrix, angle (degrees) and axis, translation (mm).
nlohmann::json pose_json(const Similarity& T);
/// "auto", "keep", "flip".
std::string side_policy_name(SidePolicy p);
/// The report of an ambiguous side (status "ambiguous", both poses with their side and RMS residual).
nlohmann::json ambiguous_side_json(const AmbiguousSide& e);

/// Blue–white–red colour of a signed distance, saturating at ±range.
std::array<std::uint8_t, 3> deviation_color(double distance, double range);

/// Scan coloured by deviation, with per-point `distance` and `trimmed` properties (atomic PLY).
void write_heatmap(const std::string& path, const ScanValidationReport& r);

/// Histogram of signed distances of the used points (mm) as an SVG (atomic).
void write_histogram_svg(const std::string& path, const ScanValidationReport& r, int bins = 60);

}  // namespace umbrella::fab
