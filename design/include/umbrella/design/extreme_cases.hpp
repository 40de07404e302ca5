#pragma once
// The extreme cases of issue 9 ("stability at the extremes") as data, shared by the tests
// (tests/simulate/test_extremes.cpp) and `umbrella-fab bench extremes`: small designs made from
// analytic targets with one parameter pushed to an end of its range (heights at and near the
// minimum, very tall umbrellas, thin and thick beams, soft and very stiff plates, small and large
// target separations, one and two umbrellas), plus a 300+ umbrella design for the benchmark.
//
// Each case must either converge to a state that passes simulate::check_physical, or fail with a
// diagnosed error (an InvalidInput / SolverError, or a non-converged report saying why); it must
// never produce a NaN or run unbounded (every Newton round is capped).
#include <functional>
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/simulate/physical_checks.hpp"

namespace umbrella::design {

struct ExtremeCase {
  std::string name;         ///< short id, e.g. "thickness-0.5mm"
  std::string description;  ///< what is extreme about it
  std::function<core::Design()> make_design;
  simulate::DeploymentOptions options;
  bool expect_convergence = true;  ///< false: a diagnosed failure is the expected outcome
  bool large = false;              ///< benchmark only (minutes, not seconds)
};

/// The cases; `include_large` adds the 300+ umbrella design. `edges_per_segment` is the rod
/// resolution of every case (the tests use 5 to stay fast; the benchmark the default 10).
/// `max_iterations` caps every Newton round.
std::vector<ExtremeCase> extreme_cases(bool include_large, int edges_per_segment = 10,
                                       int max_iterations = 1000);

enum class ExtremeOutcome {
  Converged,         ///< converged and passed every physical check
  DiagnosedFailure,  ///< failed and said why: an error, a non-converged report's reason, or a
                     ///< converged state rejected by a named physical check; numbers finite
  Broken             ///< NaN/Inf anywhere, or a failure without a reason
};
const char* to_string(ExtremeOutcome o);

struct ExtremeResult {
  std::string name, description;
  ExtremeOutcome outcome = ExtremeOutcome::Broken;
  std::string error_kind;  ///< "InvalidInput", "SolverError" or "" (no exception)
  std::string message;     ///< error message, failure reason or failed checks ("" when all is well)
  int umbrellas = 0, dofs = 0, iterations = 0;
  int iteration_cap = 0;  ///< Newton iterations allowed per round
  double wall_time_s = 0;
  double energy = 0, gradient_norm = 0, deviation_max_rel = 0;  ///< normalised energy units; fraction
  double sigma_min = 0, sigma_max = 0, height_min_mm = 0, height_max_mm = 0;
  simulate::PhysicalCheck checks;
};

/// Builds the design, deploys it and checks the result. Errors of the case itself are caught
/// and classified (see ExtremeOutcome); only programming errors propagate.
ExtremeResult run_extreme_case(const ExtremeCase& c);

}  // namespace umbrella::design
