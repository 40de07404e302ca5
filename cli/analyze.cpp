// umbrella-fab analyze: plate forces, stiffness modes and the deployment-path energy of a
// deployed state (paper §4, §5.2.3, Fig. 13).
#include <spdlog/spdlog.h>

#include "analysis_document.hpp"
#include "commands.hpp"
#include "deployed_input.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli {
namespace {

void register_analyze(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, report, plot, path_csv;
    int modes = 16, path = 0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub =
      add_command(app, "analyze", "Plate forces, stiffness modes, bistability",
                  "Analyse a deployed state under the scene it was deployed with (recorded in "
                  "deployed.json): per-plate forces (spacer compression, paper §5.2.3), the "
                  "lowest stiffness modes (H v = λ M v without the attraction term; the six "
                  "rigid motions are told apart by their shape and --modes more are computed) "
                  "and, with --path, the elastic energy along the deployment path (bistability, "
                  "Fig. 13). A state that is not an equilibrium of its scene is refused (exit 2): "
                  "its analysis would be of another problem.",
                  "  umbrella-fab analyze deployed.json --modes 16 --report analysis.json\n"
                  "  umbrella-fab analyze deployed.json --path 20 --plot path.svg --csv path.csv "
                  "--report analysis.json\n");
  sub->add_option("deployed", o->input, "deployed state written by `deploy`")->required();
  sub->add_option("--report", o->report, "analysis report (JSON; - for stdout)")->required();
  sub->add_option("--modes", o->modes,
                  "non-rigid stiffness modes to compute, besides the six rigid motions (0: skip)")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  sub->add_option("--path", o->path, "deployment-path intervals (0: skip)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--plot", o->plot, "SVG plot of the deployment-path energy");
  sub->add_option("--csv", o->path_csv, "CSV of the deployment-path energy");
  sub->callback([o, &action] {
    action = [o] {
      LoadedDeployment d = load_deployment(o->input);
      const Equilibrium eq = require_equilibrium(d, o->input, "the analysis");
      spdlog::info("{}: scene {}, spacing factor {}; |g| = {:.2e} (an equilibrium of it)", o->input,
                   d.scene.name.empty() ? "as recorded" : d.scene.name,
                   simulate::scene_to_json(d.scene)["separation"]["factor"].dump(), eq.gradient_norm);
      AnalysisDocument a = analyse_deployment(d, eq, o->modes, o->path);
      a.report["input"] = o->input;
      spdlog::info("plates: {} of {} in tension (spacer would not hold); min compressive force {:.4g} N",
                   a.tensile_plates, a.forces.size(),
                   a.report["plates"]["min_compressive_force"].get<double>());
      if (o->modes > 0)
        spdlog::info("stiffness: {} rigid and {} non-rigid modes; lowest non-rigid eigenvalue {:.6g}",
                     a.modes.rigid_modes, a.modes.nonrigid_modes, a.modes.lowest_nontrivial);
      if (o->path > 0) {
        if (!o->plot.empty()) {
          const std::string svg = simulate::deployment_path_svg(a.path);
          core::write_file_atomically(o->plot, [&](std::ostream& os) { os << svg; });
        }
        if (!o->path_csv.empty())
          core::write_file_atomically(o->path_csv,
                                      [&](std::ostream& os) { os << deployment_path_csv(a.path); });
        spdlog::info("deployment path: {} samples, energy barrier between rest and deployed: {}",
                     a.path.samples.size(), a.path.has_interior_barrier ? "yes (bistable)" : "no");
      }
      io::write_json(o->report, a.report);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(40, register_analyze);

}  // namespace umbrella::cli
