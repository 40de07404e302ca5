// Design optimisation of umbrella heights (paper §5.2): the rest-length derivative of the rod
// energy, the adjoint gradient dJ/dp against finite differences of J on the dome, and short
// optimisation runs (decrease, bounds, single-height variant).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "finite_difference.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::design {
namespace {

const core::Design& dome() {
  static const core::Design d =
      import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz");
  return d;
}

// Deployed once for the whole binary. 5 edges per segment (the minimum) keeps the tests fast;
// the derivatives do not depend on the discretisation.
const simulate::Model& deployed_dome() {
  static const simulate::Model m = [] {
    simulate::DeploymentOptions o;
    o.model.edges_per_segment = 5;
    o.final_check = false;    // the optimiser re-solves in its own scene anyway
    o.weights = {1e-2, 1.0};  // a shorter continuation than the authors' four rounds: test time
    simulate::Model model(dome(), o.model);
    const auto rep = simulate::deploy(model, o);
    EXPECT_TRUE(rep.converged) << rep.reason;
    std::printf("deployed test dome: %d Newton iterations, %.1f s\n", rep.newton_iterations, rep.wall_time_s);
    // Settle it once in the optimisation scene so that every HeightOptimizer below starts at its
    // equilibrium (a warm start of zero or one Newton step).
    const HeightOptimizer settle(model, OptimizationOptions{});
    return settle.model();
  }();
  return m;
}

// The optimised design of `r` deployed from its rest state with the defaults (5 edges per
// segment, as the test dome): the builder's figure.
simulate::DeploymentReport deployed_from_rest(const OptimizationReport& r) {
  simulate::DeploymentOptions dep;
  dep.model.edges_per_segment = 5;
  simulate::Model check(design_with_heights(dome(), r.top_mm, r.bottom_mm), dep.model);
  return simulate::deploy(check, dep);
}

TEST(RestLengthGradient, MatchesFiniteDifferencesPerSegment) {
  simulate::ModelOptions mo;
  mo.edges_per_segment = 6;
  simulate::Model m(dome(), mo);
  // A generic bent, twisted and stretched state: perturb every variable.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd x = m.x();
  for (int i = 0; i < x.size(); ++i) x[i] += 2e-4 * u(rng);
  m.set_x(x);
  const Eigen::VectorXd g = m.elastic_energy_rest_length_gradient();
  ASSERT_EQ(g.size(), static_cast<int>(dome().segments.size()));
  // Per-segment split sums to the model's totals.
  const auto per = m.elastic_energy_per_segment();
  const auto tot = m.elastic_energy_split();
  std::array<double, 3> sum{0, 0, 0};
  for (const auto& s : per)
    for (int k = 0; k < 3; ++k) sum[k] += s[k];
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sum[k], tot[k], 1e-12 * std::abs(tot[k]) + 1e-300);
  EXPECT_NEAR(sum[0] + sum[1] + sum[2], m.elastic_energy(), 1e-11 * m.elastic_energy());
  int checked = 0;
  for (int s : {0, 1, 5, 17, 100, 222, 223, 300, 413}) {
    const double L = m.segment_rest_length(s), h = 1e-6 * L;
    m.set_segment_rest_length(s, L + h);
    const double Ep = m.elastic_energy();
    m.set_segment_rest_length(s, L - h);
    const double Em = m.elastic_energy();
    m.set_segment_rest_length(s, L);
    const double fd = (Ep - Em) / (2 * h);
    EXPECT_NEAR(g[s], fd, 1e-6 * std::abs(fd) + 1e-12) << "segment " << s;
    EXPECT_NE(g[s], 0.0);
    ++checked;
  }
  EXPECT_EQ(checked, 9);
}

TEST(RestLengthGradient, SetterRoundTripsAndRejectsBadInput) {
  simulate::Model m(dome());
  const double L = m.segment_rest_length(3);
  m.set_segment_rest_length(3, 1.25 * L);
  EXPECT_NEAR(m.segment_rest_length(3), 1.25 * L, 1e-15);
  EXPECT_NEAR(m.segments()[3].rest_edge_length, 1.25 * L / (m.segments()[3].edges - 1), 1e-15);
  EXPECT_NEAR(m.terminals()[m.segments()[3].terminal[0]].rest_length, m.segments()[3].rest_edge_length, 0);
  try {
    m.set_segment_rest_length(3, -1.0);
    FAIL() << "negative rest length accepted";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "segment 3: rest length must be finite and > 0, got -1");
  }
  EXPECT_THROW(m.set_segment_rest_length(9999, 1.0), InvalidInput);
}

TEST(HeightOptimizer, VariableMapAssignsEveryArmOnce) {
  OptimizationOptions o;
  HeightOptimizer opt(deployed_dome(), o);
  ASSERT_EQ(opt.num_variables(), 74);
  std::printf("optimisation-scene start: %d Newton iterations\n", opt.newton_iterations());
  const int ns = static_cast<int>(dome().segments.size());
  const Eigen::VectorXd counts = opt.to_parameter_gradient(Eigen::VectorXd::Ones(ns));
  EXPECT_EQ(counts.sum(), 192.0);  // 96 TA + 96 ANB arms; plates are not design variables
  // Rest lengths reproduce the input design at p0: L = H − c.
  const Eigen::VectorXd L = opt.segment_rest_lengths(opt.initial_parameters());
  for (int s = 0; s < ns; ++s) EXPECT_NEAR(L[s], opt.model().segment_rest_length(s), 1e-12);
  // A TA arm follows its owner's top height, an ANB arm the bottom height of the plate it reaches.
  Eigen::VectorXd p = opt.initial_parameters();
  const double D = opt.model().length_scale();
  p[0] += 1.0 / D;
  const Eigen::VectorXd L1 = opt.segment_rest_lengths(p);
  int moved = 0;
  for (int s = 0; s < ns; ++s)
    if (std::abs(L1[s] - L[s]) > 1e-12) {
      ++moved;
      EXPECT_EQ(dome().segments[s].label, "TA");
      EXPECT_NEAR((L1[s] - L[s]) * D, 1.0, 1e-9);
    }
  EXPECT_GE(moved, 1);
  EXPECT_NEAR(opt.lower_bounds()[0] * D, dome().params.min_height, 1e-9);
}

// The best relative error of the adjoint's directional derivative g·d against central differences
// of J over a sweep of steps (model units), each J at its own re-solved equilibrium.
double best_adjoint_error(HeightOptimizer& opt, const Eigen::VectorXd& p0, const Eigen::VectorXd& g,
                          const Eigen::VectorXd& d, std::initializer_list<double> steps) {
  double best = std::numeric_limits<double>::infinity();
  std::string why;
  for (const double h : steps) {
    const double Jp = opt.evaluate(p0 + h * d, &why).total;
    EXPECT_TRUE(std::isfinite(Jp)) << why;
    const double Jm = opt.evaluate(p0 - h * d, &why).total;
    EXPECT_TRUE(std::isfinite(Jm)) << why;
    const double fd = (Jp - Jm) / (2 * h), adj = g.dot(d);
    best = std::min(best, std::abs(adj - fd) / std::max(std::abs(fd), 1e-3 * g.norm()));
  }
  return best;
}

TEST(HeightOptimizer, AdjointGradientMatchesFiniteDifferencesOfJ) {
  OptimizationOptions o;
  o.equilibrium.gradient_tolerance = 1e-11;
  o.equilibrium.max_iterations = 100;
  HeightOptimizer opt(deployed_dome(), o);
  const Eigen::VectorXd p0 = opt.initial_parameters();
  std::string why;
  const ObjectiveTerms t0 = opt.evaluate(p0, &why);
  ASSERT_TRUE(std::isfinite(t0.total)) << why;
  EXPECT_GT(t0.fit, 0);
  EXPECT_NEAR(t0.energy, 1.0, 1e-6);  // γ E/U0 with U0 the start energy
  const Eigen::VectorXd g = opt.gradient();
  ASSERT_EQ(g.size(), p0.size());
  ASSERT_GT(g.norm(), 0);
  for (int k = 0; k < 2; ++k) {
    const Eigen::VectorXd d = umbrella::test::random_direction(static_cast<int>(p0.size()), 11 + k);
    // Model units (the dome: 2e-6 ~ 1.5e-3 mm).
    EXPECT_LT(best_adjoint_error(opt, p0, g, d, {1e-5, 4e-6, 2e-6, 1e-6}), 2e-3) << "direction " << k;
  }
}

// The reference saddle (issue 22: its adjoint gradient once agreed with finite differences to
// only ~2 %), at the optimisation's start (attraction 1e-3) and at 1e-5, where its soft mode is
// held by little more than the attraction. Measured at the best step of the sweep: 3.3e-6 and
// 5.3e-7 at 1e-3, 3.1e-6 and 1.7e-6 at 1e-5. At 1e-5 the differences depend on the warm start:
// re-solving every trial from the start's equilibrium instead of the previous trial's gave 2e-4 to
// 3e-4 (in other directions), the level to which |g| < 1e-11 defines an equilibrium along that
// mode.
TEST(HeightOptimizer, AdjointGradientOnTheReferenceSaddleMatchesFiniteDifferences) {
  const core::Design d = import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/saddle_5t.json.gz");
  simulate::DeploymentOptions dep;
  dep.final_check = false;  // the optimiser re-solves in its own scene
  simulate::Model model(d, dep.model);
  const simulate::DeploymentReport r = simulate::deploy(model, dep);
  ASSERT_TRUE(r.converged) << r.reason;
  OptimizationOptions o;
  o.equilibrium.gradient_tolerance = 1e-11;
  o.equilibrium.max_iterations = 400;
  HeightOptimizer opt(model, o);
  const Eigen::VectorXd p0 = opt.initial_parameters();
  std::string why;
  for (const double attraction : {1e-3, 1e-5}) {
    if (attraction != 1e-3) opt.set_simulation_attraction(attraction);
    ASSERT_TRUE(std::isfinite(opt.evaluate(p0, &why).total)) << why;
    const Eigen::VectorXd g = opt.gradient();
    for (int k = 0; k < 2; ++k) {
      const Eigen::VectorXd dir = umbrella::test::random_direction(static_cast<int>(p0.size()), 11 + k);
      const double err = best_adjoint_error(opt, p0, g, dir, {3e-5, 1e-5, 3e-6, 1e-6});
      std::printf("saddle, attraction %g, direction %d: best relative error %.2e\n", attraction, k, err);
      EXPECT_LT(err, 1e-4) << "attraction " << attraction << ", direction " << k;
    }
  }
}

// D̂ (paper §5.2.3) at the deployed dome: its x-gradient (through the elastic Hessian and the
// plate normals' rotation) against central differences of D̂ with a step sweep, for each of the
// normal, tangential and torque parts, with a threshold that leaves ~70 % of the plates active.
TEST(PlateForceObjective, GradientInXMatchesFiniteDifferences) {
  simulate::Model m = deployed_dome();
  m.reset_parametrization();
  EXPECT_LE(PlateForceObjective::automatic_threshold(m), 0.0);
  // The term is C¹ where a plate's separation force crosses the threshold: central differences
  // straddling such a kink lose an order. The automatic threshold (a percentile interpolated
  // between two plates) can sit next to a plate, so the test takes the midpoint between the two
  // plates around the 30th percentile, as far from both kinks as the data allow.
  double eps = 0;
  {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(m.num_dofs());
    m.elastic_energy(&g, nullptr);
    std::vector<double> sep;
    for (const auto& u : m.design().umbrellas)
      for (int j : {u.top_joint, u.bottom_joint})
        sep.push_back(-m.joint_normal(j).dot(g.segment<3>(m.joint_position_dof(j))));
    std::sort(sep.begin(), sep.end());
    const std::size_t i = static_cast<std::size_t>(0.3 * static_cast<double>(sep.size() - 1));
    eps = 0.5 * (sep[i] + sep[i + 1]);
  }
  EXPECT_LE(eps, 0.0);
  const Eigen::VectorXd x0 = m.x();
  struct Case {
    const char* name;
    PlateForceWeights w;
  };
  for (const Case& c : {Case{"normal", {1, 0, 0, eps}}, Case{"tangential", {0, 1, 0, eps}},
                        Case{"torque", {0, 0, 1, eps}}, Case{"all", {1, 0.5, 2, eps}}}) {
    const PlateForceObjective D(m, c.w);
    const int n = m.num_dofs();
    auto f = [&](const Eigen::VectorXd& x, Eigen::VectorXd* g, Eigen::SparseMatrix<double>* H) {
      m.set_x(x);
      const double v = D.evaluate(m, g).value;
      if (H) *H = Eigen::SparseMatrix<double>(n, n);  // D̂'s Hessian is not needed (L-BFGS)
      return v;
    };
    Eigen::VectorXd g0;
    m.set_x(x0);
    const PlateForceValue v0 = D.evaluate(m, &g0);
    ASSERT_GT(v0.value, 0) << c.name;
    ASSERT_GT(g0.norm(), 0) << c.name;
    for (unsigned seed : {1u, 2u}) {
      // Model units: the dome's bounding box is 1, rods move ~1e-3 in a deployment.
      const auto r = test::check_derivatives(f, x0, test::random_direction(n, seed),
                                             {1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9});
      EXPECT_LT(r.gradient_error, 1e-6)
          << c.name << " seed " << seed << " best step " << r.best_gradient_step;
    }
    m.set_x(x0);
  }
}

// ∂D̂/∂L at fixed x equals the mixed product (∂²E/∂L∂x)·s with the seed s = ∂D̂/∂(∇E).
TEST(PlateForceObjective, RestLengthDerivativeIsTheMixedProductWithTheSeed) {
  simulate::Model m = deployed_dome();
  m.reset_parametrization();
  const PlateForceObjective D(m, {1, 0.5, 2, PlateForceObjective::automatic_threshold(m)});
  Eigen::VectorXd dx, s;
  D.evaluate(m, &dx, &s);
  const Eigen::VectorXd x0 = m.x();
  const double h = 1e-6 / s.lpNorm<Eigen::Infinity>();
  m.set_x(x0 + h * s);
  const Eigen::VectorXd plus = m.elastic_energy_rest_length_gradient();
  m.set_x(x0 - h * s);
  const Eigen::VectorXd minus = m.elastic_energy_rest_length_gradient();
  m.set_x(x0);
  const Eigen::VectorXd mixed = (plus - minus) / (2 * h);
  int checked = 0;
  for (int seg : {0, 3, 40, 111, 222, 300, 400}) {
    const double L = m.segment_rest_length(seg);
    double best = 1e300;
    for (double rel : {1e-4, 1e-5, 1e-6, 1e-7}) {
      m.set_segment_rest_length(seg, L * (1 + rel));
      const double Dp = D.evaluate(m).value;
      m.set_segment_rest_length(seg, L * (1 - rel));
      const double Dm = D.evaluate(m).value;
      m.set_segment_rest_length(seg, L);
      const double fd = (Dp - Dm) / (2 * rel * L);
      best =
          std::min(best, std::abs(fd - mixed[seg]) / std::max({std::abs(fd), std::abs(mixed[seg]), 1e-300}));
    }
    EXPECT_LT(best, 1e-5) << "segment " << seg;
    ++checked;
  }
  EXPECT_EQ(checked, 7);
}

// dJ/dp with all three terms (fit + energy + force, the authors' ι = 1e8) against central
// differences of J, each J a re-solved equilibrium.
TEST(HeightOptimizer, AdjointGradientWithTheForceTermMatchesFiniteDifferences) {
  OptimizationOptions o;
  o.force_weight = 1e8;
  o.equilibrium.gradient_tolerance = 1e-11;
  o.equilibrium.max_iterations = 100;
  HeightOptimizer opt(deployed_dome(), o);
  EXPECT_LT(opt.force_threshold(), 0.0);
  const Eigen::VectorXd p0 = opt.initial_parameters();
  std::string why;
  const ObjectiveTerms t0 = opt.evaluate(p0, &why);
  ASSERT_TRUE(std::isfinite(t0.total)) << why;
  ASSERT_GT(t0.force, 0);
  EXPECT_GT(t0.tensile_plates, 0);
  std::printf("dome, fit+energy+force: fit %.4g energy %.4g force %.4g, %d tensile plates, eps %.3g\n",
              t0.fit, t0.energy, t0.force, t0.tensile_plates, opt.force_threshold());
  const Eigen::VectorXd g = opt.gradient();
  for (int k = 0; k < 2; ++k) {
    const Eigen::VectorXd d = umbrella::test::random_direction(static_cast<int>(p0.size()), 5 + k);
    EXPECT_LT(best_adjoint_error(opt, p0, g, d, {4e-6, 2e-6, 1e-6}), 2e-3) << "direction " << k;
  }
}

// H_J·δp from the second-order sensitivities against central differences of the adjoint gradient
// (each gradient at a re-solved equilibrium), for fit + energy and with the force term.
TEST(HeightOptimizer, HessianVectorProductMatchesDifferencesOfTheGradient) {
  for (double force : {0.0, 1e8}) {
    OptimizationOptions o;
    o.force_weight = force;
    o.equilibrium.gradient_tolerance = 1e-11;
    o.equilibrium.max_iterations = 100;
    HeightOptimizer opt(deployed_dome(), o);
    const Eigen::VectorXd p0 = opt.initial_parameters();
    std::string why;
    ASSERT_TRUE(std::isfinite(opt.evaluate(p0, &why).total)) << why;
    const Eigen::VectorXd d = test::random_direction(static_cast<int>(p0.size()), 17);
    const Eigen::VectorXd Hd = opt.hessian_vector_product(d);
    ASSERT_TRUE(Hd.allFinite());
    double best = 1e300;
    for (double h : {4e-6, 2e-6, 1e-6}) {
      ASSERT_TRUE(std::isfinite(opt.evaluate(p0 + h * d, &why).total)) << why;
      const Eigen::VectorXd gp = opt.gradient();
      ASSERT_TRUE(std::isfinite(opt.evaluate(p0 - h * d, &why).total)) << why;
      const Eigen::VectorXd gm = opt.gradient();
      const Eigen::VectorXd fd = (gp - gm) / (2 * h);
      best = std::min(best, (fd - Hd).norm() / std::max(fd.norm(), 1e-300));
    }
    std::printf("HVP vs FD of the gradient (force weight %g): relative error %.2e, |Hd| %.3e\n", force, best,
                Hd.norm());
    EXPECT_LT(best, 1e-2) << "force weight " << force;
    // Symmetry: d2ᵀ(H d1) = d1ᵀ(H d2) (a wrong sign or a missing term breaks it).
    ASSERT_TRUE(std::isfinite(opt.evaluate(p0, &why).total)) << why;
    const Eigen::VectorXd d2 = test::random_direction(static_cast<int>(p0.size()), 18);
    const Eigen::VectorXd Hd2 = opt.hessian_vector_product(d2);
    EXPECT_NEAR(d2.dot(Hd), d.dot(Hd2), 1e-3 * Hd.norm() * 1.0) << "force weight " << force;
  }
}

TEST(HeightOptimizer, ShortRunDecreasesJAndRespectsBounds) {
  OptimizationOptions o;
  o.max_iterations = 3;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  EXPECT_EQ(r.iterations, 3) << r.status;
  EXPECT_EQ(r.status, "MAX_ITERATIONS");
  EXPECT_LT(r.after.total, r.before.total);
  EXPECT_LT(r.deviation_after.max_rel, 0.02);
  ASSERT_EQ(r.top_mm.size(), 37u);
  for (std::size_t u = 0; u < r.top_mm.size(); ++u) {
    EXPECT_GE(r.top_mm[u], dome().params.min_height);
    EXPECT_GE(r.bottom_mm[u], dome().params.min_height);
  }
  // The optimised design carries the heights.
  const core::Design out = design_with_heights(dome(), r.top_mm, r.bottom_mm);
  EXPECT_EQ(out.source.kind, "optimize");
  for (std::size_t u = 0; u < r.top_mm.size(); ++u) {
    EXPECT_NEAR(out.umbrellas[u].top_height, r.top_mm[u], 1e-9);
    const auto h = core::measured_heights(out, static_cast<int>(u));
    EXPECT_NEAR(h.top, r.top_mm[u], 1e-6);
    EXPECT_NEAR(h.bottom, r.bottom_mm[u], 1e-6);
  }
  ASSERT_EQ(r.history.size(), 4u);
  for (std::size_t i = 1; i < r.history.size(); ++i)
    EXPECT_LT(r.history[i].terms.total, r.history[i - 1].terms.total);
  // The authors' validation: releasing the small attraction (1e-3) of the optimisation scene,
  // pinned, moves the dome only slightly (it is stiff); the optimiser itself is left untouched.
  simulate::Model released = opt.model();
  const simulate::DeploymentReport rel = release_validation(opt, simulate::DeploymentOptions{}, &released);
  ASSERT_TRUE(rel.converged) << rel.reason;
  EXPECT_NEAR(rel.deviation.max_rel, r.deviation_after.max_rel, 0.003);
  EXPECT_LT(rel.deviation.max_rel, 0.02);
  EXPECT_EQ((released.x() - opt.model().x()).lpNorm<Eigen::Infinity>() > 0, true);
}

// Issue 22: the dome's optimisation ends by the convergence rule, well before the cap, says why,
// and the design it returns deploys from rest (attraction off) close to the target.
TEST(HeightOptimizer, DomeStopsByTheConvergenceRuleBeforeTheCap) {
  OptimizationOptions o;  // defaults: the rule on, cap 100
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  std::printf("dome (5 edges/segment): %s after %d iterations, %d evaluations, %.1f s: %s\n",
              r.status.c_str(), r.iterations, r.evaluations, r.wall_time_s, r.stop_reason.c_str());
  EXPECT_EQ(r.status, "CONVERGED");
  EXPECT_TRUE(r.success);
  EXPECT_LT(r.iterations, 60);
  EXPECT_GT(r.iterations, o.convergence.window);
  EXPECT_NE(r.stop_reason.find("over the last 10 iterations"), std::string::npos) << r.stop_reason;
  ASSERT_FALSE(r.history.empty());
  EXPECT_DOUBLE_EQ(r.history.back().terms.total, r.after.total);
  const simulate::DeploymentReport val = deployed_from_rest(r);
  ASSERT_TRUE(val.converged) << val.reason;
  std::printf(
      "validated from rest: max deviation %.4f %% (input %.4f %%)\n", 100 * val.deviation.max_rel,
      100 * simulate::measure_deviation(deployed_dome(), simulate::TargetSurface(dome().target)).max_rel);
  // Measured 0.240 % (1.374 % before): issue 22 asks for 0.20 %, which the fit + energy objective
  // does not reach on the dome at any iteration count (0.237-0.248 % from rest at 10 edges).
  EXPECT_LT(val.deviation.max_rel, 0.0026);
}

// Issue 22's max-deviation stage: after the least-squares optimum (β = 1e7), the fit's distances
// to the power 12 lower the maximum deviation, at the equilibrium and deployed from rest. The
// least-squares optimum leaves the plate centres outside the target and the X joints inside.
TEST(HeightOptimizer, FitPowerStageLowersTheMaximumDeviation) {
  OptimizationOptions o;
  o.fit_weight = 1e7;
  o.fit_power = 12;
  o.fit_power_weight = 1e9;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  const StageSummary* power = r.stage("fit_power");
  ASSERT_NE(power, nullptr);
  std::printf(
      "dome (5 edges/segment), fit power 12 from iteration %d: %s after %d iterations, %.1f s; max "
      "deviation %.4f %% -> %.4f %%\n",
      power->first_iteration, r.status.c_str(), r.iterations, r.wall_time_s,
      100 * power->start_deviation_max_rel, 100 * r.deviation_after.max_rel);
  ASSERT_GT(power->first_iteration, 0);
  EXPECT_EQ(power->first_iteration, r.stages[0].iterations);
  EXPECT_GT(r.iterations, power->first_iteration);  // the stage made progress
  EXPECT_EQ(opt.fit_power(), 12);
  // Its start is the least-squares stage's result, J there in the minimax form.
  EXPECT_NEAR(power->start_deviation_max_rel, r.stages[0].deviation_max_rel,
              1e-4 * r.stages[0].deviation_max_rel);
  EXPECT_NE(power->start.total, r.stages[0].best_total);
  EXPECT_GE(power->start.total, power->best_total);
  EXPECT_LT(r.deviation_after.max_rel, 0.95 * power->start_deviation_max_rel);
  const auto json = optimization_report_to_json(r);
  ASSERT_EQ(json["stages"].size(), 2u);
  EXPECT_EQ(json["stages"][1]["from_iteration"].get<int>(), power->first_iteration);
  EXPECT_EQ(json["stages"][1]["deviation_max_rel_start"].get<double>(), power->start_deviation_max_rel);
  EXPECT_EQ(json["stages"][0]["from_iteration"].get<int>(), 0);
  EXPECT_EQ(json["stages"][0]["objective_start"]["total"].get<double>(), r.before.total);
  const simulate::DeploymentReport val = deployed_from_rest(r);
  ASSERT_TRUE(val.converged) << val.reason;
  std::printf("validated from rest: max deviation %.4f %%\n", 100 * val.deviation.max_rel);
  EXPECT_LT(val.deviation.max_rel, 0.97 * power->start_deviation_max_rel);
  // Bad settings are refused before any solve.
  OptimizationOptions bad;
  bad.fit_power = 3;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad.fit_power = 8;
  bad.fit_power_weight = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

// Issue 22's fastest route to the max deviation: a coarse least-squares lead-in (|g| < 1e-4, stopped
// once its best max deviation is flat over 5 iterations), then the fit-power stage at the full
// tolerance with no polish, which returns its closest iterate rather than its lowest minimax J.
TEST(HeightOptimizer, CoarseLeadInThenFitPowerStageAtFullToleranceKeepsItsClosestIterate) {
  OptimizationOptions o;
  o.fit_weight = 1e7;
  o.fit_power = 12;
  o.fit_power_weight = 1e9;
  o.coarse_tolerance = 1e-4;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  ASSERT_EQ(r.stages.size(), 2u);  // no polish: the fit-power stage is the full-tolerance one
  EXPECT_EQ(r.stages[0].name, "first");
  EXPECT_EQ(r.stages[0].equilibrium_tolerance, 1e-4);
  EXPECT_NE(r.stages[0].stop_reason.find("the best max deviation improved by"), std::string::npos)
      << r.stages[0].stop_reason;
  EXPECT_EQ(r.stages[1].name, "fit_power");
  EXPECT_EQ(r.stages[1].equilibrium_tolerance, o.equilibrium.gradient_tolerance);
  EXPECT_EQ(opt.equilibrium_tolerance(), o.equilibrium.gradient_tolerance);
  // The result is the stage's closest accepted iterate, re-solved at the full tolerance.
  const StageSummary& power = r.stages[1];
  double closest = power.start_deviation_max_rel;
  for (const auto& h : r.history)
    if (h.iteration > power.first_iteration) closest = std::min(closest, h.deviation_max_rel);
  std::printf(
      "dome (5 edges), coarse lead-in %d iterations, fit-power stage %d: max deviation %.4f %% -> %.4f %%\n",
      r.stages[0].iterations, r.stages[1].iterations, 100 * power.start_deviation_max_rel,
      100 * r.deviation_after.max_rel);
  EXPECT_NEAR(r.deviation_after.max_rel, closest, 1e-3 * closest);
  EXPECT_LT(r.deviation_after.max_rel, 0.95 * power.start_deviation_max_rel);
  const simulate::DeploymentReport val = deployed_from_rest(r);
  ASSERT_TRUE(val.converged) << val.reason;
  std::printf("validated from rest: max deviation %.4f %%\n", 100 * val.deviation.max_rel);
  EXPECT_LT(val.deviation.max_rel, 0.97 * power.start_deviation_max_rel);
  OptimizationOptions bad = o;
  bad.lead_in_window = -1;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = o;
  bad.fit_power_window = -2;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

// Newton-CG returns the fit-power stage's closest iterate too (the NLopt methods' rule).
TEST(HeightOptimizer, NewtonCgFitPowerStageKeepsItsClosestIterate) {
  OptimizationOptions o;
  o.algorithm = OptimizationAlgorithm::NewtonCg;
  o.fit_weight = 1e7;
  o.fit_power = 12;
  o.fit_power_weight = 1e9;
  // Per stage. Measured: the stage's 9th and last iterate is 0.212 %, its 8th 0.190 %, which the
  // optimiser must return.
  o.max_iterations = 12;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  ASSERT_EQ(r.stages.size(), 2u);
  ASSERT_EQ(r.stages[1].name, "fit_power");
  const StageSummary& power = r.stages[1];
  double closest = power.start_deviation_max_rel;
  for (const auto& h : r.history)
    if (h.iteration > power.first_iteration) closest = std::min(closest, h.deviation_max_rel);
  std::printf("newton-cg: fit-power stage %d iterations, %.4f %% -> %.4f %% (closest %.4f %%)\n",
              r.stages[1].iterations, 100 * power.start_deviation_max_rel, 100 * r.deviation_after.max_rel,
              100 * closest);
  EXPECT_GT(r.stages[1].iterations, 0);
  EXPECT_NEAR(r.deviation_after.max_rel, closest, 1e-3 * closest);
}

// Issue 22's multi-fidelity on a cheaper rod model: the lead-in on 5 edges per segment, the
// max-deviation stage on 8 (the test dome carried up to 8 edges stands for the full model): the
// report's stages say which model each ran on, the iterations continue, the final stage improves
// on the lead-in's deviation, and the design deploys from rest on the full model.
TEST(HeightOptimizer, MultilevelRunsTheLeadInOnTheCheapModelAndTheFinalStageOnTheFull) {
  simulate::ModelOptions mo;
  mo.edges_per_segment = 8;
  simulate::Model full(dome(), mo);
  full.set_state_from_model(deployed_dome());
  OptimizationOptions o;
  o.fit_weight = 1e7;
  o.fit_power = 12;
  o.fit_power_weight = 1e9;
  o.coarse_tolerance = 1e-4;
  o.attraction_schedule = {1e-4};  // the final stage goes on in the lead-in's last scene
  std::unique_ptr<HeightOptimizer> last;
  o.lead_in_subdivisions = 5;
  const OptimizationReport r = optimize_heights(full, o, &last);
  ASSERT_EQ(r.stages.size(), 3u);
  EXPECT_EQ(r.stages[0].name, "first");
  EXPECT_EQ(r.stages[1].name, "attraction");
  for (int k : {0, 1}) {
    EXPECT_EQ(r.stages[k].edges_per_segment, 5);
    EXPECT_EQ(r.stages[k].equilibrium_tolerance, 1e-4);
  }
  EXPECT_EQ(r.stages[1].attraction, 1e-4);
  EXPECT_EQ(r.stages[2].name, "fit_power");
  EXPECT_EQ(r.stages[2].edges_per_segment, 8);
  EXPECT_EQ(r.stages[2].attraction, 1e-4);
  EXPECT_EQ(r.stages[2].equilibrium_tolerance, o.equilibrium.gradient_tolerance);
  ASSERT_TRUE(last);
  EXPECT_EQ(last->model().options().edges_per_segment, 8);
  EXPECT_EQ(last->simulation_attraction(), 1e-4);
  EXPECT_EQ(r.iterations, r.stages[0].iterations + r.stages[1].iterations + r.stages[2].iterations);
  for (std::size_t k = 1; k < r.history.size(); ++k)
    EXPECT_GT(r.history[k].iteration, r.history[k - 1].iteration);
  const StageSummary& power = r.stages[2];
  EXPECT_EQ(power.first_iteration, r.stages[0].iterations + r.stages[1].iterations);
  EXPECT_EQ(r.stages[1].first_iteration, r.stages[0].iterations);
  std::printf(
      "multilevel: lead-in %d + %d iterations at 5 edges, fit-power stage %d at 8: %.4f %% -> %.4f %%, %.1f "
      "s\n",
      r.stages[0].iterations, r.stages[1].iterations, r.stages[2].iterations,
      100 * power.start_deviation_max_rel, 100 * r.deviation_after.max_rel, r.wall_time_s);
  EXPECT_LT(r.deviation_after.max_rel, power.start_deviation_max_rel);
  simulate::DeploymentOptions dep;
  dep.model = mo;
  simulate::Model check(design_with_heights(dome(), r.top_mm, r.bottom_mm), dep.model);
  const simulate::DeploymentReport val = simulate::deploy(check, dep);
  ASSERT_TRUE(val.converged) << val.reason;
  std::printf("validated from rest at 8 edges: max deviation %.4f %%\n", 100 * val.deviation.max_rel);
  EXPECT_LT(val.deviation.max_rel, 0.0023);  // the least-squares optimum is 0.24 % from rest
  // Bad settings are refused before any solve.
  OptimizationOptions no_final;
  no_final.lead_in_subdivisions = 5;
  EXPECT_THROW(optimize_heights(full, no_final), InvalidInput);
  for (int edges : {8, 4, 201}) {
    OptimizationOptions bad = o;
    bad.lead_in_subdivisions = edges;
    EXPECT_THROW(optimize_heights(full, bad), InvalidInput) << edges;
  }
  OptimizationOptions staged = o;
  staged.stages = OptimizationStages::LeadIn;
  EXPECT_THROW(optimize_heights(full, staged), InvalidInput);
}

// Issue 22's multi-fidelity: the first stage's equilibria solved to |g| < 1e-5 only, then a polish
// of at most 3 iterations at 1e-8. Against the same optimisation at 1e-8 throughout: fewer Newton
// iterations per equilibrium solve in the coarse stage, a design as good from rest.
TEST(HeightOptimizer, CoarseStageThenPolishCostsFewerNewtonIterationsForTheSameFit) {
  OptimizationOptions full;
  HeightOptimizer ref_opt(deployed_dome(), full);
  const OptimizationReport ref = run_height_optimization(ref_opt, full);
  ASSERT_EQ(ref.stages.size(), 1u);
  EXPECT_EQ(ref.stages[0].name, "first");

  OptimizationOptions o;
  o.coarse_tolerance = 1e-5;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  ASSERT_EQ(r.stages.size(), 2u);
  const StageSummary &coarse = r.stages[0], &polish = r.stages[1];
  EXPECT_EQ(coarse.name, "first");
  EXPECT_EQ(polish.name, "polish");
  EXPECT_DOUBLE_EQ(coarse.equilibrium_tolerance, 1e-5);
  EXPECT_DOUBLE_EQ(polish.equilibrium_tolerance, o.equilibrium.gradient_tolerance);
  EXPECT_DOUBLE_EQ(opt.equilibrium_tolerance(), o.equilibrium.gradient_tolerance);
  EXPECT_GE(polish.iterations, 1);
  EXPECT_LE(polish.iterations, o.polish_iterations);
  EXPECT_EQ(coarse.iterations + polish.iterations, r.iterations);
  const double per_solve_ref = double(ref.stages[0].newton_iterations) / ref.stages[0].equilibrium_solves;
  const double per_solve_coarse = double(coarse.newton_iterations) / coarse.equilibrium_solves;
  std::printf(
      "Newton iterations per equilibrium solve: %.2f at 1e-8, %.2f at 1e-5; %d + %d iterations "
      "against %d; %s\n",
      per_solve_ref, per_solve_coarse, coarse.iterations, polish.iterations, ref.iterations,
      r.stop_reason.c_str());
  EXPECT_LT(per_solve_coarse, 0.85 * per_solve_ref);
  EXPECT_NE(r.stop_reason.find("then polished for"), std::string::npos) << r.stop_reason;
  const auto json = optimization_report_to_json(r);
  ASSERT_EQ(json["stages"].size(), 2u);
  EXPECT_EQ(json["stages"][1]["name"], "polish");
  // Both designs deployed from rest with the defaults.
  auto from_rest = [](const OptimizationReport& rep) {
    const simulate::DeploymentReport val = deployed_from_rest(rep);
    EXPECT_TRUE(val.converged) << val.reason;
    return val.deviation.max_rel;
  };
  const double dev_ref = from_rest(ref), dev = from_rest(r);
  std::printf("from rest: %.4f %% (1e-8 throughout), %.4f %% (coarse + polish)\n", 100 * dev_ref, 100 * dev);
  EXPECT_LT(dev, 1.1 * dev_ref);
  OptimizationOptions bad;
  bad.coarse_tolerance = 1e-9;  // tighter than the full tolerance
  EXPECT_THROW(bad.validate(), InvalidInput);
}

TEST(HeightOptimizer, NewtonCgDecreasesJWithinTheBounds) {
  OptimizationOptions o;
  o.algorithm = OptimizationAlgorithm::NewtonCg;
  o.max_iterations = 3;
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  EXPECT_EQ(r.iterations, 3) << r.status;
  EXPECT_GT(r.hessian_vector_products, 3);
  ASSERT_EQ(r.history.size(), 4u);
  for (std::size_t i = 1; i < r.history.size(); ++i)
    EXPECT_LT(r.history[i].terms.total, r.history[i - 1].terms.total);
  // Newton steps: three iterations take J much further than a gradient method's first steps.
  EXPECT_LT(r.after.total, 0.5 * r.before.total);
  for (std::size_t u = 0; u < r.top_mm.size(); ++u) {
    EXPECT_GE(r.top_mm[u], dome().params.min_height);
    EXPECT_GE(r.bottom_mm[u], dome().params.min_height);
  }
}

// The authors' attraction continuation: a second stage at 1e-5 starts from the first stage's best
// heights in the new scene, gets its own iteration budget, and leaves the optimiser in that scene.
TEST(HeightOptimizer, AttractionScheduleRunsOneStagePerWeight) {
  OptimizationOptions o;
  o.max_iterations = 2;
  o.attraction_schedule = {1e-5};
  HeightOptimizer opt(deployed_dome(), o);
  EXPECT_DOUBLE_EQ(opt.simulation_attraction(), 1e-3);
  const OptimizationReport r = run_height_optimization(opt, o);
  EXPECT_EQ(r.iterations, 4) << r.status;
  EXPECT_DOUBLE_EQ(opt.simulation_attraction(), 1e-5);
  EXPECT_LT(r.after.total, r.before.total);
  // With the weaker pull the optimised equilibrium is nearly the structure's own: releasing it
  // moves the midsurface by less than with 1e-3.
  const simulate::DeploymentReport rel = release_validation(opt, simulate::DeploymentOptions{});
  ASSERT_TRUE(rel.converged) << rel.reason;
  EXPECT_NEAR(rel.deviation.max_rel, r.deviation_after.max_rel, 2e-4);
  OptimizationOptions bad;
  bad.attraction_schedule = {0.0};
  EXPECT_THROW(bad.validate(), InvalidInput);
}

// Newton-CG follows the schedule too (it used to ignore it silently and end at the first weight).
TEST(HeightOptimizer, NewtonCgRunsOneStagePerAttractionWeight) {
  OptimizationOptions o;
  o.algorithm = OptimizationAlgorithm::NewtonCg;
  o.max_iterations = 2;
  o.attraction_schedule = {1e-5};
  HeightOptimizer opt(deployed_dome(), o);
  const OptimizationReport r = run_height_optimization(opt, o);
  EXPECT_EQ(r.iterations, 4) << r.status;  // two per stage
  EXPECT_DOUBLE_EQ(opt.simulation_attraction(), 1e-5);
  EXPECT_LT(r.after.total, r.before.total);
}

TEST(HeightOptimizer, SingleHeightKeepsTopEqualToBottom) {
  OptimizationOptions o;
  o.single_height = true;
  o.max_iterations = 1;
  HeightOptimizer opt(deployed_dome(), o);
  EXPECT_EQ(opt.num_variables(), 37);
  const OptimizationReport r = run_height_optimization(opt, o);
  EXPECT_LT(r.after.total, r.before.total);
  ASSERT_EQ(r.top_mm.size(), 37u);
  bool changed = false;
  for (std::size_t u = 0; u < r.top_mm.size(); ++u) {
    EXPECT_EQ(r.top_mm[u], r.bottom_mm[u]);
    changed |= std::abs(r.top_mm[u] - dome().umbrellas[u].top_height) > 1e-6;
  }
  EXPECT_TRUE(changed);
}

// Issue 22's trust region on the equilibrium's basin (OptimizationOptions::adapt_height_step): a
// failed re-solve shrinks the height-step limit to a quarter of the failed step, a trial beyond
// it is rejected without a solve, and easy re-solves double the limit back up to max_height_step.
TEST(HeightOptimizer, FailedResolveShrinksTheHeightStepLimitAndEasyOnesRestoreIt) {
  for (const bool adapt : {true, false}) {
    OptimizationOptions o;
    o.adapt_height_step = adapt;
    o.equilibrium.max_iterations = 4;  // every height 7 mm higher cannot converge in 4 steps
    HeightOptimizer opt(deployed_dome(), o);
    ASSERT_TRUE(std::isfinite(opt.evaluate(opt.initial_parameters()).total));
    const double full_mm = opt.height_step_limit_mm();
    EXPECT_NEAR(full_mm, 0.25 * dome().params.min_height, 1e-9 * full_mm);
    const double unit = opt.model().length_scale();
    // Every height `fraction` of the full limit above the accepted ones.
    auto trial = [&](double fraction) {
      const Eigen::VectorXd p = opt.parameters().array() + fraction * full_mm / unit;
      std::string why;
      const bool ok = std::isfinite(opt.evaluate(p, &why).total);
      return std::make_pair(ok, why);
    };
    const auto [ok_big, why_big] = trial(0.9);
    ASSERT_FALSE(ok_big);
    EXPECT_NE(why_big.find("equilibrium failed"), std::string::npos) << why_big;
    EXPECT_EQ(opt.profile().failed_solves, 1);
    if (!adapt) {
      EXPECT_EQ(opt.height_step_limit_mm(), full_mm);
      continue;
    }
    EXPECT_NEAR(opt.height_step_limit_mm(), 0.9 / 4 * full_mm, 1e-9 * full_mm);
    // Half the failed step is beyond the new limit: rejected, no solve.
    const int solves = opt.equilibrium_solves();
    const auto [ok_half, why_half] = trial(0.45);
    EXPECT_FALSE(ok_half);
    EXPECT_NE(why_half.find("reduced after a failed re-solve"), std::string::npos) << why_half;
    EXPECT_EQ(opt.equilibrium_solves(), solves);
    EXPECT_EQ(opt.profile().step_limit_rejections, 1);
    // Easy re-solves (a micrometre: one Newton step, a quarter of the budget) double the limit.
    for (const double expected : {0.45, 0.9, 1.0, 1.0}) {
      const auto [ok, why] = trial(1e-4);
      ASSERT_TRUE(ok) << why;
      EXPECT_NEAR(opt.height_step_limit_mm(), expected * full_mm, 1e-9 * full_mm);
    }
    EXPECT_EQ(opt.profile().failed_solves, 1);
    // The accepted heights themselves are not re-solved.
    const int before = opt.equilibrium_solves();
    ASSERT_TRUE(std::isfinite(opt.evaluate(opt.parameters()).total));
    EXPECT_EQ(opt.equilibrium_solves(), before);
  }
}

// A tighter equilibrium tolerance (the polish after a coarse stage) re-solves the accepted
// equilibrium to it once, with a scene change's budget; the accepted heights are then not re-solved.
TEST(HeightOptimizer, TighterToleranceResolvesTheAcceptedEquilibriumOnce) {
  OptimizationOptions o;
  HeightOptimizer opt(deployed_dome(), o);
  opt.set_equilibrium_tolerance(1e-4);
  const int solves0 = opt.equilibrium_solves();  // a looser tolerance solves nothing
  const Eigen::VectorXd p =
      opt.initial_parameters().array() + 0.05 * dome().params.min_height / opt.model().length_scale();
  const ObjectiveTerms coarse = opt.evaluate(p);
  ASSERT_TRUE(std::isfinite(coarse.total));
  EXPECT_EQ(opt.equilibrium_solves(), solves0 + 1);
  opt.set_equilibrium_tolerance(1e-8);
  EXPECT_EQ(opt.equilibrium_solves(), solves0 + 2);
  const ObjectiveTerms fine = opt.evaluate(p);
  ASSERT_TRUE(std::isfinite(fine.total));
  EXPECT_EQ(opt.equilibrium_solves(), solves0 + 2);
  // The state moved to the tighter equilibrium: J as solved there directly.
  HeightOptimizer direct(deployed_dome(), o);
  const ObjectiveTerms reference = direct.evaluate(p);
  ASSERT_TRUE(std::isfinite(reference.total));
  EXPECT_GT(std::abs(coarse.total - reference.total), 1e-4 * reference.total);
  EXPECT_NEAR(fine.total, reference.total, 1e-7 * reference.total);
  EXPECT_THROW(opt.set_equilibrium_tolerance(0), InvalidInput);
}

TEST(HeightOptimizer, OptionsRejectBadValues) {
  OptimizationOptions o;
  o.energy_weight = 0;
  o.fit_weight = 0;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "optimize: every objective term is switched off");
  }
  EXPECT_EQ(optimization_algorithm_from_string("mma"), OptimizationAlgorithm::Mma);
  try {
    optimization_algorithm_from_string("knitro");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "--algorithm: \"knitro\" is not one of lbfgs, mma, slsqp, tnewton, newton-cg");
  }
}

// The CLI refuses bad objective/weight options with exit code 2 and the reason, before any solve.
std::pair<int, std::string> run_cli(const std::string& args) {
  const std::string cmd = std::string(UMBRELLA_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  if (!p) return {-1, out};
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(OptimizeCli, BadObjectiveAndWeightsAreBadInput) {
  if (!std::filesystem::exists(UMBRELLA_CLI)) GTEST_SKIP() << "umbrella-fab is not built";
  const auto dir = std::filesystem::temp_directory_path() / "umbrella_optimize_cli_test";
  std::filesystem::create_directories(dir);
  const std::string in = (dir / "dome.json").string(), out = (dir / "out.json").string();
  core::write_design(dome(), in);
  auto r = run_cli("optimize " + in + " -o " + out + " --objective fit,stress");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--objective: \"stress\" is not one of fit, energy, force"), std::string::npos)
      << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --weights fit=abc");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--weights: \"abc\" is not a number"), std::string::npos) << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --weights stress=1");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--weights: \"stress\" is not one of fit, energy, force"), std::string::npos)
      << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --fit-power 3");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--fit-power must be 2 (off) or lie in [4, 32], got 3"), std::string::npos)
      << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --fit-power-weight 1e9");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--fit-power-weight needs --fit-power"), std::string::npos) << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --lead-in-subdivisions 5");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--lead-in-subdivisions needs a last stage on the full model"), std::string::npos)
      << r.second;
  r = run_cli("optimize " + in + " -o " + out + " --lead-in-window 3");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--lead-in-window needs --fit-power"), std::string::npos) << r.second;
  r = run_cli("optimize " + in + " -o " + out +
              " --fit-power 12 --coarse-tolerance 1e-4 --polish-iterations 2");
  EXPECT_EQ(r.first, 2) << r.second;
  EXPECT_NE(r.second.find("--polish-iterations has no effect with --fit-power"), std::string::npos)
      << r.second;
  EXPECT_FALSE(std::filesystem::exists(out));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace umbrella::design
