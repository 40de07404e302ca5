// The release (issue 17): the final check of a deployment removes the attraction and the
// structure travels along its soft modes to its own equilibrium. The curvilinear line search
// must reach the same equilibrium as the authors' straight line, in fewer iterations; a solve
// that cannot converge because the structure is a mechanism must say so instead of running into
// the iteration limit.
#include <gtest/gtest.h>

#include "shared_states.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {
namespace {

using test_states::largest_joint_distance;

const NewtonReport& final_check(const DeploymentReport& r) {
  return r.rounds.back();
}

// The saddle's release travels 140 mm along one soft mode (lowest stiffness 4.8e-3 against 0.2
// for the next): the straight line creeps at steps of 1/2 and 1/4 for about 200 iterations.
TEST(Release, CurvilinearSearchReachesTheSameSaddleInFewerIterations) {
  const core::Design d = design::import_reference_file(UMBRELLA_DATA_DIR "/saddle_5t.json.gz");
  DeploymentOptions straight;
  straight.release_curvilinear_shift = 0;
  // A slow but converging solve is not a mechanism: the straight-line release stalls by the
  // window rule (|g| hovers at 1e-3 for many iterations), but its lowest stiffness is not zero.
  straight.newton.stall_window = 25;
  Model ms(d);
  const DeploymentReport rs = deploy(ms, straight);
  ASSERT_TRUE(rs.converged) << rs.reason;
  EXPECT_FALSE(final_check(rs).mechanism.detected);

  Model mc(d);
  const DeploymentReport rc = deploy(mc, DeploymentOptions{});
  ASSERT_TRUE(rc.converged) << rc.reason;
  EXPECT_GT(final_check(rc).curvilinear_steps, 0);
  EXPECT_EQ(final_check(rs).curvilinear_steps, 0);
  // Same equilibrium (not merely one as close to the target) ...
  EXPECT_LT(largest_joint_distance(ms, mc), 1e-6 * d.target_bbox_diagonal());
  EXPECT_NEAR(rc.deviation.max_rel, rs.deviation.max_rel, 1e-6);
  // ... in at most 70 % of the straight line's release iterations (measured: 114 against 201).
  EXPECT_LT(final_check(rc).iterations, 0.7 * final_check(rs).iterations)
      << final_check(rc).iterations << " against " << final_check(rs).iterations;
  // The weight rounds are untouched: the correction is used in the release only.
  for (std::size_t k = 0; k + 1 < rc.rounds.size(); ++k) {
    EXPECT_EQ(rc.rounds[k].iterations, rs.rounds[k].iterations);
    EXPECT_EQ(rc.rounds[k].curvilinear_steps, 0);
  }
}

TEST(Release, DomeReleaseIsShorterAndEndsOnTheAuthorsSettingsState) {
  const test_states::Deployed& dome = test_states::deployed_dome();  // the defaults
  DeploymentOptions straight;
  straight.release_curvilinear_shift = 0;
  Model m(test_states::dome_design());
  const DeploymentReport r = deploy(m, straight);
  ASSERT_TRUE(r.converged) << r.reason;
  EXPECT_LT(largest_joint_distance(m, dome.model), 1e-5 * test_states::dome_design().target_bbox_diagonal());
  EXPECT_LT(final_check(dome.report).iterations, final_check(r).iterations);
}

// Gravity on a structure held by nothing: every rigid translation is a zero-stiffness mode along
// which the energy falls without bound. Newton cannot converge; the stall check must find the
// mechanism at the first check (2 windows) and report it, not spin to the iteration limit.
TEST(Release, AFreeStructureUnderGravityIsReportedAsAMechanism) {
  Model m(test_states::dome_design());
  m.set_hinge_angles(1e-3);
  Problem p(m);
  p.add(std::make_unique<RodElasticTerm>(m));
  p.add(std::make_unique<GravityTerm>(m));
  p.fix_rigid_angles();
  NewtonOptions o;
  o.max_iterations = 300;
  o.stall_window = 20;
  const NewtonReport r = solve_equilibrium(p, o);
  EXPECT_FALSE(r.converged);
  ASSERT_TRUE(r.mechanism.detected) << r.reason;
  EXPECT_NE(r.reason.find("mechanism"), std::string::npos) << r.reason;
  // Checked from the second window on, where |g| fell less than tenfold over a window; with two
  // assembly threads the sums' order varies and a window may still show a tenfold fall, so a
  // later window may be the one (measured: 40 to 80 iterations), long before the 300 limit.
  EXPECT_LE(r.iterations, 5 * o.stall_window);
  EXPECT_LT(r.mechanism.relative_eigenvalue, o.mechanism_threshold) << r.mechanism.eigenvalue;
  EXPECT_GT(r.mechanism.slope, 0);  // the energy decreases along the reported mode
  ASSERT_FALSE(r.mechanism.joints.empty());
  EXPECT_DOUBLE_EQ(r.mechanism.joints.front().second, 1.0);
  EXPECT_EQ(r.mechanism.mode.size(), m.num_dofs());
}

}  // namespace
}  // namespace umbrella::simulate
