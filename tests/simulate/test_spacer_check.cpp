// The spacer check (issue 18, item 4): the actuators replaced by one-sided spacers. Derivatives
// of the spacer term by finite differences (step sweep), the C² onset of its penalty,
// and the outcome on two dome states: one optimised with the plate-force term (no plate in
// tension: every spacer stays pressed) and the un-optimised one (30 of 74 plates in tension:
// spacers lose contact and the check names them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "finite_difference.hpp"
#include "shared_states.hpp"
#include "term_evaluator.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/spacer_check.hpp"

namespace umbrella::simulate {
namespace {

double separation(const Model& m, int u) {
  const auto& um = m.design().umbrellas[u];
  const Vec3 a = (m.joint_normal(um.top_joint) - m.joint_normal(um.bottom_joint)).normalized();
  return a.dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
}

// ψ: derivatives by central differences, and C² at the ends of the onset (0 and δ).
TEST(SpacerCheck, PenaltyIsTwiceContinuouslyDifferentiable) {
  const double delta = 0.3;
  {
    auto f = &SpacerTerm::penalty;
    for (double p : {-0.2, 0.05, 0.1, 0.2, 0.29, 0.5, 2.0}) {
      double d1 = 0, d2 = 0;
      f(p, delta, &d1, &d2);
      const auto value = [&](double t) { return f(t, delta, nullptr, nullptr); };
      const auto slope = [&](double t) {
        double s1 = 0;
        f(t, delta, &s1, nullptr);
        return s1;
      };
      EXPECT_LT(umbrella::test::best_scalar_derivative_error(value, p, d1), 1e-8) << p;
      EXPECT_LT(umbrella::test::best_scalar_derivative_error(slope, p, d2), 1e-6) << p;
    }
    // Value, slope and curvature agree from both sides of p = 0 and p = δ.
    for (double p : {0.0, delta}) {
      double l1 = 0, l2 = 0, r1 = 0, r2 = 0;
      const double e = 1e-9;
      const double l = f(p - e, delta, &l1, &l2), r = f(p + e, delta, &r1, &r2);
      EXPECT_NEAR(l, r, 1e-8) << p;
      EXPECT_NEAR(l1, r1, 1e-8) << p;
      EXPECT_NEAR(l2, r2, 1e-7) << p;
    }
  }
  // One-sided: nothing when open, a pushing (positive) force when pressed.
  double d1 = 0;
  EXPECT_EQ(SpacerTerm::penalty(-1.0, delta, &d1, nullptr), 0.0);
  EXPECT_EQ(d1, 0.0);
  SpacerTerm::penalty(1.0, delta, &d1, nullptr);
  EXPECT_NEAR(d1, 1.0 - 0.5 * delta, 1e-15);
}

// The term on the deployed dome, evaluated away from where the spacers went in (so slip and tilt
// are non-zero), with spacings that put spacers open, in the cubic onset and in the quadratic
// part. A wide onset (0.5 mm) so that each spacer stays in its regime over the step sweep.
TEST(SpacerCheck, TermDerivatives) {
  const auto& s = test_states::deployed_dome();
  Model inserted = s.model;
  inserted.reset_parametrization();
  Model m = inserted;
  const Eigen::VectorXd x = m.x() + 2e-4 * std::sqrt(m.num_dofs()) * test::random_direction(m.num_dofs(), 5);
  m.set_x(x);
  SpacerSettings set;
  set.contact_width_mm = 0.5;
  const double delta = set.contact_width_mm / m.length_scale();
  std::vector<int> umbrellas;
  std::vector<double> spacing;
  const double offsets[3] = {-0.5 * delta, 0.5 * delta, 3 * delta};  // open, onset, pressed
  for (int u = 0; u < static_cast<int>(m.design().umbrellas.size()); ++u) {
    umbrellas.push_back(u);
    spacing.push_back(separation(m, u) + offsets[u % 3]);
  }
  const SpacerTerm term(inserted, umbrellas, spacing, set);
  int open = 0, onset = 0, pressed = 0;
  for (int k = 0; k < term.count(); ++k) {
    const double p = term.compression(m, k);
    (p <= 0 ? open : p < delta ? onset : pressed)++;
  }
  EXPECT_GT(open, 5);
  EXPECT_GT(onset, 5);
  EXPECT_GT(pressed, 5);
  const test::Evaluator f = test_terms::term_evaluator(m, term);
  for (unsigned seed : {11u, 12u}) {
    const auto r = test::check_derivatives(f, x, test::random_direction(m.num_dofs(), seed));
    EXPECT_LT(r.gradient_error, 1e-6) << "seed " << seed;
    EXPECT_LT(r.hessian_error, 1e-5) << "seed " << seed;
  }
  // A rigid motion of the whole structure leaves every spacer's energy unchanged.
  m.set_x(x);
  m.reset_parametrization();
  const double e0 = term.evaluate(m, nullptr, nullptr);
  ASSERT_GT(e0, 0);
  m.apply_rigid_motion(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix(),
                       Vec3(0.1, -0.2, 0.3));
  EXPECT_NEAR(term.evaluate(m, nullptr, nullptr), e0, 1e-9 * e0);
}

// The force-optimised dome (the bundled sample's `run` with the plate-force term, 100
// iterations: no plate in tension), deployed from rest as `run` validates it: every spacer stays
// pressed and the structure stays where the actuators held it.
TEST(SpacerCheck, ForceOptimisedDomeHolds) {
  const core::Design d =
      core::read_design(UMBRELLA_SOURCE_DIR "/tests/simulate/data/dome_force_optimized.json.gz");
  DeploymentOptions scene;
  scene.model.edges_per_segment = 10;  // run's deploy settings
  scene.newton.gradient_tolerance = 1e-6;
  Model m(d, scene.model);
  const DeploymentReport rep = deploy(m, scene);
  ASSERT_TRUE(rep.converged) << rep.reason;
  int tensile = 0;
  for (const auto& p : plate_forces(m)) tensile += p.separation_n > 0;
  ASSERT_EQ(tensile, 0);
  const SpacerCheck c = spacer_check(m, scene);
  ASSERT_TRUE(c.converged) << c.reason;
  EXPECT_TRUE(c.holds);
  EXPECT_EQ(c.lost_contact, 0);
  ASSERT_EQ(c.spacers.size(), d.umbrellas.size());
  for (const auto& s : c.spacers) {
    EXPECT_TRUE(s.contact) << "umbrella " << s.umbrella << " opened " << s.opening_mm << " mm";
    EXPECT_GT(s.compression_n, 0) << "umbrella " << s.umbrella;
    EXPECT_GT(s.actuator_force_n, 0) << "umbrella " << s.umbrella;
  }
  EXPECT_TRUE(c.in_basin);
  EXPECT_LT(c.max_joint_displacement_mm, c.basin_limit_mm);
  EXPECT_NEAR(c.held.max_rel, c.actuated.max_rel, 0.1 * c.actuated.max_rel);
  // The lateral force the spacers must supply is the arms' tangential force on the plates
  // (plate_forces), several times their compression: friction alone does not locate them, and
  // frictionless spacers let the plates slide until some open.
  const auto forces = plate_forces(m);
  for (const auto& s : c.spacers) {
    const double arms = forces[2 * s.umbrella].tangential_n;  // the top plate's
    EXPECT_NEAR(s.lateral_n, arms, 0.1 * arms + 0.05) << "umbrella " << s.umbrella;
  }
  EXPECT_GT(c.above_friction, 0);
  ASSERT_TRUE(c.frictionless_checked);
  EXPECT_TRUE(c.frictionless_converged);
  EXPECT_FALSE(c.frictionless_holds);
  EXPECT_GT(c.frictionless_lost_contact, 0);
  EXPECT_GT(c.frictionless_max_joint_displacement_mm, 10 * c.max_joint_displacement_mm);
  std::printf(
      "force-optimised dome: deviation %.3f %% -> %.3f %%, max joint move %.3f mm, %d Newton iterations; %d "
      "of %zu "
      "above mu = 0.4 (max ratio %.2f); frictionless: %d lose contact, move %.2f mm, deviation %.3f %%\n",
      100 * c.actuated.max_rel, 100 * c.held.max_rel, c.max_joint_displacement_mm, c.newton_iterations,
      c.above_friction, c.spacers.size(), c.max_friction_ratio, c.frictionless_lost_contact,
      c.frictionless_max_joint_displacement_mm, 100 * c.frictionless_held.max_rel);
}

// The un-optimised dome: 30 of its 74 plates are in tension. Spacers cannot pull, so some lose
// contact, and the check says which and that the structure does not hold.
TEST(SpacerCheck, DomeWithPlatesInTensionDoesNotHold) {
  const auto& s = test_states::deployed_dome();
  int tensile = 0;
  for (const auto& p : plate_forces(s.model)) tensile += p.separation_n > 0;
  ASSERT_GT(tensile, 20);
  const SpacerCheck c = spacer_check(s.model, DeploymentOptions{});
  EXPECT_FALSE(c.holds);
  EXPECT_GT(c.lost_contact, 0);
  int named = 0;
  for (const auto& sp : c.spacers) {
    if (sp.contact) continue;
    ++named;
    EXPECT_GT(sp.opening_mm, 1e-4) << "umbrella " << sp.umbrella;
    EXPECT_EQ(sp.compression_n, 0.0) << "umbrella " << sp.umbrella;
    std::printf("umbrella %d: opened %.3f mm (actuator force %.3f N)\n", sp.umbrella, sp.opening_mm,
                sp.actuator_force_n);
  }
  EXPECT_EQ(named, c.lost_contact);
  // The spacer whose actuator pulled hardest cannot be pressed.
  const auto worst = std::min_element(c.spacers.begin(), c.spacers.end(), [](const auto& a, const auto& b) {
    return a.actuator_force_n < b.actuator_force_n;
  });
  EXPECT_LT(worst->actuator_force_n, 0);
  EXPECT_FALSE(worst->contact) << "umbrella " << worst->umbrella;
  // Opened by a few mm, not collapsed: still the deployed equilibrium's basin.
  EXPECT_TRUE(c.converged) << c.reason;
  EXPECT_TRUE(c.in_basin);
  EXPECT_FALSE(c.frictionless_checked);  // nothing to learn from it when located spacers fail
  std::printf(
      "un-optimised dome: %d of %zu spacers lose contact, deviation %.3f %% -> %.3f %%, max joint move %.2f "
      "mm\n",
      c.lost_contact, c.spacers.size(), 100 * c.actuated.max_rel, 100 * c.held.max_rel,
      c.max_joint_displacement_mm);
}

}  // namespace
}  // namespace umbrella::simulate
