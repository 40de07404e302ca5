// Analyses of the deployed dome: plate forces, stiffness modes, deployment-path energy
// (bistability, paper Fig. 13), and the deployed-state file round trip.
#include <gtest/gtest.h>

#include "shared_states.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::simulate {
namespace {

TEST(Analysis, PlateForcesBalanceAcrossEachActuator) {
  const Model& m = test_states::deployed_dome().model;
  const auto f = plate_forces(m);
  ASSERT_EQ(f.size(), 2 * m.design().umbrellas.size());
  double scale = 0;
  for (const auto& p : f) {
    EXPECT_TRUE(std::isfinite(p.separation_n) && std::isfinite(p.tangential_n) &&
                std::isfinite(p.torque_nmm));
    scale = std::max(scale, std::abs(p.separation_n));
  }
  EXPECT_GT(scale, 0);
  // At equilibrium the actuator (a function of q_t − q_b) pushes both plates equally: the
  // separation forces of the top and bottom plate of each umbrella agree.
  for (std::size_t u = 0; u < f.size() / 2; ++u)
    EXPECT_NEAR(f[2 * u].separation_n, f[2 * u + 1].separation_n, 1e-3 * scale) << "umbrella " << u;
}

// The rigid-motion basis is what it claims: moving the variables along a column moves every rod
// vertex and material frame rigidly, to first order (the error is O(h²), a wrong component such
// as the material angles' spin would leave an O(h) error).
TEST(Analysis, RigidMotionBasisMovesTheStructureRigidly) {
  Model m = test_states::deployed_dome().model;
  m.reset_parametrization();
  const Eigen::MatrixXd B = rigid_motion_basis(m);
  ASSERT_EQ(B.cols(), 6);
  const RodGeometry g0 = m.rod_geometry();
  Vec3 c = Vec3::Zero();
  for (std::size_t j = 0; j < m.joints().size(); ++j) c += m.joint_position(static_cast<int>(j));
  c /= static_cast<double>(m.joints().size());
  for (const double h : {1e-4, 1e-5}) {
    for (int k = 0; k < 6; ++k) {
      Model moved = m;
      moved.set_x(m.x() + h * B.col(k));
      const RodGeometry g = moved.rod_geometry();
      const Eigen::Matrix3d R =
          k < 3 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(h, Vec3::Unit(k - 3)).toRotationMatrix();
      const Vec3 t = k < 3 ? Vec3(h * Vec3::Unit(k)) : Vec3::Zero();
      double err = 0;
      for (std::size_t s = 0; s < g.vertices.size(); ++s) {
        for (std::size_t v = 0; v < g.vertices[s].size(); ++v)
          err = std::max(err, (g.vertices[s][v] - (R * (g0.vertices[s][v] - c) + c + t)).norm());
        for (std::size_t e = 0; e < g.d1[s].size(); ++e)
          err = std::max(err, (g.d1[s][e] - R * g0.d1[s][e]).norm());
      }
      EXPECT_LT(err, 20 * h * h) << "column " << k << ", h = " << h;
    }
  }
}

TEST(Analysis, StiffnessModesStartWithSixRigidMotions) {
  Model m = test_states::deployed_dome().model;
  const auto modes = stiffness_modes(m, DeploymentOptions{}, 10);
  ASSERT_EQ(modes.eigenvalues.size(), 16u);
  EXPECT_EQ(modes.rigid_modes, 6);
  EXPECT_EQ(modes.nonrigid_modes, 10);
  const double lowest = modes.lowest_nontrivial;
  EXPECT_GT(lowest, 0);
  for (std::size_t i = 0; i < modes.eigenvalues.size(); ++i) {
    EXPECT_EQ(modes.rigid[i], i < 6) << i;
    if (modes.rigid[i]) {
      EXPECT_LT(std::abs(modes.eigenvalues[i]), 1e-4 * lowest) << i;
      EXPECT_GT(modes.rigid_share[i], 0.999) << i;
    } else {
      EXPECT_LT(modes.rigid_share[i], 1e-3) << i;
    }
  }
}

// Issue 21: with 6 modes asked for, the 6th (a rigid rotation, 1.6e-5) was reported as the
// stiffness. Now the count asked for is of non-rigid modes, and the answer does not depend on
// it: the authors' dome at spacing factor 5 has 0.0981 and 0.0986 (their analysis).
TEST(Analysis, LowestNonRigidModeDoesNotDependOnTheCountAskedFor) {
  for (const int count : {6, 8, 16}) {
    Model m = test_states::deployed_dome().model;
    const auto modes = stiffness_modes(m, DeploymentOptions{}, count);
    EXPECT_EQ(modes.rigid_modes, 6) << count;
    EXPECT_EQ(modes.nonrigid_modes, count);
    EXPECT_NEAR(modes.lowest_nontrivial, 0.0981, 0.0005) << count;
    std::vector<double> nonrigid;
    for (std::size_t i = 0; i < modes.eigenvalues.size(); ++i)
      if (!modes.rigid[i]) nonrigid.push_back(modes.eigenvalues[i]);
    ASSERT_GE(nonrigid.size(), 2u);
    EXPECT_NEAR(nonrigid[1], 0.0986, 0.0005) << count;
  }
}

// The analysed energy is stationary at the state deploy() converged to, and far from it under
// a scene the state was not deployed with (another spacing factor, partial actuation).
TEST(Analysis, StationarityTellsTheStatesSceneFromAnother) {
  Model m = test_states::deployed_dome().model;
  // deploy() stops at |g| < 1e-8 (100× that at round-off); `analyze` refuses above 1000×.
  EXPECT_LT(analysed_gradient_norm(m, DeploymentOptions{}), 1e-6);
  DeploymentOptions factor6;
  factor6.spacing_factor = 6;
  EXPECT_GT(analysed_gradient_norm(m, factor6), 1e-2);
  DeploymentOptions partial;
  partial.actuated = {0, 1, 2};
  EXPECT_GT(analysed_gradient_norm(m, partial), 1e-4);
}

TEST(Analysis, DeploymentPathHasAnEnergyBarrier) {
  Model m = test_states::deployed_dome().model;
  const auto path = deployment_path(m, DeploymentOptions{}, 6);
  ASSERT_EQ(path.samples.size(), 6u + 1 + 3);
  for (const auto& s : path.samples) EXPECT_TRUE(s.converged) << s.lambda;
  EXPECT_TRUE(path.has_interior_barrier);
  EXPECT_NE(deployment_path_svg(path).find("<polyline"), std::string::npos);
}

TEST(Analysis, DeployedStateRoundTripsExactly) {
  const Model& m = test_states::deployed_dome().model;
  DeploymentOptions scene;
  scene.actuated = {3, 1};
  scene.umbrella_spacing_factors = {{3, 6.5}};
  scene.gravity = true;
  scene.weights = {1.0};
  const auto j = deployed_state_to_json(m, scene);
  const DeployedState ds = deployed_state_from_json(nlohmann::json::parse(j.dump()));
  Model r(ds.design, ds.options);
  r.set_state(ds.state);
  EXPECT_NEAR(r.elastic_energy(), m.elastic_energy(), 1e-12 * std::abs(m.elastic_energy()));
  EXPECT_EQ(j["joints"].size(), m.design().joints.size());
  EXPECT_EQ(j["units"], "mm");
  // The scene comes back, its spacing factor written out (the design's 5).
  EXPECT_TRUE(ds.scene_recorded);
  EXPECT_EQ(ds.scene.options.actuated, scene.actuated);
  EXPECT_EQ(ds.scene.options.umbrella_spacing_factors, scene.umbrella_spacing_factors);
  EXPECT_TRUE(ds.scene.options.gravity);
  EXPECT_EQ(ds.scene.options.weights, scene.weights);
  EXPECT_DOUBLE_EQ(ds.scene.options.spacing_factor, m.design().params.target_spacing_factor);
  EXPECT_EQ(ds.scene.options.model.edges_per_segment, m.options().edges_per_segment);
  // A file written before scenes were recorded reads with the defaults.
  nlohmann::json old = j;
  old.erase("scene");
  EXPECT_FALSE(deployed_state_from_json(old).scene_recorded);
  EXPECT_THROW(deployed_state_from_json(nlohmann::json{{"format", "something"}}), umbrella::InvalidInput);
  nlohmann::json wrong_type = j;
  wrong_type["edges_per_segment"] = "ten";
  EXPECT_THROW(deployed_state_from_json(wrong_type), umbrella::InvalidInput);
}

}  // namespace
}  // namespace umbrella::simulate
