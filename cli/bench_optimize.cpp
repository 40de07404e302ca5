// umbrella-fab bench optimize: the flags of the optimisation study (studies/optimize_study.hpp).
#include <memory>

#include "bench.hpp"
#include "shared.hpp"
#include "umbrella/studies/optimize_study.hpp"

namespace umbrella::cli {
namespace {

namespace fs = std::filesystem;

void register_bench_optimize(CLI::App& bench, Action& action) {
  auto o = std::make_shared<studies::OptimizeStudyOptions>();
  CLI::App* sub = bench.add_subcommand(
      "optimize",
      "Design optimisation under several configurations (terms, single/two heights, NLopt algorithms): "
      "time, iterations, equilibrium solves, final J, validated deviation, plates in tension; optimize.csv, "
      ".md and .json. Times are ratios against the first configuration run in the same process.");
  sub->add_option("design", o->design, "design file (.json, or the authors' .json.gz)")->required();
  sub->add_option("-o,--out", o->out, "output folder")->required();
  sub->add_option("--only", o->only, "run only these configurations (names as in the report)");
  sub->add_option("--max-iters", o->max_iterations, "accepted iterations per run (the cap)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option(
         "--converge-window", o->convergence_window,
         "the stopping rule's window of accepted iterations (0: run every configuration to --max-iters)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  sub->add_option("--subdivisions", o->subdivisions, "edges per rod segment")
      ->check(CLI::Range(5, 200))
      ->capture_default_str();
  sub->callback([o, &action] {
    action = [o] {
      const core::Design d = read_design_or_reference(o->design);
      return exit_code(studies::run_optimize_study(*o, d));
    };
  });
}

}  // namespace
UMBRELLA_BENCH_COMMAND(30, register_bench_optimize);

}  // namespace umbrella::cli
