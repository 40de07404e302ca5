// Model::set_state_from_model (issue 22: continue on the full rod model from an optimum of the
// cheap one): a deployed state carried to other edges per segment keeps its joints, is near that
// discretisation's equilibrium (a short re-solve, not a deployment), and lands on the same shape.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "shared_states.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {
namespace {

using test_states::largest_joint_distance;

// The last round of a deployment and its final check, from the model's current state.
DeploymentReport resolve_in_place(Model& m) {
  DeploymentOptions o;
  o.from_current_state = true;
  o.weights = {1.0};
  return deploy(m, o);
}

class StateTransfer : public ::testing::TestWithParam<int> {};

TEST_P(StateTransfer, DeployedDomeKeepsItsJointsAndResolvesInAFewSteps) {
  const test_states::Deployed& src = test_states::deployed_dome();  // 10 edges per segment
  const double diag = test_states::dome_design().target_bbox_diagonal();
  ModelOptions mo;
  mo.edges_per_segment = GetParam();
  Model m(test_states::dome_design(), mo);
  m.set_state_from_model(src.model);
  EXPECT_LT(largest_joint_distance(m, src.model), 1e-9 * diag);
  // Near an equilibrium already: its elastic energy is the source's to within the discretisation.
  const double e_src = src.model.elastic_energy(), e = m.elastic_energy();
  std::printf("%d edges: elastic energy %.6e after the transfer (source %.6e)\n", GetParam(), e, e_src);
  EXPECT_NEAR(e, e_src, 0.1 * e_src);
  const DeploymentReport r = resolve_in_place(m);
  ASSERT_TRUE(r.converged) << r.reason;
  std::printf(
      "%d edges: re-solved in %d Newton iterations (a deployment from rest: %d); joints moved %.3e "
      "of the diagonal\n",
      GetParam(), r.newton_iterations, src.report.newton_iterations,
      largest_joint_distance(m, src.model) / diag);
  EXPECT_LT(r.newton_iterations, src.report.newton_iterations / 3);
  // The same shape: within the discretisation error of 5 against 10 edges (1.2e-4, docs/study/dome).
  EXPECT_LT(largest_joint_distance(m, src.model), 3e-4 * diag);
}

INSTANTIATE_TEST_SUITE_P(EdgesPerSegment, StateTransfer, ::testing::Values(5, 16));

TEST(StateTransferInput, AnotherDesignIsRefused) {
  const Model dome(test_states::dome_design());
  Model saddle(design::import_reference_file(UMBRELLA_DATA_DIR "/saddle_5t.json.gz"));
  EXPECT_THROW(saddle.set_state_from_model(dome), InvalidInput);
}

}  // namespace
}  // namespace umbrella::simulate
