// Heights from scale factors (method-notes §1.5) and the clamp to the minimum height.
#include <gtest/gtest.h>

#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/heights.hpp"

namespace umbrella::design {
namespace {

TEST(Heights, MinHeightScaleGivesTheMinimumHeight) {
  core::DesignParameters p;  // t = 3, m = 30, s = 15, min height 32 per side
  EXPECT_NEAR(rest_footprint_edge(p), 30 + std::sqrt(3.0) * 3, 1e-12);
  // With pivots the authors' scaling lands at H_full = H_min + t (64 + 3).
  EXPECT_NEAR(full_height_from_scale(min_height_scale(p), p), 67.0, 1e-9);
  EXPECT_NEAR(min_height_scale(p), 3.9460, 1e-4);  // the reference dome's smallest σ is 3.946
  p.pivots = false;
  EXPECT_NEAR(rest_footprint_edge(p), 30.0, 1e-12);
  EXPECT_NEAR(full_height_from_scale(min_height_scale(p), p), 64.0, 1e-9);
}

TEST(Heights, NoPivotFormulaInvertsTheFootprintGrowth) {
  // Without pivots the footprint grows by (σ−1)m = sqrt(3 H_full² − 3 (s−t)²) (eq. (1) with the
  // generator's deployed gap s − t).
  core::DesignParameters p;
  p.pivots = false;
  for (double sigma : {1.5, 3.0, 7.0}) {
    const double H = full_height_from_scale(sigma, p), g = p.target_spacing() - p.thickness;
    EXPECT_NEAR((p.plate_edge + std::sqrt(3 * H * H - 3 * g * g)) / p.plate_edge, sigma, 1e-12);
  }
}

TEST(Heights, ClampsLowCellsAndNamesThem) {
  core::DesignParameters p;
  std::vector<double> sigma{5.0, 2.0, 4.5, 1.0};
  HeightReport rep;
  const auto h = heights_from_scales(sigma, p, &rep);
  EXPECT_EQ(rep.clamped_cells, (std::vector<int>{1, 3}));
  EXPECT_NEAR(h[1], 33.5, 1e-9);
  EXPECT_NEAR(h[3], 33.5, 1e-9);
  EXPECT_NEAR(sigma[1], min_height_scale(p), 1e-12);
  EXPECT_NEAR(h[0], 0.5 * full_height_from_scale(5.0, p), 1e-12);
  EXPECT_GT(h[0], h[2]);
  EXPECT_NEAR(rep.sigma_max, 5.0, 1e-12);
}

TEST(Heights, CellScaleFactorIsTheLengthScale) {
  const core::Vec2 a(0, 0), b(1, 0), c(0.5, std::sqrt(3.0) / 2);
  EXPECT_NEAR(cell_scale_factor(a, b, c, {0, 0, 0}, {0, 0, 3}, {0, 1.5 * std::sqrt(3.0), 1.5}), 3.0, 1e-12);
}

TEST(Heights, RejectsBadInput) {
  core::DesignParameters p;
  EXPECT_THROW(full_height_from_scale(0.0, p), InvalidInput);
  p.min_height = 5;  // 10 mm full height < s − t = 12 mm
  try {
    min_height_scale(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "min height (10 mm full) must exceed the deployed plate gap s - t = 12 mm");
  }
}

}  // namespace
}  // namespace umbrella::design
