// umbrella-fab bench accuracy: the flags of the speed/accuracy study (studies/accuracy_study.hpp).
#include <memory>

#include "bench.hpp"
#include "shared.hpp"
#include "umbrella/studies/accuracy_study.hpp"

namespace umbrella::cli {
namespace {

namespace fs = std::filesystem;

void register_bench_accuracy(CLI::App& bench, Action& action) {
  auto o = std::make_shared<studies::AccuracyStudyOptions>();
  CLI::App* sub = bench.add_subcommand(
      "accuracy",
      "The speed/accuracy trade of a deployment: sweeps edges per segment, Newton tolerance, deployment mode "
      "(weight rounds, one-shot, staged) and the Hessian strategy one at a time around the default, measures "
      "each configuration's error against the finest converged solution (max joint displacement and "
      "deviation "
      "change, relative to the target diagonal) and its time, and marks the Pareto front. Writes "
      "accuracy.csv, "
      "accuracy.svg, accuracy.md and accuracy.json.");
  sub->footer(
      "Examples:\n  umbrella-fab bench accuracy data/reference/hemisphere_5t.json.gz -o study/dome\n"
      "  umbrella-fab bench accuracy saddle.json -o study/saddle --quick\n");
  sub->add_option("design", o->design, "design file (.json) or one of the authors' designs (.json.gz)")
      ->required();
  sub->add_option("-o,--output", o->out, "folder for the study's files")->required();
  sub->add_option("--finest", o->finest, "edges per segment of the reference solution")
      ->check(CLI::Range(8, 64))
      ->capture_default_str();
  sub->add_option("--finest-tolerance", o->finest_tolerance, "Newton tolerance of the reference solution")
      ->check(CLI::Range(1e-14, 1e-8))
      ->capture_default_str();
  sub->add_flag("--quick", o->quick, "fewer configurations (for large designs)");
  sub->add_flag("--optimization-front", o->optimization_front,
                "also the design optimisation's speed/accuracy front: bench optimize's fit + energy L-BFGS "
                "configurations, each validated from rest on the default model (optimization-front.csv; "
                "minutes on the dome)");
  sub->add_option("--optimization-only", o->optimization_only,
                  "with --optimization-front: only these configurations (names as in bench optimize)")
      ->needs("--optimization-front");
  sub->callback([o, &action] {
    action = [o] {
      const core::Design d = read_design_or_reference(o->design);
      return exit_code(studies::run_accuracy_study(*o, d));
    };
  });
}

}  // namespace
UMBRELLA_BENCH_COMMAND(20, register_bench_accuracy);

}  // namespace umbrella::cli
