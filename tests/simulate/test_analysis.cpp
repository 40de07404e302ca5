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

TEST(Analysis, StiffnessModesStartWithSixRigidMotions) {
  Model m = test_states::deployed_dome().model;
  const auto modes = stiffness_modes(m, DeploymentOptions{}, 10);
  ASSERT_EQ(modes.eigenvalues.size(), 10u);
  const double lowest = modes.lowest_nontrivial;
  EXPECT_GT(lowest, 0);
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(modes.eigenvalues[i]), 1e-4 * lowest) << i;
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
  const auto j = deployed_state_to_json(m);
  const DeployedState ds = deployed_state_from_json(nlohmann::json::parse(j.dump()));
  Model r(ds.design, ds.options);
  r.set_state(ds.state);
  EXPECT_NEAR(r.elastic_energy(), m.elastic_energy(), 1e-12 * std::abs(m.elastic_energy()));
  EXPECT_EQ(j["joints"].size(), m.design().joints.size());
  EXPECT_EQ(j["units"], "mm");
  EXPECT_THROW(deployed_state_from_json(nlohmann::json{{"format", "something"}}), umbrella::InvalidInput);
}

}  // namespace
}  // namespace umbrella::simulate
