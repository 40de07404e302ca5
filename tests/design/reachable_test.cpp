// Optimising the reachable state (issue 18, item 3): on the optimised reference saddle, whose
// tracked equilibrium no insertion order reaches from rest, rounds that go on from the state a
// builder gets produce a design that lands closer to the target from rest, and the state reported
// as reached is the one a separate simulation from rest reaches.
#include <gtest/gtest.h>

#include "umbrella/core/error.hpp"
#include "umbrella/design/reachable.hpp"
#include "umbrella/simulate/deployed_input.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::design {
namespace {

// The reference saddle optimised with --attraction-schedule 1e-5,1e-7 and released (3.12 % max
// deviation; tests/simulate/data/README.md). Every insertion order from rest ends in a second
// stable equilibrium at 4.77 %.
simulate::LoadedDeployment released_saddle() {
  return simulate::load_deployment(UMBRELLA_SOURCE_DIR
                                   "/tests/simulate/data/saddle_optimized_released.json.gz");
}

// A strong attraction holds a shape the structure does not keep on its own: released, the tracked
// state moves, and a plan from rest that reaches the released state must not count as reaching
// the optimised one (the saddle target's 42-umbrella design: 0.69 % tracked at 0.1, 13 % released).
TEST(Reachable, AShapeHeldByTheAttractionIsNotTakenForTheStructuresOwn) {
  simulate::LoadedDeployment ld = released_saddle();
  simulate::DeploymentOptions scene = ld.scene.options;
  scene.from_current_state = false;
  OptimizationOptions opt;
  opt.force_weight = 0;
  opt.simulation_attraction = 0.1;
  HeightOptimizer hopt(ld.model, opt);
  ReachableOptions ro;
  ro.every = 1;
  ro.max_rounds = 1;
  // Three posts bring the flat assembly to the released state (PlanCli): the plan then reaches
  // its target, and only the release distance tells that this is not the optimised shape.
  ro.plan.try_orders = false;
  ro.plan.support_counts = {3};
  const ReachableReport r = optimize_reachable(hopt, opt, scene, ro, "CONVERGED");
  ASSERT_GE(r.rounds.size(), 1u);
  const ReachableRound& r0 = r.rounds[0];
  EXPECT_LT(r0.distance, ro.plan.same_tolerance) << "the plan reaches the released state";
  EXPECT_GT(r0.release_distance, ro.plan.same_tolerance);
  EXPECT_FALSE(r0.same);
  EXPECT_TRUE(r0.restarted);
}

TEST(Reachable, SaddleRoundsMakeTheStateFromRestLandCloser) {
  simulate::LoadedDeployment ld = released_saddle();
  simulate::DeploymentOptions scene = ld.scene.options;
  scene.from_current_state = false;
  OptimizationOptions opt;
  opt.force_weight = 0;              // fit + energy, as the fixture was optimised
  opt.simulation_attraction = 1e-7;  // the fixture's last attraction stage
  HeightOptimizer hopt(ld.model, opt);
  ReachableOptions ro;
  ro.every = 15;
  ro.max_rounds = 1;
  // Only "all at once": every order ends in the same second equilibrium here (measured), and
  // each further order costs another deployment from rest.
  ro.plan.try_orders = false;
  const ReachableReport r = optimize_reachable(hopt, opt, scene, ro, "CONVERGED");
  ASSERT_EQ(r.rounds.size(), 2u);

  // Round 0: the fixture itself. From rest it ends in the other equilibrium (4.77 %), 10 % of the
  // diagonal from the tracked one; the optimiser then tracks the state reached.
  const ReachableRound& r0 = r.rounds[0];
  EXPECT_NEAR(r0.tracked.max_rel, 0.03117, 5e-4);
  EXPECT_NEAR(r0.reachable.max_rel, 0.0477, 5e-4);
  EXPECT_FALSE(r0.same);
  EXPECT_GT(r0.distance, 0.05);
  EXPECT_TRUE(r0.restarted);
  EXPECT_LT(r0.restart_distance, ro.plan.same_tolerance);  // the weak attraction keeps that branch
  EXPECT_LT(r0.release_distance, ro.plan.same_tolerance);  // and releasing it moves nothing
  EXPECT_EQ(r0.procedure, "all at once");
  EXPECT_TRUE(r0.stable);  // a state a builder can keep
  EXPECT_GT(r0.reachable_eigenvalue, 0);
  EXPECT_EQ(r0.supports, 0);

  // Round 1: fifteen Newton-CG iterations on that branch (measured 4.34 %, 31 s for the whole
  // test on one thread, 2026-12-22); the design now lands measurably closer from rest, in the
  // equilibrium the optimiser tracked.
  const ReachableRound& r1 = r.rounds[1];
  EXPECT_EQ(r1.iterations, ro.every);
  EXPECT_EQ(r.selected, 1);
  EXPECT_LT(r1.reachable.max_rel, 0.045) << r1.reachable.max_rel;
  EXPECT_TRUE(r1.same) << r1.distance;
  EXPECT_TRUE(r1.stable);
  EXPECT_TRUE(r1.stiff_enough) << r1.reachable_eigenvalue << " against " << r.reference_eigenvalue;
  EXPECT_NEAR(r1.reachable.max_rel, r1.tracked.max_rel, 1e-4);
  EXPECT_EQ(r1.supports, 0);
  EXPECT_GT(r.deployment_s, 0);
  EXPECT_GT(r1.wall_time_s, r1.deployment_s);

  // The state reported as reached is the one a separate simulation from rest of the selected
  // design reaches, and the design written is the selected round's.
  const auto procedures = simulate::standard_procedures(r.design, scene);
  ASSERT_EQ(procedures.front().name, "all at once");
  simulate::DeploymentProcedure all = procedures.front();
  // Bowed towards the plan's target, as the plan does: the optimiser's equilibrium released.
  simulate::Model released = hopt.model();
  ASSERT_TRUE(release_validation(hopt, scene, &released).converged);
  all.bow = simulate::bow_towards(released_on_optimised_design(released, r.design, scene));
  const simulate::ProcedureOutcome again = simulate::simulate_procedure(r.design, scene, all);
  ASSERT_TRUE(again.converged) << again.reason;
  simulate::Model reported(r.design, scene.model), simulated(r.design, scene.model);
  reported.set_state(r1.reachable_state);
  simulated.set_state(again.state);
  const double diagonal = simulate::TargetSurface(r.design.target).bbox_diagonal();
  EXPECT_LT(simulate::shape_distance(simulate::joint_positions_mm(reported),
                                     simulate::joint_positions_mm(simulated), diagonal),
            1e-4);
  EXPECT_NEAR(again.deviation.max_rel, r1.reachable.max_rel, 1e-5);
  // The report names the procedure of the headline figure and states the cost.
  const nlohmann::json j = reachable_report_to_json(r, 100.0);
  EXPECT_EQ(j["selected_round"], 1);
  EXPECT_EQ(j["reachable"]["procedure"], "all at once");
  EXPECT_DOUBLE_EQ(j["reachable"]["deviation"]["max_rel"].get<double>(), r1.reachable.max_rel);
  EXPECT_GT(j["cost"]["deployments"].get<double>(), 1.0);
  ASSERT_EQ(r.design.umbrellas.size(), r1.top_mm.size());
  for (std::size_t u = 0; u < r1.top_mm.size(); ++u) {
    EXPECT_DOUBLE_EQ(r.design.umbrellas[u].top_height, r1.top_mm[u]);
    EXPECT_DOUBLE_EQ(r.design.umbrellas[u].bottom_height, r1.bottom_mm[u]);
  }
}

// set_tracked_state keeps the optimiser's equilibrium when the new state does not fit its model,
// and re-solving the tracked state itself changes nothing.
TEST(Reachable, SetTrackedStateRejectsAForeignStateAndKeepsTheOldOne) {
  simulate::LoadedDeployment ld = released_saddle();
  OptimizationOptions opt;
  opt.force_weight = 0;
  opt.simulation_attraction = 1e-7;
  HeightOptimizer hopt(ld.model, opt);
  const Eigen::VectorXd p = hopt.parameters();
  const double J = hopt.evaluate(p).total;
  simulate::ModelState foreign = hopt.model().state();
  foreign.x.conservativeResize(foreign.x.size() - 3);
  EXPECT_THROW(hopt.set_tracked_state(p, foreign), InvalidInput);
  EXPECT_NEAR(hopt.evaluate(p).total, J, 1e-9 * J);
  hopt.set_tracked_state(p, hopt.model().state());
  EXPECT_NEAR(hopt.evaluate(p).total, J, 1e-9 * J);
  EXPECT_EQ(hopt.parameters(), p);
}

TEST(Reachable, BadOptionsAreNamed) {
  ReachableOptions ro;
  EXPECT_NO_THROW(ro.validate());
  ro.every = 0;
  EXPECT_THROW(ro.validate(), InvalidInput);
  ro = {};
  ro.max_rounds = 0;
  EXPECT_THROW(ro.validate(), InvalidInput);
  ro = {};
  ro.plan.support_counts = {2};
  EXPECT_THROW(ro.validate(), InvalidInput);
  ro = {};
  ro.min_stiffness_ratio = -0.1;
  EXPECT_THROW(ro.validate(), InvalidInput);
  EXPECT_TRUE(ReachableOptions{}.plan.support_counts.empty());  // no posts unless asked
}

}  // namespace
}  // namespace umbrella::design
