#pragma once
// One energy term of a model as the finite-difference checker's evaluator (finite_difference.hpp):
// sets the model's x, returns the term's value, gradient and sparse Hessian there. The model is
// left at the last x evaluated.
#include "finite_difference.hpp"
#include "umbrella/simulate/energy.hpp"

namespace umbrella::simulate::test_terms {

inline test::Evaluator term_evaluator(Model& m, const EnergyTerm& term) {
  return [&m, &term](const Eigen::VectorXd& x, Eigen::VectorXd* g, Eigen::SparseMatrix<double>* H) {
    m.set_x(x);
    Triplets t;
    if (g) *g = Eigen::VectorXd::Zero(m.num_dofs());
    const double e = term.evaluate(m, g, H ? &t : nullptr);
    if (H) {
      H->resize(m.num_dofs(), m.num_dofs());
      H->setFromTriplets(t.begin(), t.end());
    }
    return e;
  };
}

}  // namespace umbrella::simulate::test_terms
