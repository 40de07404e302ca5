#pragma once
// Private to design/: the trust-region Newton-CG outer solver of run_height_optimization.
#include <Eigen/Core>

#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

/// Bound-constrained trust-region Newton-CG from the iterate p (objective J, gradient g, updated in
/// place to the best iterate found) with exact Hessian-vector products; fills rep's status,
/// iterations, evaluations and history.
/// `monitor` holds the start iterate already and stops the run when the design stopped improving.
void run_newton_cg(HeightOptimizer& hopt, const OptimizationOptions& options, OptimizationReport& rep,
                   Eigen::VectorXd& p, double& J, Eigen::VectorXd& g, ConvergenceMonitor& monitor);

/// ‖g‖ without the components of variables at their lower bound that g pushes further down
/// (the first-order optimality measure of a bound-constrained problem).
double projected_gradient_norm(const Eigen::VectorXd& g, const Eigen::VectorXd& p,
                               const Eigen::VectorXd& lower);

}  // namespace umbrella::design
