#pragma once
// Synthetic scans of a known surface with a known pose: what the scan-validation tests (issue #8,
// "Done when") and `umbrella-fab bench validate` measure the registration and the deviations
// against. A scan is built as a photogrammetry scan of a partly seen model would look:
//  1. area-uniform samples of the target (mm), of which only a contiguous part is kept: the side of
//     a random vertical plane holding the `coverage` share of the area (it includes part of the rim,
//     without which a spherical patch could slide freely);
//  2. Gaussian noise along the face normal, σ = noise_rel × target bbox diagonal; optionally a
//     coherent local defect: the kept samples nearest a random kept sample, `defect_area_share` of
//     the target's area, offset by defect_height_rel × diagonal along the face normal (a plateau:
//     a sagging region, a bent arm), flagged per point;
//  3. outliers uniform in the kept part's bounding box enlarged by 20 %, `outlier_share` of all points;
//  4. the scan's own frame: x_scan = Rᵀ(x − t)/s with a random rotation R (uniform), scale s
//     (log-uniform in [scale_min, scale_max] mm per scan unit) and translation t (N(0, diag²) per
//     axis), so that x = s R x_scan + t = truth.apply(x_scan);
//  5. the order of the points shuffled.
// Deterministic for a given seed (std::mt19937_64; the draw order is part of the contract: the
// tests' seeds were chosen with it).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"

namespace umbrella::fab {

struct SyntheticScanRecipe {
  int inliers = 20000;                     ///< points sampled on the surface; default 20000
  double noise_rel = 0.002;                ///< σ of the normal offset, × target diagonal; default 0.2 %
  double outlier_share = 0.05;             ///< outliers as a share of all points; default 5 %
  double coverage = 0.6;                   ///< share of the target's area that is scanned; default 60 %
  double scale_min = 0.1, scale_max = 10;  ///< true mm per scan unit range (log-uniform); default 0.1..10
  bool random_pose = true;                 ///< false: the scan is in the target frame (identity truth)
  double model_scale = 1;  ///< the built model is this × the target (about the bbox centre); default 1
  /// Coherent local defect: share of the target's area (0: none) offset along the target normal by
  /// defect_height_rel × diagonal (> 0 a bump on the normal side, < 0 a dent). Defaults 0, 0.
  double defect_area_share = 0;
  double defect_height_rel = 0;
  /// Throws InvalidInput for counts < 1, shares outside their range, non-positive scales.
  void validate() const;
};

struct SyntheticScan {
  std::vector<core::Vec3> points;       ///< scan units, shuffled
  Similarity truth;                     ///< x_target = truth.apply(x_scan)
  double mean_abs_noise = 0;            ///< mean |normal offset| of the inliers, mm (the true mean deviation)
  std::size_t outliers = 0;             ///< outliers among `points`
  double defect_height_mm = 0;          ///< the defect's offset along the target normal, mm (0: none)
  std::vector<std::uint8_t> in_defect;  ///< per point: 1 inside the defect (empty without one)
};

/// A synthetic scan of `target` (mm) following `recipe` (see the header comment).
/// Throws InvalidInput for an invalid recipe or a target without area.
SyntheticScan synthetic_scan(const core::TriangleMesh& target, const SyntheticScanRecipe& recipe,
                             unsigned seed);

/// An analytic saddle without symmetries, so its pose is unambiguous even from a partial scan:
/// z = 0.35x² − 0.25y² + 0.08x³ on [−1, 1.2] × [−0.7, 0.8], all × size (mm), as an nx × ny grid of
/// quads split into 2 triangles each. Default 200 mm, 90 × 70 (12 600 triangles, bbox 440 × 300 × 160 mm,
/// diagonal 556 mm).
core::TriangleMesh analytic_saddle(double size = 200, int nx = 90, int ny = 70);

/// Angle (degrees) of the rotation a bᵀ between two rotation matrices.
double rotation_angle_deg(const core::Mat3& a, const core::Mat3& b);

}  // namespace umbrella::fab
