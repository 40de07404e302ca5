#pragma once
// Private to design/: the trust-region Newton-CG outer solver of run_height_optimization.
#include <Eigen/Core>

#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

/// Bound-constrained trust-region Newton-CG from the iterate p (objective J, gradient g, updated in
/// place to the best iterate found) with exact Hessian-vector products; fills rep's status,
/// iterations, evaluations and history.
void run_newton_cg(HeightOptimizer& hopt, const OptimizationOptions& options, OptimizationReport& rep,
                   Eigen::VectorXd& p, double& J, Eigen::VectorXd& g);

}  // namespace umbrella::design
