// Deployment acceptance (issue 3): the dome and the saddle deploy, the dome's deviation lies in
// the authors' range, and both agree joint by joint with the authors' deployed states after the
// best rigid alignment.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "shared_states.hpp"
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

}  // namespace
}  // namespace umbrella::simulate
