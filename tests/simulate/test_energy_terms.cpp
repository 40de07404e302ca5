// Finite-difference checks of every energy term alone and of the assembled problem on the dome
// (issue 3 "Tests"), and physical invariants of the actuator and barrier.
#include <gtest/gtest.h>

#include "finite_difference.hpp"
#include "term_evaluator.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/simulate/energy.hpp"

namespace umbrella::simulate {
namespace {

const core::Design& dome() {
  static const core::Design d = design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz");
  return d;
}

core::TriangleMesh scaled(const core::TriangleMesh& t, double s) {
  core::TriangleMesh r = t;
  for (auto& v : r.vertices) v *= s;
  return r;
}

using test_terms::term_evaluator;

// A deformed state with non-zero ω, α and θ everywhere.
Eigen::VectorXd perturbed(const Model& m, unsigned seed, double size = 1e-3) {
  return m.x() + size * std::sqrt(m.num_dofs()) * test::random_direction(m.num_dofs(), seed);
}

void expect_derivatives(Model& m, const EnergyTerm& term, double gtol = 1e-6, double htol = 1e-5) {
  const Eigen::VectorXd x = perturbed(m, 3);
  for (unsigned seed : {11u, 12u}) {
    const auto r =
        test::check_derivatives(term_evaluator(m, term), x, test::random_direction(m.num_dofs(), seed));
    EXPECT_LT(r.gradient_error, gtol) << term.name() << " seed " << seed;
    EXPECT_LT(r.hessian_error, htol) << term.name() << " seed " << seed;
  }
}

// Every umbrella actuated, with distinct weights, towards a 15 mm separation.
ActuatorSettings every_umbrella_actuated(const Model& m) {
  ActuatorSettings s;
  for (std::size_t u = 0; u < dome().umbrellas.size(); ++u) {
    s.umbrellas.push_back(static_cast<int>(u));
    s.weights.push_back(0.5 + 0.01 * u);
    s.target_spacing.push_back(15.0 / m.length_scale());
  }
  return s;
}

TEST(EnergyTerms, ActuatorDerivatives) {
  Model m(dome());
  const ActuatorSettings s = every_umbrella_actuated(m);
  ActuatorTerm t(s);
  expect_derivatives(m, t);
}

// A gradient alone is evaluated in first-order arithmetic (ad::D1<12>): the same gradient and
// energy as the Hessian evaluation's, bit for bit, off ω = 0 (a line-search trial) and at it.
TEST(EnergyTerms, ActuatorGradientAloneIsTheHessianEvaluationsGradientBitForBit) {
  Model m(dome());
  const ActuatorSettings s = every_umbrella_actuated(m);
  const ActuatorTerm t(s);
  m.set_x(perturbed(m, 5));
  for (bool reset : {false, true}) {
    if (reset) m.reset_parametrization();
    Triplets h;
    Eigen::VectorXd g_hess = Eigen::VectorXd::Zero(m.num_dofs()), g_alone = g_hess;
    EXPECT_EQ(t.evaluate(m, &g_hess, &h), t.evaluate(m, &g_alone, nullptr)) << "reset " << reset;
    EXPECT_GT(g_hess.lpNorm<Eigen::Infinity>(), 0);
    EXPECT_EQ((g_hess - g_alone).lpNorm<Eigen::Infinity>(), 0.0) << "reset " << reset;
  }
}

TEST(EnergyTerms, BarrierDerivativesAndShape) {
  // Scalar barrier: zero below the activation, C² at it, derivative checks on a sweep.
  const double A = -0.02, B = 10;
  double d1, d2;
  EXPECT_EQ(AngleBarrierTerm::barrier(-0.03, A, B, &d1, &d2), 0.0);
  EXPECT_NEAR(AngleBarrierTerm::barrier(A + 1e-9, A, B, &d1, &d2), 0.0, 1e-20);
  EXPECT_NEAR(d1, 0.0, 1e-12);
  EXPECT_NEAR(d2, 0.0, 1e-6);
  for (double c : {-0.015, 0.0, 0.1, 1.0, 5.0}) {
    AngleBarrierTerm::barrier(c, A, B, &d1, &d2);
    const auto value = [&](double t) { return AngleBarrierTerm::barrier(t, A, B, nullptr, nullptr); };
    const auto slope = [&](double t) {
      double s1 = 0, s2 = 0;
      AngleBarrierTerm::barrier(t, A, B, &s1, &s2);
      return s1;
    };
    EXPECT_LT(umbrella::test::best_scalar_derivative_error(value, c, d1), 1e-6 * std::max(1.0, std::abs(d1)))
        << c;
    EXPECT_LT(umbrella::test::best_scalar_derivative_error(slope, c, d2), 1e-5 * std::max(1.0, std::abs(d2)))
        << c;
  }
  EXPECT_TRUE(std::isinf(AngleBarrierTerm::barrier(B, A, B, nullptr, nullptr)));
  // Term on the dome with every hinge pushed beyond its bounds' activation.
  Model m(dome());
  AngleBarrierTerm t(m);
  EXPECT_GT(t.count(), 0);
  Eigen::VectorXd x = m.x();
  for (std::size_t j = 0; j < m.joints().size(); ++j)
    if (m.joints()[j].hinge) x[m.joint_angle_dof(static_cast<int>(j))] = (j % 2) ? -0.01 : 1.7;
  m.set_x(x);
  EXPECT_GT(t.evaluate(m, nullptr, nullptr), 0);
  const auto r = test::check_derivatives(term_evaluator(m, t), x, test::random_direction(m.num_dofs(), 4));
  EXPECT_LT(r.gradient_error, 1e-6);
  EXPECT_LT(r.hessian_error, 1e-5);
}

TEST(EnergyTerms, AttractionDerivatives) {
  Model m(dome());
  auto target = std::make_shared<TargetSurface>(scaled(dome().target, 1.0 / m.length_scale()));
  for (double jp : {0.99999, 0.1}) {
    AttractionTerm t(m, target, AttractionSettings{0.1, jp, 1.0});
    // The rest state lies far from the target: closest points on faces; the projection is
    // piecewise smooth, so the check uses small steps only.
    const Eigen::VectorXd x = perturbed(m, 5);
    const auto r = test::check_derivatives(term_evaluator(m, t), x, test::random_direction(m.num_dofs(), 6),
                                           {1e-5, 3e-6, 1e-6, 3e-7, 1e-7});
    EXPECT_LT(r.gradient_error, 1e-6) << jp;
    EXPECT_LT(r.hessian_error, 1e-4) << jp;
  }
}

// The fit-power form of the surface part (issue 22's max-deviation stage): derivatives for
// several powers, p = 2 is the least-squares term itself, and the value scales as r_ref^(2−p).
TEST(EnergyTerms, AttractionPowerFormDerivativesAndScaling) {
  Model m(dome());
  auto target = std::make_shared<TargetSurface>(scaled(dome().target, 1.0 / m.length_scale()));
  const Eigen::VectorXd x = perturbed(m, 5);
  m.set_x(x);
  const AttractionTerm plain(m, target, AttractionSettings{0.1, 0.0, 1.0});
  const double E2 = plain.evaluate(m, nullptr, nullptr);
  ASSERT_GT(E2, 0);
  for (double p : {4.0, 8.0, 12.0}) {
    AttractionSettings s{0.1, 0.1, 1.0};
    s.surface_power = p;
    s.surface_reference = 0.02;  // model units: about the perturbed state's distances
    AttractionTerm t(m, target, s);
    const auto r = test::check_derivatives(term_evaluator(m, t), x, test::random_direction(m.num_dofs(), 6),
                                           {1e-5, 3e-6, 1e-6, 3e-7, 1e-7});
    EXPECT_LT(r.gradient_error, 1e-6) << p;
    EXPECT_LT(r.hessian_error, 1e-4) << p;
    // Surface part only (jp = 0): doubling r_ref multiplies the energy by 2^(2−p).
    m.set_x(x);
    AttractionTerm a(m, target, AttractionSettings{0.1, 0.0, 1.0});
    a.set_surface_power(p, 0.02);
    const double Ea = a.evaluate(m, nullptr, nullptr);
    a.set_surface_power(p, 0.04);
    EXPECT_NEAR(a.evaluate(m, nullptr, nullptr), Ea * std::pow(2.0, 2 - p), 1e-12 * Ea) << p;
    a.set_surface_power(2, 0);
    EXPECT_DOUBLE_EQ(a.evaluate(m, nullptr, nullptr), E2) << p;
  }
  AttractionTerm a(m, target, AttractionSettings{0.1, 0.0, 1.0});
  EXPECT_THROW(a.set_surface_power(3, 0.02), InvalidInput);  // φ'' unbounded at the target
  EXPECT_THROW(a.set_surface_power(8, 0), InvalidInput);
  EXPECT_THROW(a.set_surface_power(40, 0.02), InvalidInput);
}

TEST(EnergyTerms, GravityDerivatives) {
  Model m(dome());
  GravityTerm t(m);
  expect_derivatives(m, t);
}

TEST(EnergyTerms, SupportDerivativesAndForce) {
  Model m(dome());
  // Three joints held 10 % of a unit away from where they are (model units).
  std::vector<SupportPoint> held;
  for (int j : {0, 7, 40}) held.push_back({j, m.joint_position(j) + Vec3(0.1, -0.05, 0.02)});
  SupportTerm t(held, 10.0);
  // The force on a held joint pulls it towards its post with k times the distance.
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.num_dofs());
  const double e = t.evaluate(m, &g, nullptr);
  EXPECT_NEAR(e, 3 * 0.5 * 10.0 * (0.01 + 0.0025 + 0.0004), 1e-12);
  EXPECT_TRUE(g.segment<3>(m.joint_position_dof(7)).isApprox(-10.0 * Vec3(0.1, -0.05, 0.02), 1e-12));
  expect_derivatives(m, t);  // leaves the model perturbed
}

TEST(EnergyTerms, AssembledProblemDerivatives) {
  Model m(dome());
  DeploymentOptions o;
  Problem p(m);
  p.add(std::make_unique<RodElasticTerm>(m));
  ActuatorSettings s;
  for (std::size_t u = 0; u < dome().umbrellas.size(); ++u) {
    s.umbrellas.push_back(static_cast<int>(u));
    s.weights.push_back(1.0);
    s.target_spacing.push_back(15.0 / m.length_scale());
  }
  p.add(std::make_unique<ActuatorTerm>(s));
  p.add(std::make_unique<AngleBarrierTerm>(m));
  test::Evaluator f = [&](const Eigen::VectorXd& x, Eigen::VectorXd* g, Eigen::SparseMatrix<double>* H) {
    m.set_x(x);
    Triplets t;
    const double e = p.evaluate(g, H ? &t : nullptr);
    if (H) {
      H->resize(m.num_dofs(), m.num_dofs());
      H->setFromTriplets(t.begin(), t.end());
    }
    return e;
  };
  const auto r = test::check_derivatives(f, perturbed(m, 9), test::random_direction(m.num_dofs(), 10));
  EXPECT_LT(r.gradient_error, 1e-6);
  EXPECT_LT(r.hessian_error, 1e-5);
  // Only the enabled terms are present.
  ASSERT_EQ(p.terms().size(), 3u);
  EXPECT_EQ(p.terms()[0]->name(), "rod_elastic");
  EXPECT_EQ(p.find<AttractionTerm>(), nullptr);
}

}  // namespace
}  // namespace umbrella::simulate
