#pragma once
// `umbrella-fab bench extremes`: design::extreme_cases (issue 9, "stability at the extremes") at the
// default resolution plus a 300+ umbrella design; every case either converges to a state that
// passes the physical checks or fails with a diagnosed error. Writes extremes.md and extremes.json.
#include <string>
#include <vector>

#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

struct ExtremesStudyOptions {
  std::string out;            ///< folder for extremes.md and extremes.json (created)
  int subdivisions = 10;      ///< edges per rod segment
  int max_iterations = 3000;  ///< Newton iterations per round (the cap)
  bool no_large = false;      ///< skip the benchmark-only cases (deep cap, 300+ umbrellas)
  std::vector<std::string> only;  ///< case names to run (empty = all); unknown: InvalidInput
};

/// NotConverged when a case is broken (a NaN or Inf, or a failure that does not say why).
StudyStatus run_extremes_study(const ExtremesStudyOptions& o);

}  // namespace umbrella::studies
