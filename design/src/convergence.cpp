// The stopping rule of the height optimisation (ConvergenceRule, issue 22): best-so-far values
// over a window of accepted iterations, and the projected gradient.
#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

void ConvergenceRule::validate() const {
  UMBRELLA_REQUIRE(window >= 0 && window <= 100000,
                   "optimize: the convergence window must lie in [0, 100000], got ", window);
  UMBRELLA_REQUIRE(std::isfinite(objective_change) && objective_change >= 0 &&
                       std::isfinite(deviation_change) && deviation_change >= 0,
                   "optimize: the convergence tolerances must be finite and >= 0");
  UMBRELLA_REQUIRE(std::isfinite(gradient_ratio) && gradient_ratio >= 0,
                   "optimize: the convergence gradient ratio must be finite and >= 0");
}

void ConvergenceMonitor::reset() {
  J_.clear();
  best_deviation_.clear();
  gradient0_ = std::numeric_limits<double>::quiet_NaN();
}

std::string ConvergenceMonitor::add(double J, double deviation_max_rel, double projected_gradient_norm) {
  if (rule_.window <= 0) return {};
  J_.push_back(J);
  best_deviation_.push_back(best_deviation_.empty() ? deviation_max_rel
                                                    : std::min(best_deviation_.back(), deviation_max_rel));
  if (std::isnan(gradient0_) && std::isfinite(projected_gradient_norm)) gradient0_ = projected_gradient_norm;
  if (J_.size() > 1 && gradient0_ > 0 && projected_gradient_norm <= rule_.gradient_ratio * gradient0_)
    return fmt::format("projected gradient {:.3g} fell below {:g} x its initial {:.3g}",
                       projected_gradient_norm, rule_.gradient_ratio, gradient0_);
  const std::size_t w = static_cast<std::size_t>(rule_.window);
  if (J_.size() <= w) return {};
  const std::size_t k = J_.size() - 1;
  // Relative to the current values: J > 0 and deviations >= 0 here; guard a zero anyway.
  const double dJ = (J_[k - w] - J_[k]) / std::max(std::abs(J_[k]), 1e-300);
  const double dD = (best_deviation_[k - w] - best_deviation_[k]) / std::max(best_deviation_[k], 1e-300);
  if (dJ < rule_.objective_change && dD < rule_.deviation_change && rule_.objective_change >= 1)
    return fmt::format(
        "converged: over the last {} iterations the best max deviation improved by {:.2f} % (< {:g} %; "
        "J fell by {:.2f} %)",
        w, 100 * dD, 100 * rule_.deviation_change, 100 * dJ);
  if (dJ < rule_.objective_change && dD < rule_.deviation_change)
    return fmt::format(
        "converged: over the last {} iterations J fell by {:.2f} % (< {:g} %) and the best max deviation "
        "improved by {:.2f} % (< {:g} %)",
        w, 100 * dJ, 100 * rule_.objective_change, 100 * dD, 100 * rule_.deviation_change);
  return {};
}

}  // namespace umbrella::design
