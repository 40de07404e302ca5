#pragma once
// Umbrella heights from conformal scale factors (paper eq. (1), inverted; method-notes §1.5).
//
// The rest footprint edge is L = m + 2√3·margin (+ √3·t with pivots). A cell whose footprint must
// grow by σ when deployed to plate separation s gets the full height
//   H_full = sqrt(((σ−1)·m/√3 + 2·margin·σ + σ·t)² + (s − t)²) + t          (pivots)
//   H_full = sqrt(((σ−1)·m/√3 + 2·margin·σ)² + (s − t)²)                    (no pivots)
// split symmetrically H^t = H^b = H_full/2. This is the authors' generator formula; it reduces to
// the inverse of eq. (1) for margin = 0, no pivots.
#include <vector>

#include "umbrella/core/design.hpp"

namespace umbrella::design {

/// Rest footprint edge length L, mm.
double rest_footprint_edge(const core::DesignParameters& p);
/// H_full(σ), mm (see above). Throws InvalidInput for σ <= 0.
double full_height_from_scale(double sigma, const core::DesignParameters& p);
/// The σ whose full height is the minimum (H_min = 2·p.min_height): the σ the smallest cell gets
/// after the uniform rescaling (the authors' getTargetScaling:
/// σ* = (m + √3·sqrt(H_min² − (s−t)²)) / L). Throws InvalidInput when H_min <= s − t.
double min_height_scale(const core::DesignParameters& p);

/// Per-cell σ from a lift: the footprint triangle (rest, mm) and its image on the target (mm).
/// σ is the length scale sqrt(A_target / A_footprint) = det(∇f̃ᵀ∇f̃)^¼ (for a conformal lift
/// ∇f̃ᵀ∇f̃ = σ² I; the paper's sqrt(det(·)) written literally is the area ratio σ²; the authors'
/// data use the length scale).
double cell_scale_factor(const core::Vec2& a, const core::Vec2& b, const core::Vec2& c, const core::Vec3& A,
                         const core::Vec3& B, const core::Vec3& C);

struct HeightReport {
  std::vector<int> clamped_cells;  ///< cells whose σ was below min_height_scale (raised to it)
  double sigma_min = 0, sigma_max = 0;
};

/// Heights per cell: σ clamped from below to min_height_scale(p) (the cells are reported), then
/// H^t = H^b = H_full(σ)/2. `sigma` is updated in place to the clamped values.
std::vector<double> heights_from_scales(std::vector<double>& sigma, const core::DesignParameters& p,
                                        HeightReport* report = nullptr);

}  // namespace umbrella::design
