#pragma once
// Shared finite-difference checker (style.md §5): central differences along random directions
// over a sweep of step sizes; the best relative error over the sweep must be below a tolerance.
// Using the best of a sweep (not one lucky step) separates truncation error (large steps) from
// round-off (small steps); a wrong derivative has a large error at every step.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace umbrella::test {

struct FdResult {
  double gradient_error = 1e300;  ///< best relative error of g·δ over the sweep
  double hessian_error = 1e300;   ///< best relative error of H δ over the sweep
  double best_gradient_step = 0, best_hessian_step = 0;
};

/// f(x, g*, H*) returns the energy and fills g / H (either may be null).
using Evaluator =
    std::function<double(const Eigen::VectorXd&, Eigen::VectorXd*, Eigen::SparseMatrix<double>*)>;

inline FdResult check_derivatives(const Evaluator& f, const Eigen::VectorXd& x0,
                                  const Eigen::VectorXd& direction,
                                  const std::vector<double>& steps = {1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6,
                                                                      1e-6, 3e-7, 1e-7}) {
  FdResult r;
  Eigen::VectorXd g0;
  Eigen::SparseMatrix<double> H0;
  f(x0, &g0, &H0);
  const double gd = g0.dot(direction);
  const Eigen::VectorXd Hd = H0 * direction;
  for (double h : steps) {
    Eigen::VectorXd gp, gm;
    const double ep = f(x0 + h * direction, &gp, nullptr);
    const double em = f(x0 - h * direction, &gm, nullptr);
    const double fd = (ep - em) / (2 * h);
    const double ge = std::abs(fd - gd) / std::max({std::abs(gd), std::abs(fd), 1e-30});
    if (ge < r.gradient_error) {
      r.gradient_error = ge;
      r.best_gradient_step = h;
    }
    const Eigen::VectorXd fdH = (gp - gm) / (2 * h);
    const double he = (fdH - Hd).norm() / std::max({Hd.norm(), fdH.norm(), 1e-30});
    if (he < r.hessian_error) {
      r.hessian_error = he;
      r.best_hessian_step = h;
    }
  }
  return r;
}

/// A scalar function's derivative against central differences over a sweep of steps: the
/// smallest absolute error |(f(x + h) − f(x − h)) / 2h − df| of the sweep.
inline double best_scalar_derivative_error(const std::function<double(double)>& f, double x, double df,
                                           const std::vector<double>& steps = {1e-3, 1e-4, 1e-5, 1e-6,
                                                                               1e-7}) {
  double best = 1e300;
  for (double h : steps) best = std::min(best, std::abs((f(x + h) - f(x - h)) / (2 * h) - df));
  return best;
}

inline Eigen::VectorXd random_direction(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) d[i] = N(rng);
  return d / d.norm();
}

}  // namespace umbrella::test
