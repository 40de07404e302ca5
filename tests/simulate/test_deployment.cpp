// Deployment acceptance (issue 3): the dome and the saddle deploy, the dome's deviation lies in
// the authors' range, and both agree joint by joint with the authors' deployed states after the
// best rigid alignment.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>

#include "shared_states.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {
namespace {

// RMS distance between our deployed joints and the reference ones after the best rigid motion.
double aligned_rms(const std::vector<Vec3>& ours, const nlohmann::json& ref, double ref_scale) {
  const int n = static_cast<int>(ours.size());
  EXPECT_EQ(static_cast<int>(ref.size()), n);
  Eigen::MatrixXd A(3, n), B(3, n);
  for (int i = 0; i < n; ++i) {
    A.col(i) = ours[i];
    for (int k = 0; k < 3; ++k) B(k, i) = ref[i][k].get<double>() * ref_scale;
  }
  const Eigen::Matrix4d T = Eigen::umeyama(A, B, false);
  const Eigen::MatrixXd Aa = (T.topLeftCorner<3, 3>() * A).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((Aa - B).colwise().squaredNorm().mean());
}

TEST(Deployment, DomeMatchesTheAuthors) {
  const core::Design& d = test_states::dome_design();
  const Model& m = test_states::deployed_dome().model;
  const DeploymentReport& r = test_states::deployed_dome().report;
  ASSERT_TRUE(r.converged) << r.reason;
  // Authors' simulator: 1.346 % (paper Fig. 10).
  EXPECT_GE(r.deviation.max_rel, 0.010);
  EXPECT_LE(r.deviation.max_rel, 0.017);
  const auto ref = nlohmann::json::parse(
      core::read_file_maybe_gzip(UMBRELLA_DATA_DIR "/hemisphere_5t_deployed_reference.json.gz"));
  const double rms =
      aligned_rms(joint_positions_mm(m), ref["deformed_physical_joints"], ref["bbox_diagonal"]);
  EXPECT_LE(rms, 0.005 * d.target_bbox_diagonal());
  EXPECT_LT(r.gradient_norm, 1e-8);
  // Every enabled term is listed; the final state has (almost) no attraction energy.
  EXPECT_EQ(r.terms,
            (std::vector<std::string>{"rod_elastic", "actuators", "angle_barrier", "target_attraction"}));
}

TEST(Deployment, SaddleMatchesTheAuthors) {
  const core::Design d = design::import_reference_file(UMBRELLA_DATA_DIR "/saddle_5t.json.gz");
  Model m(d);
  const DeploymentReport r = deploy(m, DeploymentOptions{});
  ASSERT_TRUE(r.converged) << r.reason;
  const auto ref = nlohmann::json::parse(
      core::read_file_maybe_gzip(UMBRELLA_DATA_DIR "/saddle_5t_deployed_reference.json"));
  const double rms =
      aligned_rms(joint_positions_mm(m), ref["deployed_joint_positions"], ref["bbox_diagonal"]);
  EXPECT_LE(rms, 0.005 * d.target_bbox_diagonal());
  // The final check starts indefinite (the saddle's soft modes): the Hessian modification with
  // the full mass matrix (the default) is what this run exercises.
  int indefinite = 0;
  for (const auto& round : r.rounds) indefinite += round.indefinite_iterations;
  EXPECT_GT(indefinite, 0);
}

// Our faster continuation reaches the authors'-settings equilibrium of the dome (not merely one
// as close to the target) in fewer Newton iterations: intermediate rounds stop at |g| < 1e-3,
// and the non-monotone line search keeps full steps where the monotone rule halves them.
TEST(Deployment, FastContinuationReachesTheSameDome) {
  const test_states::Deployed& authors = test_states::deployed_dome();
  Model m(test_states::dome_design());
  DeploymentOptions opt;
  use_fast_continuation(opt);
  EXPECT_GT(opt.round_tolerance, opt.newton.gradient_tolerance);
  EXPECT_GT(opt.newton.nonmonotone_window, 1);
  const DeploymentReport r = deploy(m, opt);
  ASSERT_TRUE(r.converged) << r.reason;
  EXPECT_LT(r.gradient_norm, 1e-8);
  const auto a = joint_positions_mm(authors.model), b = joint_positions_mm(m);
  double worst = 0;
  for (std::size_t j = 0; j < a.size(); ++j) worst = std::max(worst, (a[j] - b[j]).norm());
  EXPECT_LT(worst, 1e-6 * test_states::dome_design().target_bbox_diagonal());
  EXPECT_NEAR(r.deviation.max_rel, authors.report.deviation.max_rel, 1e-7);
  // Intermediate rounds end where the looser tolerance says (the last one at the final tolerance).
  ASSERT_EQ(r.rounds.size(), opt.weights.size() + 1);
  for (std::size_t k = 0; k + 1 < opt.weights.size(); ++k) EXPECT_LT(r.rounds[k].gradient_norm, 1e-3);
  EXPECT_LT(r.newton_iterations, 0.85 * authors.report.newton_iterations)
      << r.newton_iterations << " against " << authors.report.newton_iterations;
}

// The speed/accuracy study's reference solve (16 edges per segment, |g| < 1e-10): near the end the
// remaining gradient lies in stiff directions whose energy decrease (about 1e-17) is below the
// energy's precision, so the line search accepts the full Newton step by the decrease of |g|
// (without that rule this solve stopped at |g| = 1.5e-7 with "line search failed").
TEST(Deployment, TightToleranceConvergesInTheRoundOffRegime) {
  DeploymentOptions opt;
  opt.model.edges_per_segment = 16;
  opt.newton.gradient_tolerance = 1e-10;
  Model m(test_states::dome_design(), opt.model);
  const DeploymentReport r = deploy(m, opt);
  ASSERT_TRUE(r.converged) << r.reason;
  for (const auto& round : r.rounds) EXPECT_LT(round.gradient_norm, 1e-10);
  EXPECT_NEAR(r.deviation.max_rel, 0.01343, 2e-4);
}

TEST(Deployment, RejectsBadContinuationSettings) {
  DeploymentOptions opt;
  opt.round_tolerance = -1e-3;
  EXPECT_THROW(opt.validate(), Error);
  opt.round_tolerance = std::nan("");
  EXPECT_THROW(opt.validate(), Error);
  opt.round_tolerance = 1e-3;
  opt.newton.nonmonotone_window = 0;
  EXPECT_THROW(opt.validate(), Error);
  opt.newton.nonmonotone_window = 10;
  EXPECT_NO_THROW(opt.validate());
}

}  // namespace
}  // namespace umbrella::simulate
