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

}  // namespace umbrella::studies
