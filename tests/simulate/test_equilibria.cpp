// Multistability and deployment plans (issue 18): a monostable and a multistable design are told
// apart, and the plan of the optimised reference saddle reaches the equilibrium the optimiser
// tracked, from rest, where every insertion order ends in another one.
#include <gtest/gtest.h>

#include <algorithm>

#include "shared_states.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/deployed_input.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::simulate {
namespace {

// The reference saddle (data/reference/saddle_5t) optimised with `optimize --attraction-schedule
// 1e-5,1e-7 --released`: the optimiser's equilibrium, released (3.12 % max deviation), stored
// to 12 digits (tests/simulate/data/README.md) and settled again here.
LoadedDeployment& released_saddle() {
  static LoadedDeployment d = [] {
    LoadedDeployment ld =
        load_deployment(UMBRELLA_SOURCE_DIR "/tests/simulate/data/saddle_optimized_released.json.gz");
    DeploymentOptions settle = ld.scene.options;
    settle.from_current_state = true;
    settle.weights = {1.0};
    settle.attraction = 0;
    const DeploymentReport r = deploy(ld.model, settle);
    EXPECT_TRUE(r.converged) << r.reason;
    EXPECT_LT(r.newton_iterations, 10);  // round-off only
    return ld;
  }();
  return d;
}

TEST(Equilibria, ShapeDistanceIgnoresRigidMotionsOnly) {
  const std::vector<Vec3> a{{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Vec3> moved, bent = a;
  for (const auto& p : a) moved.push_back(R * p + Vec3(5, -1, 2));
  EXPECT_LT(shape_distance(a, moved, 1.0), 1e-12);
  bent[3].z() += 0.4;
  EXPECT_GT(shape_distance(a, bent, 1.0), 0.1);
  // A mirror image is another shape, not a rigid motion of this one.
  std::vector<Vec3> mirrored;
  for (const auto& p : a) mirrored.push_back(Vec3(p.x(), p.y(), -p.z()));
  EXPECT_GT(shape_distance(a, mirrored, 1.0), 0.5);
}

TEST(Equilibria, ReferenceDomeIsMonostableUpToItsMirrorImage) {
  const auto& dome = test_states::deployed_dome();
  ASSERT_TRUE(dome.report.converged);
  CensusOptions o;
  o.stages = 2;
  const EquilibriumCensus c =
      equilibrium_census(dome.model.design(), DeploymentOptions{}, dome.model.state(), o);
  EXPECT_FALSE(c.multistable);
  ASSERT_EQ(c.target, 0);
  for (const auto& r : c.outcomes) EXPECT_TRUE(r.converged) << r.procedure << ": " << r.reason;
  // The target: the state `deploy` found, reached from rest by every spacer at once (bowed the
  // target's way first).
  const FoundEquilibrium& e = c.equilibria[0];
  EXPECT_TRUE(e.stable);
  EXPECT_GT(e.lowest_eigenvalue, 0);
  EXPECT_LT(e.distance_to_given, o.same_tolerance);
  EXPECT_NE(std::find(e.procedures.begin(), e.procedures.end(), "all at once"), e.procedures.end());
  EXPECT_NEAR(e.deviation.max_rel, dome.report.deviation.max_rel, 2e-3);
  // Any other state is its mirror image (the dome as a bowl): the same energy, far from the target.
  for (std::size_t k = 1; k < c.equilibria.size(); ++k) {
    EXPECT_EQ(c.equilibria[k].mirror_of, 0);
    EXPECT_NEAR(c.equilibria[k].elastic_energy_nmm, e.elastic_energy_nmm, 1e-3 * e.elastic_energy_nmm);
    EXPECT_GT(c.equilibria[k].deviation.max_rel, 0.1);
  }
}

TEST(Equilibria, OptimisedReferenceSaddleIsMultistable) {
  LoadedDeployment& s = released_saddle();
  const EquilibriumCensus c = equilibrium_census(s.model.design(), s.scene.options, s.model.state());
  EXPECT_TRUE(c.multistable);
  ASSERT_GE(c.equilibria.size(), 2u);
  ASSERT_EQ(c.target, 0);
  const FoundEquilibrium& target = c.equilibria[0];
  // The target is the optimiser's equilibrium, which no procedure from rest reaches ...
  EXPECT_EQ(target.procedures, std::vector<std::string>{"given state"});
  EXPECT_LT(target.distance_to_given, 1e-6);
  EXPECT_NEAR(target.deviation.max_rel, 0.0312, 5e-4);
  // ... and every one that converges ends in a second, stable equilibrium further from the target.
  const FoundEquilibrium& other = c.equilibria[1];
  EXPECT_TRUE(other.stable);
  EXPECT_EQ(other.mirror_of, -1);  // another shape, not the buckling side
  EXPECT_GT(other.deviation.max_rel, target.deviation.max_rel + 0.01);
  EXPECT_GT(other.distance_to_given, 0.05);
  EXPECT_GE(other.procedures.size(), 2u);
}

TEST(Equilibria, PlanOfTheOptimisedSaddleNeedsSupportsAndReachesTheTarget) {
  LoadedDeployment& s = released_saddle();
  PlanOptions o;
  o.try_orders = false;  // the multistability test shows that no order reaches it
  const DeploymentPlan p = plan_deployment(s.model.design(), s.scene.options, s.model.state(), o);
  ASSERT_TRUE(p.reaches_target);
  ASSERT_GE(p.tried.size(), 2u);  // all at once, then supports: 3 are enough (measured)
  EXPECT_GT(p.tried_distance[0], 0.05);
  EXPECT_EQ(p.supports.size(), 3u);
  ASSERT_EQ(p.procedure.steps.size(), 2u);
  EXPECT_EQ(p.procedure.steps[0].supports.size(), p.supports.size());
  EXPECT_TRUE(p.procedure.steps[1].supports.empty());  // removed at the end
  EXPECT_LT(p.distance_to_target, p.same_tolerance);
  // Lands on the released optimised state's deviation (the issue: within 0.5 %).
  EXPECT_NEAR(p.outcome.deviation.max_rel, p.target_deviation.max_rel, 5e-3);
  for (const auto& sp : p.supports) EXPECT_GE(sp.post_height_mm, 0);
}

}  // namespace
}  // namespace umbrella::simulate

namespace umbrella::simulate {
namespace {

// The plan document carries the whole procedure: `run`'s validation re-simulates what it reads.
TEST(Equilibria, PlanDocumentGivesBackItsProcedure) {
  DeploymentPlan plan;
  plan.procedure.name = "3 supports";
  plan.procedure.description = "posts, then none";
  plan.procedure.bow = {Vec3(1, 2, 3), 1e-4, -2e-4, 3e-4, 18.5};
  DeploymentStep held{"held", {{0, 1.0}, {3, 0.5}}, {{7, Vec3(10, -20, 30)}, {9, Vec3(-1, 0, 4)}}, false};
  DeploymentStep released{"released", {{0, 1.0}, {3, 1.0}}, {}, false};
  plan.procedure.steps = {held, released};
  plan.outcome.steps.resize(2);
  const DeploymentProcedure back = procedure_from_plan_json(plan_to_json(plan));
  EXPECT_EQ(back.name, plan.procedure.name);
  EXPECT_EQ(back.description, plan.procedure.description);
  ASSERT_EQ(back.steps.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto &a = back.steps[k], &b = plan.procedure.steps[k];
    EXPECT_EQ(a.label, b.label);
    EXPECT_EQ(a.umbrellas, b.umbrellas);
    ASSERT_EQ(a.supports.size(), b.supports.size());
    for (std::size_t i = 0; i < a.supports.size(); ++i) {
      EXPECT_EQ(a.supports[i].joint, b.supports[i].joint);
      EXPECT_EQ((a.supports[i].position - b.supports[i].position).norm(), 0.0);
    }
  }
  EXPECT_EQ((back.bow.centre - plan.procedure.bow.centre).norm(), 0.0);
  EXPECT_EQ(back.bow.a_xx, plan.procedure.bow.a_xx);
  EXPECT_EQ(back.bow.a_xy, plan.procedure.bow.a_xy);
  EXPECT_EQ(back.bow.a_yy, plan.procedure.bow.a_yy);
  EXPECT_EQ(back.bow.amplitude_mm, plan.procedure.bow.amplitude_mm);

  // Not a plan, or a field wrong: a clear error naming it.
  nlohmann::json j = plan_to_json(plan);
  auto fails_naming = [](nlohmann::json doc, const std::string& what) {
    try {
      procedure_from_plan_json(doc);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  nlohmann::json bad = j;
  bad["format"] = "umbrella-fab/deployed";
  fails_naming(bad, "not a plan document");
  bad = j;
  bad["steps"] = nlohmann::json::array();
  fails_naming(bad, "steps");
  bad = j;
  bad["steps"][0]["umbrellas"][1]["fraction"] = 1.5;
  fails_naming(bad, "fraction");
  bad = j;
  bad["steps"][0]["supports"][0].erase("rest_frame_position_mm");
  fails_naming(bad, "rest_frame_position_mm");
  bad = j;
  bad["initial_bow"]["a_xx_per_mm"] = "x";
  fails_naming(bad, "a_xx_per_mm");
}

}  // namespace
}  // namespace umbrella::simulate
