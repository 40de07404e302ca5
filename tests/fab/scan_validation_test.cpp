// Scan validation on synthetic scans with a known truth (issue #8 "Done when").
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "scan_test_support.hpp"
#include "scan_test_targets.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"

namespace umbrella {
namespace {
using core::Vec3;
using ::umbrella::test::make_scan;
using ::umbrella::test::ScanRecipe;

const core::TriangleMesh& dome() {
  return ::umbrella::test::reference_dome_target();
}
const core::TriangleMesh& saddle() {
  return ::umbrella::test::default_analytic_saddle();
}

void expect_truth_recovered(const fab::ScanValidationReport& r, const ::umbrella::test::SyntheticScan& s,
                            bool axis_symmetric) {
  const auto& T = r.registration.transform;
  EXPECT_NEAR(T.scale / s.truth.scale, 1.0, 0.005) << "scale " << T.scale << " vs " << s.truth.scale;
  // The final stage ran on every scan point (fewer than final_points) and settled.
  EXPECT_EQ(r.registration.final_points, s.points.size());
  EXPECT_GT(r.registration.final_iterations, 0);
  EXPECT_TRUE(r.registration.converged);
  if (axis_symmetric) {
    // The dome is a hemisphere with a circular rim: its pose is defined up to a turn about z, and
    // a partial scan may slide along the sphere, held only by the points past the rim. With 60 %
    // seen, the scanned rim spans little more than a half circle, and a tilt that lifts its middle
    // moves only the ends of the arc past the rim: the data pin that tilt to a few degrees only
    // (issue #8 sweep over seeds 1–20: 0.1°–4.4°, median 2.4°; in 18 of them the fitted pose fits
    // the scan better than the true one, by Δχ² up to 21, the spread of a 7-parameter fit: no
    // estimator from these distances does much better). Scale, deviations and coverage are right
    // because the slide maps the sphere onto itself.
    const core::Mat3 E = T.rotation * s.truth.rotation.transpose();
    const double tilt = std::acos(std::clamp((E * Vec3::UnitZ()).dot(Vec3::UnitZ()), -1.0, 1.0)) * 180 / M_PI;
    EXPECT_LT(tilt, 6.0);
  } else {
    EXPECT_LT(::umbrella::test::angle_between_deg(T.rotation, s.truth.rotation), 0.5);
  }
  EXPECT_NEAR(r.deviation.mean / s.mean_abs_noise, 1.0, 0.10)
      << "mean " << r.deviation.mean << " truth " << s.mean_abs_noise;
  EXPECT_GT(r.coverage, 0.5);
  EXPECT_LT(r.coverage, 0.7);
  // Outliers are counted, not hidden: almost all of the injected ones, hardly any inlier.
  EXPECT_GT(static_cast<double>(r.points_trimmed), 0.85 * static_cast<double>(s.outliers));
  EXPECT_LT(static_cast<double>(r.points_trimmed), 1.02 * static_cast<double>(s.outliers));
  EXPECT_EQ(r.points_used + r.points_trimmed, s.points.size());
  EXPECT_GE(r.deviation_all.max, r.deviation.max);
}

class DomeScan : public ::testing::TestWithParam<unsigned> {};
TEST_P(DomeScan, RecoversPoseScaleAndNoiseLevel) {
  const auto s = make_scan(dome(), ScanRecipe{}, GetParam());
  const auto r = fab::validate_scan(s.points, dome());
  expect_truth_recovered(r, s, true);
}
// Seed 18: the largest tilt of the sweep (4.4°).
INSTANTIATE_TEST_SUITE_P(Seeds, DomeScan, ::testing::Values(11u, 13u, 18u));

class SaddleScan : public ::testing::TestWithParam<unsigned> {};
TEST_P(SaddleScan, RecoversPoseScaleAndNoiseLevel) {
  const auto s = make_scan(saddle(), ScanRecipe{}, GetParam());
  const auto r = fab::validate_scan(s.points, saddle());
  expect_truth_recovered(r, s, false);
  EXPECT_EQ(r.registration.symmetric_candidates, 0);
}
// Seeds 3 and 6: reported over the bounds in issue #8; 7 and 20: the largest rotation errors of a
// 30-seed sweep (0.31°, 0.47°). That is the statistical spread of the fit at this noise and
// coverage: over seeds 1–20 the true pose fits the scan worse than the fitted one, by Δχ² 1–18
// (15 for seed 20), as expected of a 7-parameter fit.
INSTANTIATE_TEST_SUITE_P(Seeds, SaddleScan, ::testing::Values(3u, 6u, 7u, 20u, 21u, 22u));

// Fills freed heap blocks of the sizes small map nodes use with huge numbers, so that memory a
// container hands out without initialising it is not zero by luck (a fresh process's heap is).
void dirty_small_heap_blocks() {
  std::vector<std::vector<double>> blocks;
  for (int i = 0; i < 20000; ++i) blocks.emplace_back(3 + i % 5, 1e300);
}

// The target's edge pseudo-normals were summed into default-constructed (uninitialised) vectors:
// in a process whose heap had been used, the signed distances, and with them the robust fit and
// the reported mean, depended on leftover memory (seen as a changed mean_signed from Python).
TEST(ScanValidation, ResultDoesNotDependOnLeftoverHeapMemory) {
  ScanRecipe rc;
  rc.coverage = 1.0;
  const auto s = make_scan(saddle(), rc, 41);
  const auto clean = fab::validate_scan(s.points, saddle());
  dirty_small_heap_blocks();
  const auto dirty = fab::validate_scan(s.points, saddle());
  EXPECT_TRUE(std::isfinite(dirty.deviation.mean_signed));
  EXPECT_EQ(dirty.deviation.mean_signed, clean.deviation.mean_signed);
  EXPECT_EQ(dirty.deviation.max, clean.deviation.max);
  EXPECT_EQ(dirty.registration.transform.translation, clean.registration.transform.translation);
}

TEST(ScanValidation, FixedScaleShowsUniformUnderDeployment) {
  // A metric scan of a model 3 % smaller than the target: the rigid fit at scale 1 shows the
  // deviation, the free similarity fit exposes the scale ratio 1/0.97.
  ScanRecipe rc;
  rc.scale_min = rc.scale_max = 1;
  rc.model_scale = 0.97;
  auto s = make_scan(saddle(), rc, 31);
  fab::ScanValidationOptions o;
  o.scale.mode = fab::ScaleMode::Fixed;
  const auto r = fab::validate_scan(s.points, saddle(), o);
  EXPECT_DOUBLE_EQ(r.registration.transform.scale, 1.0);
  EXPECT_NEAR(r.similarity.transform.scale, 1 / 0.97, 0.005);
  // A uniform shrink of a gently curved surface barely shows in a rigid fit: the free scale does.
  // Residuals in scan units (the objective both fits minimise, with the same outlier threshold):
  // in mm the free fit's are stretched by its scale.
  EXPECT_LT(r.similarity.rmse_mm / r.similarity.transform.scale,
            r.registration.rmse_mm / r.registration.transform.scale);
}

TEST(ScanValidation, SmoothDeviationWithLittleNoiseKeepsTheRobustScaleSensible) {
  // Issue 20: the robust fit's noise scale is the scan's local scatter, but a model that deviates
  // smoothly from the target (3 % small) scanned with little noise (σ = 0.02 % of the diagonal)
  // would then leave most points beyond the Tukey cutoff; the scale is floored at a quarter of the
  // robust spread of the distances (here 1.34 × the noise; the local scatter alone gives 0.95 ×).
  ScanRecipe rc;
  rc.scale_min = rc.scale_max = 1;
  rc.model_scale = 0.97;
  rc.noise_rel = 0.0002;
  const auto s = make_scan(saddle(), rc, 33);
  fab::ScanValidationOptions o;
  o.scale.mode = fab::ScaleMode::Fixed;
  const auto r = fab::validate_scan(s.points, saddle(), o);
  const double noise = rc.noise_rel * core::bounding_box(saddle().vertices).diagonal();
  EXPECT_GT(r.registration.noise_mm, 1.2 * noise) << "the floor did not apply";
  EXPECT_NEAR(r.similarity.transform.scale, 1 / 0.97, 0.005);
  EXPECT_LT(::umbrella::test::angle_between_deg(r.similarity.transform.rotation, s.truth.rotation), 0.5);
}

TEST(ScanValidation, CoverageCountsTheScanNotStrayPoints) {
  // 60 % of the saddle seen, 15 % outliers: the outliers that fall within the outlier threshold of
  // the unseen part are not trimmed. Counting any point within tolerance, they "cover" most of it
  // (and more as the scan gets denser: 99 % at 5 M points with 5 % outliers, bench validate); the
  // density floor counts the scan alone.
  ScanRecipe rc;
  rc.inliers = 50000;
  rc.outlier_share = 0.15;
  rc.random_pose = false;
  const auto s = make_scan(saddle(), rc, 61);
  fab::ScanValidationOptions o;
  o.scale.mode = fab::ScaleMode::Fixed;
  o.trim_fraction = 0.2;
  o.coverage_tolerance_rel = 0.02;  // a wider tolerance: stray points cover more of the unseen part
  o.registration_points = 800;      // the pose is not what this test is about
  o.final_points = 5000;
  const auto r = fab::validate_scan(s.points, saddle(), o);
  EXPECT_GT(r.coverage, 0.58);
  EXPECT_LT(r.coverage, 0.70);  // 60 % seen + the tolerance band along the cut
  o.coverage_min_density = 0;
  const auto any = fab::validate_scan(s.points, saddle(), o);
  EXPECT_GT(any.coverage, r.coverage + 0.1) << "stray points no longer cover the unseen part?";
}

TEST(ScanValidation, KnownDistanceFixesTheScale) {
  ScanRecipe rc;
  auto s = make_scan(saddle(), rc, 41);
  fab::ScanValidationOptions o;
  o.scale.mode = fab::ScaleMode::KnownDistance;
  o.scale.point_a = s.points[0];
  o.scale.point_b = s.points[1];
  o.scale.true_distance_mm = s.truth.scale * (s.points[0] - s.points[1]).norm();
  const auto r = fab::validate_scan(s.points, saddle(), o);
  EXPECT_NEAR(r.registration.transform.scale / s.truth.scale, 1.0, 1e-12);
  EXPECT_NEAR(r.similarity.transform.scale / s.truth.scale, 1.0, 0.005);
  EXPECT_LT(::umbrella::test::angle_between_deg(r.registration.transform.rotation, s.truth.rotation), 0.5);
}

TEST(ScanValidation, SphereIsNotTheSaddle) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> N(0, 1);
  std::vector<Vec3> sphere;
  for (int i = 0; i < 20000; ++i) sphere.push_back(Vec3(N(rng), N(rng), N(rng)).normalized() * 3.0);
  EXPECT_THROW(fab::validate_scan(sphere, saddle()), SolverError);
}

TEST(ScanValidation, RandomBlobIsNotTheSaddle) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> N(0, 1);
  std::vector<Vec3> blob;
  for (int i = 0; i < 20000; ++i) blob.emplace_back(N(rng), 0.7 * N(rng), 0.4 * N(rng));
  EXPECT_THROW(fab::validate_scan(blob, saddle()), SolverError);
}

TEST(ScanValidation, RejectsBadInput) {
  std::vector<Vec3> pts(100, Vec3(1, 2, 3));
  pts[5] = Vec3(1, 2, 3) + Vec3::UnitX();
  pts[7].y() = std::nan("");
  try {
    fab::validate_scan(pts, saddle());
    FAIL() << "NaN accepted";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "scan: point 7 has a non-finite coordinate");
  }
  EXPECT_THROW(fab::validate_scan({}, saddle()), InvalidInput);
  EXPECT_THROW(fab::validate_scan(pts, core::TriangleMesh{}), InvalidInput);
  fab::ScanValidationOptions o;
  o.trim_fraction = 0.7;
  EXPECT_THROW(o.validate(), InvalidInput);
}

TEST(ScanValidation, ColourMapIsDivergingAndSaturates) {
  EXPECT_EQ(fab::deviation_color(0, 1), (std::array<std::uint8_t, 3>{255, 255, 255}));
  EXPECT_EQ(fab::deviation_color(5, 1), (std::array<std::uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(fab::deviation_color(-1, 1), (std::array<std::uint8_t, 3>{0, 0, 255}));
}

}  // namespace
}  // namespace umbrella
