// Rod model: zero energy and gradient at rest, invariance under rigid motion, and
// finite-difference checks of the gradient and Hessian (style.md §5, §6).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "finite_difference.hpp"
#include "model_terminals.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/model.hpp"

namespace umbrella::simulate {
namespace {

const core::Design& dome() {
  static const core::Design d = design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz");
  return d;
}

Eigen::SparseMatrix<double> to_sparse(const Triplets& t, int n) {
  Eigen::SparseMatrix<double> H(n, n);
  H.setFromTriplets(t.begin(), t.end());
  return H;
}

test::Evaluator rod_evaluator(Model& m) {
  return [&m](const Eigen::VectorXd& x, Eigen::VectorXd* g, Eigen::SparseMatrix<double>* H) {
    m.set_x(x);
    Triplets t;
    if (g) *g = Eigen::VectorXd::Zero(m.num_dofs());
    const double e = m.elastic_energy(g, H ? &t : nullptr);
    if (H) *H = to_sparse(t, m.num_dofs());
    return e;
  };
}

TEST(RodEnergy, RestStateHasZeroEnergyAndGradient) {
  Model m(dome());
  EXPECT_EQ(m.num_dofs(), 15242);  // the authors' count for the dome (issue 3)
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.num_dofs());
  const double e = m.elastic_energy(&g, nullptr);
  EXPECT_LT(std::abs(e), 1e-20);
  EXPECT_LT(g.lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(RodEnergy, GradientAndHessianMatchFiniteDifferences) {
  Model m(dome());
  // A deformed, non-reset state: random perturbation of every variable.
  Eigen::VectorXd x = m.x() + 1e-3 * test::random_direction(m.num_dofs(), 7) * std::sqrt(m.num_dofs());
  m.set_hinge_angles(0.3);
  x.segment<1>(m.joint_angle_dof(5)) = m.x().segment<1>(m.joint_angle_dof(5));
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto r = test::check_derivatives(rod_evaluator(m), x, test::random_direction(m.num_dofs(), seed));
    EXPECT_LT(r.gradient_error, 1e-6) << "seed " << seed;
    EXPECT_LT(r.hessian_error, 1e-5) << "seed " << seed;
  }
}

// At a reset state (ω = 0, where Newton evaluates every Hessian) the joint rotations take the
// closed form of rotate_at_zero; the differences of gradients at ω ≠ 0 use Rodrigues.
TEST(RodEnergy, DerivativesAtAResetStateMatchFiniteDifferences) {
  Model m(dome());
  m.set_hinge_angles(0.3);
  m.set_x(m.x() + 1e-3 * test::random_direction(m.num_dofs(), 17) * std::sqrt(m.num_dofs()));
  m.reset_parametrization();
  const Eigen::VectorXd x = m.x();
  for (unsigned seed : {4u, 5u}) {
    const auto r = test::check_derivatives(rod_evaluator(m), x, test::random_direction(m.num_dofs(), seed));
    EXPECT_LT(r.gradient_error, 1e-6) << "seed " << seed;
    EXPECT_LT(r.hessian_error, 1e-5) << "seed " << seed;
  }
}

// The Newton solver's lower-triangle triplets are exactly the lower triangle of the full Hessian
// (same entries, nothing of the upper triangle), with the same energy and gradient.
TEST(RodEnergy, LowerTriangleTripletsAreTheFullHessiansLowerTriangle) {
  Model m(dome());
  m.set_x(m.x() + 1e-3 * test::random_direction(m.num_dofs(), 11) * std::sqrt(m.num_dofs()));
  const int n = m.num_dofs();
  Triplets full, lower;
  Eigen::VectorXd g_full = Eigen::VectorXd::Zero(n), g_lower = Eigen::VectorXd::Zero(n);
  const double e_full = m.elastic_energy(&g_full, &full);
  const double e_lower = m.elastic_energy(&g_lower, &lower, true);
  EXPECT_EQ(e_full, e_lower);
  EXPECT_EQ((g_full - g_lower).lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_LT(lower.size(), 0.6 * full.size());
  for (const auto& t : lower) ASSERT_GE(t.row(), t.col());
  const Eigen::SparseMatrix<double> H = to_sparse(full, n), L = to_sparse(lower, n);
  const Eigen::SparseMatrix<double> H_lower = H.triangularView<Eigen::Lower>();
  const double scale = H.coeffs().cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 0);
  const Eigen::SparseMatrix<double> D = H_lower - L;
  EXPECT_LT(D.coeffs().cwiseAbs().maxCoeff(), 1e-12 * scale);
}

// A gradient-only evaluation runs in first-order arithmetic (ad::D1: terminal maps, edge frames);
// its gradient and energy must be those of the Hessian evaluation bit for bit, so that the line
// search's trial gradients and the solver's iterates do not depend on which path computed them.
// Checked off ω = 0 (Rodrigues, a line-search trial point) and at a reset state (ω = 0).
TEST(RodEnergy, GradientAloneIsTheHessianEvaluationsGradientBitForBit) {
  Model m(dome());
  m.set_hinge_angles(0.3);
  m.set_x(m.x() + 1e-3 * test::random_direction(m.num_dofs(), 23) * std::sqrt(m.num_dofs()));
  for (bool reset : {false, true}) {
    if (reset) m.reset_parametrization();
    const int n = m.num_dofs();
    Triplets t;
    Eigen::VectorXd g_hess = Eigen::VectorXd::Zero(n), g_alone = Eigen::VectorXd::Zero(n);
    const double e_hess = m.elastic_energy(&g_hess, &t, true);
    const double e_alone = m.elastic_energy(&g_alone, nullptr);
    EXPECT_EQ(e_hess, e_alone) << "reset " << reset;
    EXPECT_GT(g_hess.lpNorm<Eigen::Infinity>(), 0);
    EXPECT_EQ((g_hess - g_alone).lpNorm<Eigen::Infinity>(), 0.0) << "reset " << reset;
  }
}

// At ω = 0 the terminal map's derivatives skip the AD before the joint's rotation
// (terminal_derivatives' closed form): the same value, Jacobian and Hessians as the generic AD,
// bit for bit, for every terminal edge of the dome at a deformed, reset state; and the
// first-order evaluation (terminal_gradient) has the same value and Jacobian there and off ω = 0.
TEST(RodEnergy, TerminalDerivativesAtZeroRotationAndFirstOrderAreTheGenericADsBitForBit) {
  Model m(dome());
  m.set_hinge_angles(0.3);
  m.set_x(m.x() + 1e-3 * test::random_direction(m.num_dofs(), 29) * std::sqrt(m.num_dofs()));
  m.reset_parametrization();
  int compared = 0;
  for (const auto& te : m.terminals()) {
    const model_detail::TerminalDerivs a = model_detail::terminal_derivatives(m, te, m.x());
    const model_detail::TerminalDerivs b = model_detail::terminal_derivatives(m, te, m.x(), false);
    ASSERT_EQ(a.value, b.value);
    ASSERT_EQ(a.jac, b.jac);
    for (int c = 0; c < 7; ++c) ASSERT_EQ(a.hess[c], b.hess[c]) << "output " << c;
    // The first-order evaluation (gradients alone, the mass metric) has the same value and Jacobian.
    const model_detail::TerminalDerivs f = model_detail::terminal_gradient(m, te, m.x());
    ASSERT_EQ(f.value, a.value);
    ASSERT_EQ(f.jac, a.jac);
    compared += m.x().segment<3>(m.joints()[te.joint].dof + 3).isZero(0.0);
  }
  EXPECT_GT(compared, 800);  // terminal edges that took the closed form
  // Off ω = 0 (a trial point): first order against second order, both through Rodrigues.
  m.set_x(m.x() + 1e-3 * test::random_direction(m.num_dofs(), 31) * std::sqrt(m.num_dofs()));
  for (const auto& te : m.terminals()) {
    const model_detail::TerminalDerivs a = model_detail::terminal_derivatives(m, te, m.x());
    const model_detail::TerminalDerivs f = model_detail::terminal_gradient(m, te, m.x());
    ASSERT_EQ(f.value, a.value);
    ASSERT_EQ(f.jac, a.jac);
  }
}

core::Design rotated(const core::Design& d, const Eigen::Matrix3d& R) {
  core::Design r = d;
  for (auto& j : r.joints) {
    j.position = R * j.position;
    j.frame.b = R * j.frame.b;
    j.frame.n = R * j.frame.n;
    for (auto* leaf : {&j.leaf_a, &j.leaf_b})
      for (auto& a : *leaf) a.offset = R * a.offset;
  }
  for (auto& s : r.segments) s.normal = R * s.normal;
  return r;
}

TEST(RodEnergy, ResetKeepsEnergy) {
  Model m(dome());
  Eigen::VectorXd x = m.x() + 1e-3 * test::random_direction(m.num_dofs(), 11) * std::sqrt(m.num_dofs());
  m.set_x(x);
  const double e0 = m.elastic_energy();
  EXPECT_GT(e0, 0);
  m.reset_parametrization();
  EXPECT_NEAR(m.elastic_energy(), e0, 1e-9 * e0);
  // A second deformation after the reset is measured from the new reference frames.
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m.num_dofs());
  m.elastic_energy(&g, nullptr);
  EXPECT_TRUE(g.allFinite());
}

TEST(RodEnergy, InvariantUnderRigidRotation) {
  // The same deformation of a rotated copy of the design stores the same energy.
  const Eigen::Vector3d w(0.3, -0.2, 0.5);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  Model a(dome());
  Model b(rotated(dome(), R));
  const Eigen::VectorXd delta = 1e-3 * test::random_direction(a.num_dofs(), 5) * std::sqrt(a.num_dofs());
  Eigen::VectorXd xa = a.x() + delta, xb = b.x();
  auto rotate_block = [&](int d) {
    xb.segment<3>(d) = R * xa.segment<3>(d) * (a.length_scale() / b.length_scale());
  };
  for (const auto& st : a.segments()) {
    for (int v = 0; v < st.edges - 3; ++v) rotate_block(st.dof + 3 * v);
    for (int e = 0; e < st.edges - 2; ++e)
      xb[st.dof + 3 * (st.edges - 3) + e] = xa[st.dof + 3 * (st.edges - 3) + e];
  }
  for (const auto& js : a.joints()) {
    rotate_block(js.dof);
    xb.segment<3>(js.dof + 3) = R * xa.segment<3>(js.dof + 3);
    xb[js.dof + 6] = xa[js.dof + 6];
    for (int k = 7; k < 7 + static_cast<int>(js.terminals.size()); ++k)  // lengths scale with the unit
      xb[js.dof + k] = xa[js.dof + k] * (a.length_scale() / b.length_scale());
  }
  a.set_x(xa);
  b.set_x(xb);
  const double ea = a.elastic_energy();
  EXPECT_GT(ea, 0);
  // Energies are in normalised units (mm / rest bbox diagonal, which a rotation changes): E ∝ D⁻³.
  const double scale = std::pow(b.length_scale() / a.length_scale(), 3);
  EXPECT_NEAR(b.elastic_energy() * scale, ea, 1e-8 * ea);
}

}  // namespace
}  // namespace umbrella::simulate
