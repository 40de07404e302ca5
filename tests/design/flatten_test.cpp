// Free-boundary conformal flattening against analytic answers: a flat disk maps with no
// distortion; a spherical cap maps like the stereographic projection, whose scale factor
// (surface/flat) is ∝ 2 cos²(θ/2) at polar angle θ, up to the global similarity.
#include <gtest/gtest.h>

#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/flatten.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/design/target_surface.hpp"

namespace umbrella::design {
namespace {
using core::Vec3;

double polar_angle(const Vec3& p, double R, double theta_rim) {
  // Sphere centre at z = −R cos θ_rim (the rim lies in z = 0).
  const Vec3 c(0, 0, -R * std::cos(theta_rim));
  return std::acos(std::clamp((p - c).z() / R, -1.0, 1.0));
}

TEST(Flatten, FlatDiskIsUndistorted) {
  const auto disk = prepare_target(saddle(300.0, 0.0, 10));
  FlattenOptions lscm;
  lscm.method = FlattenMethod::Lscm;
  const Flattening f = flatten_conformal(disk, lscm);
  EXPECT_EQ(f.report.method, "lscm");
  EXPECT_EQ(f.report.flipped_triangles, 0);
  EXPECT_NEAR(f.report.qc_max, 1.0, 1e-6);
  EXPECT_NEAR(f.report.log_scale_min, 0.0, 1e-6);
  EXPECT_NEAR(f.report.log_scale_max, 0.0, 1e-6);
  // Normalised: centroid at 0, the flat disk is the disk itself up to a rotation.
  for (std::size_t i = 0; i < disk.vertices.size(); ++i)
    EXPECT_NEAR(f.uv[i].norm(), disk.vertices[i].head<2>().norm(), 1e-6);
  EXPECT_EQ(f.boundary.size(), 60u);
}

class CapFlattening : public ::testing::TestWithParam<std::tuple<double, FlattenMethod>> {};

TEST_P(CapFlattening, ScaleFactorRatioMatchesStereographicProjection) {
  const double ratio = std::get<0>(GetParam()), D = 400.0, R = D / 2;
  const double theta_rim = std::acos(1 - 2 * ratio);
  const auto cap = prepare_target(spherical_cap(D, ratio, 24));
  FlattenOptions opt;
  opt.method = std::get<1>(GetParam());
  const Flattening f = flatten_conformal(cap, opt);
  EXPECT_EQ(f.report.flipped_triangles, 0);
  EXPECT_LT(f.report.qc_mean, 1.05);  // discretisation of the ring mesh
  // Innermost faces (the central fan) against outermost faces (the last ring: the last 6(2n−1)).
  const int n = 24, outer = 6 * (2 * n - 1);
  const int nf = static_cast<int>(cap.faces.size());
  auto mean_over = [&](int from, int to, double& u, double& expected) {
    u = expected = 0;
    for (int k = from; k < to; ++k) {
      const auto& t = cap.faces[k];
      const Vec3 c = (cap.vertices[t[0]] + cap.vertices[t[1]] + cap.vertices[t[2]]) / 3.0;
      const double th = polar_angle(c, R, theta_rim);
      u += f.face_log_scale[k];
      expected += std::log(2 * std::pow(std::cos(0.5 * th), 2));
    }
    u /= (to - from);
    expected /= (to - from);
  };
  double u_in, e_in, u_out, e_out;
  mean_over(0, 6, u_in, e_in);
  mean_over(nf - outer, nf, u_out, e_out);
  const double measured = std::exp(u_in - u_out), analytic = std::exp(e_in - e_out);
  EXPECT_NEAR(measured / analytic, 1.0, 0.03)
      << "cap " << ratio << ": centre/rim scale ratio " << measured << ", stereographic " << analytic;
}

INSTANTIATE_TEST_SUITE_P(Caps, CapFlattening,
                         ::testing::Combine(::testing::Values(0.3, 0.5, 0.7),
                                            ::testing::Values(FlattenMethod::Lscm, FlattenMethod::Bff)));

TEST(Flatten, BffOfAFlatDiskIsTheDisk) {
  const auto disk = prepare_target(saddle(300.0, 0.0, 10));
  FlattenOptions opt;
  opt.method = FlattenMethod::Bff;
  const Flattening f = flatten_conformal(disk, opt);
  EXPECT_EQ(f.report.method, "bff");
  EXPECT_EQ(f.report.flipped_triangles, 0);
  EXPECT_NEAR(f.report.qc_max, 1.0, 1e-6);
  for (std::size_t i = 0; i < disk.vertices.size(); ++i)
    EXPECT_NEAR(f.uv[i].norm(), disk.vertices[i].head<2>().norm(), 1e-6);
}

TEST(Flatten, BffHasLessAreaDistortionThanLscmOnTheReferenceDome) {
  // BFF with u = 0 on the boundary is the conformal map of least area distortion; LSCM's two pins
  // pick another one of the (Möbius-related) conformal maps of the unevenly meshed dome.
  const auto dome =
      prepare_target(import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz").target);
  FlattenOptions lscm, bff;
  lscm.method = FlattenMethod::Lscm;
  bff.method = FlattenMethod::Bff;
  const double lscm_spread = flatten_conformal(dome, lscm).report.area_distortion_ratio;
  const double bff_spread = flatten_conformal(dome, bff).report.area_distortion_ratio;
  EXPECT_LT(bff_spread, 0.9 * lscm_spread) << "bff " << bff_spread << ", lscm " << lscm_spread;
  EXPECT_THROW(flatten_method_from_string("abf"), InvalidInput);
}

TEST(FlatMap, LiftInterpolatesAndExtrapolates) {
  const auto disk = prepare_target(saddle(300.0, 50.0, 12));
  const Flattening f = flatten_conformal(disk);
  const FlatMap map(f);
  // Every flat vertex lifts to its surface vertex.
  for (std::size_t i = 0; i < disk.vertices.size(); i += 17) {
    EXPECT_TRUE(map.contains(f.uv[i] * 0.999));
    EXPECT_LT((map.lift(f.uv[i]) - disk.vertices[i]).norm(), 1e-6);
  }
  const auto [lo, hi] = map.bounds();
  EXPECT_FALSE(map.contains(hi * 1.5));
  EXPECT_TRUE(map.lift(hi * 1.5).allFinite());
}

}  // namespace
}  // namespace umbrella::design
