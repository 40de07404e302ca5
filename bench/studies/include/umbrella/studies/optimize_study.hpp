#pragma once
// `umbrella-fab bench optimize`: the design optimisation (paper §5.2) under several configurations
// on one design — objective terms (fit + energy, + force), two heights vs one per umbrella
// (paper Fig. 7) and NLopt's gradient algorithms — with time, iterations, equilibrium solves,
// final objective, the validated deviation and the plates left in tension. Times are reported
// as ratios against the first configuration run in the same process (the default: fit + energy,
// L-BFGS); the authors' figures (Knitro Newton-CG on their machine) are quoted beside them.
// Writes optimize.csv, optimize.md and optimize.json.
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

struct OptimizeStudyOptions {
  std::string design;             ///< the design's file name, for the reports
  std::string out;                ///< output folder (created)
  std::vector<std::string> only;  ///< configurations to run (names as in the report); empty = all
  int max_iterations = 100;       ///< accepted iterations per run (the cap)
  int convergence_window = 10;    ///< the stopping rule's window (design::ConvergenceRule); 0: off
  int subdivisions = 10;          ///< edges per rod segment
};

/// NotConverged when the input does not deploy or a configuration fails.
StudyStatus run_optimize_study(const OptimizeStudyOptions& o, const core::Design& d);

/// One point of the optimisation's speed/accuracy trade (issue 22): a configuration's cost, in
/// seconds and in deployments of the same optimised design measured right after it in the same
/// process (CPU seconds, the steadier ratio), and the max deviation of the optimised design
/// deployed from rest on the study's model (its edges per segment, tolerance 1e-8, final check).
struct OptimizationFrontPoint {
  std::string config;
  std::string error;       ///< empty when it ran
  bool validated = false;  ///< the from-rest deployment converged
  int iterations = 0;
  double seconds = 0, deployments = 0, deviation_from_rest = 0;
  bool on_front = false;  ///< no other validated point is both cheaper and closer
};

/// The two-height, fit + energy configurations of bench optimize that use L-BFGS (least squares
/// or the max-deviation stage; full model, coarse equilibria, the cheap rod model), run on `d`
/// deployed at `subdivisions` edges per segment, and their front. `only` restricts them (names
/// as in bench optimize). Throws SolverError when `d` does not deploy.
std::vector<OptimizationFrontPoint> optimization_front(const core::Design& d, int subdivisions,
                                                       const std::vector<std::string>& only = {});

}  // namespace umbrella::studies
