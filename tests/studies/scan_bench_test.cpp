// `bench validate` core (issue #8 "Benchmark"): one small size through the validate code path.
// Only outcomes are asserted (fields finite, pose and deviations recovered), never times.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "umbrella/core/error.hpp"
#include "umbrella/fab/scan/synthetic_scan.hpp"
#include "umbrella/studies/scan_bench.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

TEST(ScanBench, SmallScanThroughTheValidatePath) {
  test::TempDir tmp;
  studies::ScanBenchOptions opt;
  opt.work_dir = tmp.path().string();
  const studies::ScanBenchRow r =
      studies::bench_scan_validation(fab::analytic_saddle(), "saddle", 20000, opt);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.points, r.inliers + r.outliers);
  EXPECT_NEAR(static_cast<double>(r.points), 20000, 2);
  EXPECT_NEAR(static_cast<double>(r.outliers), 1000, 2);
  EXPECT_GT(r.ply_bytes, 12 * r.points);  // float x, y, z per point
  EXPECT_GT(r.heatmap_bytes, 20 * r.points);
  for (double v : {r.generate_seconds, r.write_ply_seconds, r.read_seconds, r.target_read_seconds,
                   r.stages.input, r.stages.target, r.stages.downsample, r.stages.global, r.stages.icp,
                   r.stages.distances, r.stages.statistics, r.stages.coverage, r.validate_seconds,
                   r.report_seconds, r.heatmap_seconds, r.histogram_seconds, r.total_seconds}) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0);
  }
  // The stages are parts of the path's wall time (consistency of the bookkeeping, not speed).
  EXPECT_LE(r.stages.total(), r.validate_seconds * (1 + 1e-9) + 1e-9);
  EXPECT_LE(r.read_seconds + r.validate_seconds + r.write_seconds(), r.total_seconds * (1 + 1e-9) + 1e-9);
  EXPECT_GT(r.points_per_second, 0);
  EXPECT_TRUE(std::isfinite(r.distance_points_per_second));
  EXPECT_GT(r.peak_rss_mb, 0);
  // NaN-safe (a NaN compares false). getrusage's ru_maxrss and /proc's VmHWM are read from counters
  // the kernel syncs lazily: they were seen 0.1–0.3 MiB apart (ru_maxrss the smaller) right after
  // the validate path, hence the slack of 1 MiB.
  EXPECT_GE(r.peak_rss_mb + 1.0, r.case_peak_rss_mb);
  // The pose and the deviations of the known truth (issue #8: 0.5°, 0.5 %, 10 %).
  EXPECT_LT(std::abs(r.scale_error), 0.005);
  EXPECT_LT(r.rotation_error_deg, 0.5);
  EXPECT_LT(r.pose_error_rel, 0.005);
  EXPECT_LT(std::abs(r.mean_deviation_error), 0.10);
  EXPECT_GT(r.rmse_mm, 0);
  EXPECT_LT(r.rmse_rel, 0.01);
  EXPECT_GT(r.coverage, 0.5);
  EXPECT_LT(r.coverage, 0.7);
  EXPECT_GT(static_cast<double>(r.points_trimmed), 0.85 * static_cast<double>(r.outliers));
  EXPECT_TRUE(std::isfinite(r.true_scale));
  EXPECT_TRUE(std::isfinite(r.max_deviation_mm));
  EXPECT_TRUE(std::isfinite(r.p95_deviation_mm));
  // The files are removed afterwards (only the work folder's own files were written).
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
}

TEST(ScanBench, RegistrationFailureIsRecordedNotThrown) {
  // 5 % outliers but 99 % overlap required: registration fails, which the row records.
  studies::ScanBenchOptions opt;
  opt.validation.min_overlap = 0.99;
  const studies::ScanBenchRow r = studies::bench_scan_validation(fab::analytic_saddle(), "saddle", 5000, opt);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(std::isfinite(r.total_seconds));
  EXPECT_FALSE(std::isfinite(r.scale_error));
  EXPECT_TRUE(std::isfinite(r.read_seconds));
  EXPECT_NE(r.error.find("overlap"), std::string::npos) << r.error;
}

TEST(SyntheticScan, FollowsTheRecipe) {
  fab::SyntheticScanRecipe rc;
  rc.inliers = 3000;
  const auto target = fab::analytic_saddle();
  const auto a = fab::synthetic_scan(target, rc, 7), b = fab::synthetic_scan(target, rc, 7);
  EXPECT_EQ(a.points, b.points);  // deterministic per seed
  EXPECT_EQ(a.points.size(), 3000 + a.outliers);
  EXPECT_NEAR(static_cast<double>(a.outliers), 0.05 / 0.95 * 3000, 1);
  EXPECT_GE(a.truth.scale, rc.scale_min);
  EXPECT_LE(a.truth.scale, rc.scale_max);
  EXPECT_NEAR(a.truth.rotation.determinant(), 1, 1e-12);
  // Mean |N(0, σ)| = σ √(2/π), σ = 0.2 % of the diagonal.
  const double sigma = rc.noise_rel * core::bounding_box(target.vertices).diagonal();
  EXPECT_NEAR(a.mean_abs_noise / (sigma * std::sqrt(2 / M_PI)), 1, 0.05);
  rc.coverage = 0;
  EXPECT_THROW(fab::synthetic_scan(target, rc, 7), InvalidInput);
}

}  // namespace
}  // namespace umbrella
