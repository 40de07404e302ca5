#pragma once
// `umbrella-fab bench accuracy`: the speed/accuracy trade of a deployment, measured (issue 9).
// Every configuration deploys the same design; its error is measured against the finest
// converged solution (most edges per segment, tightest tolerance): the largest joint
// displacement and the change of the paper's deviation figure, both relative to the target's
// bounding-box diagonal. Time is wall time in this process, reported as a ratio to the default
// configuration run in the same process. Outputs: accuracy.csv, accuracy.svg (error against
// time, log-log, Pareto front marked), accuracy.md and accuracy.json.
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

struct AccuracyStudyOptions {
  std::string design;               ///< the design's file name, for the reports
  std::string out;                  ///< folder for the study's files (created)
  int finest = 16;                  ///< edges per segment of the reference solution
  double finest_tolerance = 1e-10;  ///< Newton tolerance of the reference solution
  bool quick = false;               ///< fewer configurations (for large designs)
  /// Also the design optimisation's speed/accuracy front (issue 22; optimize_study.hpp's
  /// optimization_front on the default model): written to optimization-front.csv and into
  /// accuracy.md and accuracy.json. Each point is a whole optimisation: minutes on the dome.
  bool optimization_front = false;
  std::vector<std::string> optimization_only;  ///< its configurations (empty: all of them)
};

/// Throws SolverError when the reference solution does not converge.
StudyStatus run_accuracy_study(const AccuracyStudyOptions& o, const core::Design& d);

}  // namespace umbrella::studies
