// The options of the height optimisation: algorithm names, defaults and their checks.
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

const char* to_string(OptimizationAlgorithm a) {
  switch (a) {
    case OptimizationAlgorithm::Lbfgs:
      return "lbfgs";
    case OptimizationAlgorithm::Mma:
      return "mma";
    case OptimizationAlgorithm::Slsqp:
      return "slsqp";
    case OptimizationAlgorithm::TNewton:
      return "tnewton";
    case OptimizationAlgorithm::NewtonCg:
      return "newton-cg";
  }
  return "?";
}

OptimizationAlgorithm optimization_algorithm_from_string(const std::string& s) {
  for (auto a : {OptimizationAlgorithm::Lbfgs, OptimizationAlgorithm::Mma, OptimizationAlgorithm::Slsqp,
                 OptimizationAlgorithm::TNewton, OptimizationAlgorithm::NewtonCg})
    if (s == to_string(a)) return a;
  throw InvalidInput(str_cat("--algorithm: \"", s, "\" is not one of lbfgs, mma, slsqp, tnewton, newton-cg"));
}

simulate::NewtonOptions OptimizationOptions::default_equilibrium() {
  simulate::NewtonOptions n;
  // The authors allow 50 (method-notes §3.5). Ours is 400: on the reference saddle the re-solves at
  // small attraction creep along its soft mode for more than 200 iterations, and with 400 they
  // converge (its schedule 1e-5, 1e-7: 0.146 % released with 6 % of the trials rejected, against
  // 2.70 % and 54 % at 200); in its default scene 2 of 41 trials were rejected instead of 65 of
  // 80 at 50, the same design. A re-solve that converges stops early: the dome's take 2-4.
  n.max_iterations = 400;
  n.energy_increase_limit = 2.5;
  n.gradient_tolerance = 1e-8;
  return n;
}

void OptimizationOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(energy_weight) && energy_weight >= 0,
                   "optimize: energy weight must be >= 0, got ", energy_weight);
  UMBRELLA_REQUIRE(std::isfinite(fit_weight) && fit_weight >= 0, "optimize: fit weight must be >= 0, got ",
                   fit_weight);
  UMBRELLA_REQUIRE(std::isfinite(force_weight) && force_weight >= 0,
                   "optimize: force weight must be >= 0, got ", force_weight);
  UMBRELLA_REQUIRE(std::isfinite(force_normal_weight) && force_normal_weight >= 0 &&
                       std::isfinite(force_tangential_weight) && force_tangential_weight >= 0 &&
                       std::isfinite(force_torque_weight) && force_torque_weight >= 0,
                   "optimize: the force term's normal, tangential and torque weights must be >= 0");
  UMBRELLA_REQUIRE(std::isnan(force_threshold_n) || std::isfinite(force_threshold_n),
                   "optimize: the force threshold must be finite (or NaN for automatic)");
  UMBRELLA_REQUIRE(energy_weight > 0 || fit_weight > 0 || force_weight > 0,
                   "optimize: every objective term is switched off");
  UMBRELLA_REQUIRE(fit_rest_share >= 0 && fit_rest_share <= 1, "optimize: fit jp must lie in [0, 1]");
  UMBRELLA_REQUIRE(fit_power == 2.0 || (fit_power >= 4 && fit_power <= 32),
                   "optimize: the fit power must be 2 (off) or lie in [4, 32], got ", fit_power);
  UMBRELLA_REQUIRE(std::isfinite(fit_power_weight) && fit_power_weight > 0,
                   "optimize: the fit-power stage's weight must be > 0, got ", fit_power_weight);
  UMBRELLA_REQUIRE(
      coarse_tolerance == 0 || (std::isfinite(coarse_tolerance) &&
                                coarse_tolerance > equilibrium.gradient_tolerance && coarse_tolerance < 1),
      "optimize: the coarse tolerance must be 0 (off) or lie between the equilibrium tolerance (",
      equilibrium.gradient_tolerance, ") and 1, got ", coarse_tolerance);
  UMBRELLA_REQUIRE(lead_in_window >= 0 && lead_in_window <= 100000,
                   "optimize: the lead-in window must lie in [0, 100000], got ", lead_in_window);
  UMBRELLA_REQUIRE(fit_power_window >= 0 && fit_power_window <= 100000,
                   "optimize: the fit-power window must lie in [0, 100000], got ", fit_power_window);
  UMBRELLA_REQUIRE(lead_in_subdivisions == 0 || (lead_in_subdivisions >= 5 && lead_in_subdivisions <= 200),
                   "optimize: the lead-in's edges per segment must be 0 (off) or lie in [5, 200], got ",
                   lead_in_subdivisions);
  UMBRELLA_REQUIRE(lead_in_subdivisions == 0 || fit_power != 2.0 || coarse_tolerance > 0,
                   "optimize: a cheaper rod model for the lead-in needs a final stage on the full one: "
                   "--fit-power or --coarse-tolerance");
  UMBRELLA_REQUIRE(lead_in_subdivisions == 0 || stages == OptimizationStages::All,
                   "optimize: the multilevel optimisation chooses its stages itself");
  UMBRELLA_REQUIRE(polish_iterations >= 1 && polish_iterations <= 100000,
                   "optimize: the polish stage needs at least 1 iteration, got ", polish_iterations);
  UMBRELLA_REQUIRE(std::isfinite(fit_power_reference) && fit_power_reference > 0 && fit_power_reference < 1,
                   "optimize: the fit-power reference must lie in (0, 1) of l0, got ", fit_power_reference);
  UMBRELLA_REQUIRE(simulation_rest_share >= 0 && simulation_rest_share <= 1,
                   "optimize: simulation jp must lie in [0, 1]");
  UMBRELLA_REQUIRE(std::isfinite(simulation_attraction) && simulation_attraction > 0,
                   "optimize: simulation attraction must be > 0 (it fixes the rigid motion), got ",
                   simulation_attraction);
  UMBRELLA_REQUIRE(std::isfinite(max_height_step), "optimize: max_height_step must be finite");
  for (double w : attraction_schedule)
    UMBRELLA_REQUIRE(std::isfinite(w) && w > 0, "optimize: attraction schedule weights must be > 0, got ", w);
  UMBRELLA_REQUIRE(std::isfinite(trust_radius) && trust_radius > 0, "optimize: trust_radius must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(gradient_tolerance) && gradient_tolerance >= 0,
                   "optimize: gradient_tolerance must be >= 0");
  UMBRELLA_REQUIRE(max_restarts >= 0 && max_restarts <= 1000, "optimize: max_restarts must lie in [0, 1000]");
  UMBRELLA_REQUIRE(max_iterations >= 1 && max_iterations <= 100000,
                   "optimize: --max-iters must lie in [1, 100000], got ", max_iterations);
  UMBRELLA_REQUIRE(relative_objective_tolerance >= 0 && relative_parameter_tolerance >= 0,
                   "optimize: tolerances must be >= 0");
  convergence.validate();
  equilibrium.validate();
}

}  // namespace umbrella::design
