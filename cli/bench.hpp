#pragma once
// `umbrella-fab bench <study>`: benchmark studies that write reports (not the benchmark programs
// of bench/). The studies themselves live in the studies library (bench/studies, umbrella::studies);
// each cli/bench_*.cpp (and bench.cpp for `extremes`) only declares a study's flags, reads its
// inputs and calls it. A study registers with UMBRELLA_BENCH_COMMAND(order, fn) the way subcommands
// register with UMBRELLA_CLI_COMMAND; `fn(bench, action)` adds it to the `bench` subcommand.
#include "commands.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::cli {

using BenchRegistrar = void (*)(CLI::App& bench, Action& action);
bool register_bench_command(int order, BenchRegistrar r);

/// The exit code of a study's outcome: 0, 3 (not converged) or 4 (failed).
inline int exit_code(studies::StudyStatus s) {
  switch (s) {
    case studies::StudyStatus::Ok:
      return kOk;
    case studies::StudyStatus::NotConverged:
      return kNotConverged;
    case studies::StudyStatus::Failed:
      break;
  }
  return kInternal;
}

}  // namespace umbrella::cli

#define UMBRELLA_BENCH_COMMAND(order, fn) \
  static const bool fn##_bench_registered_ = ::umbrella::cli::register_bench_command(order, fn)
