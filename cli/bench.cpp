// umbrella-fab bench: the `bench` subcommand; each study registers itself with
// UMBRELLA_BENCH_COMMAND (bench.hpp). `bench extremes` is declared here (studies/extremes_study.hpp).
#include "bench.hpp"

#include <algorithm>
#include <memory>
#include <utility>
#include <vector>

#include "help_format.hpp"
#include "umbrella/studies/extremes_study.hpp"

namespace umbrella::cli {

namespace {
std::vector<std::pair<int, BenchRegistrar>>& bench_registry() {
  static std::vector<std::pair<int, BenchRegistrar>> r;
  return r;
}
}  // namespace

bool register_bench_command(int order, BenchRegistrar r) {
  bench_registry().emplace_back(order, r);
  return true;
}

namespace {

void register_bench(CLI::App& app, Action& action) {
  CLI::App* bench =
      add_command(app, "bench", "Benchmark studies that write reports",
                  "Benchmark studies that write reports: `extremes` (designs with one parameter at an end "
                  "of its range), `accuracy` (the speed/accuracy trade of deployment), `optimize` (design "
                  "optimisation configurations), `layout` (nesting against a shelf baseline), `validate` "
                  "(scan validation at 100 k to 5 M points).",
                  "  umbrella-fab bench extremes -o study/\n"
                  "  umbrella-fab bench extremes -o study/ --no-large --subdivisions 5\n"
                  "  umbrella-fab bench optimize dome.json -o study/\n"
                  "  umbrella-fab bench validate -o study/ --sizes 100000,1000000\n");
  bench->require_subcommand(1);
  auto studies = bench_registry();
  std::stable_sort(studies.begin(), studies.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& s : studies) s.second(*bench, action);
  // The studies' lines in `bench --help` (their full descriptions are under `bench STUDY --help`).
  auto f = std::dynamic_pointer_cast<HelpFormatter>(bench->get_formatter());
  const std::pair<const char*, const char*> summaries[] = {
      {"extremes", "Deploy designs at the ends of their ranges"},
      {"accuracy", "The speed/accuracy trade of a deployment"},
      {"optimize", "Design optimisation configurations compared"},
      {"layout", "Nesting and bed layout against a shelf baseline"},
      {"validate", "Scan validation at 100 k to 5 M points"}};
  for (const auto& [name, summary] : summaries)
    if (f)
      for (const CLI::App* study : bench->get_subcommands({}))
        if (study->get_name() == name) f->set_summary(study, summary);
}
UMBRELLA_CLI_COMMAND(90, register_bench);

// ---- bench extremes ----------------------------------------------------------------------------

void register_extremes(CLI::App& bench, Action& action) {
  auto o = std::make_shared<studies::ExtremesStudyOptions>();
  CLI::App* sub = bench.add_subcommand(
      "extremes",
      "Deploy the extreme cases (heights at and near the minimum, very tall umbrellas, 0.5 and 10 mm beams, "
      "plate/arm stiffness ratios 1e2 and 1e6, separations 2t and 10t, one and two umbrellas, a deep cap and "
      "a "
      "300+ umbrella hemisphere) and check every result. Writes extremes.md and extremes.json. Exit code 3 "
      "when a case is broken (a NaN or Inf, or a failure that does not say why).");
  sub->footer(
      "Examples:\n  umbrella-fab bench extremes -o study/\n"
      "  umbrella-fab bench extremes -o study/ --only two-umbrellas,thickness-0.5mm\n");
  sub->add_option("-o,--output", o->out, "folder for extremes.md and extremes.json")->required();
  sub->add_option("--subdivisions", o->subdivisions, "edges per rod segment")
      ->check(CLI::Range(5, 200))
      ->capture_default_str();
  sub->add_option("--max-iterations", o->max_iterations, "Newton iterations per round (the cap)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_flag("--no-large", o->no_large, "skip the benchmark-only cases (deep cap, 300+ umbrellas)");
  sub->add_option("--only", o->only, "comma-separated case names to run")->delimiter(',');
  sub->callback([o, &action] { action = [o] { return exit_code(studies::run_extremes_study(*o)); }; });
}
UMBRELLA_BENCH_COMMAND(10, register_extremes);

}  // namespace
}  // namespace umbrella::cli
