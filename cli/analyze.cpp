// umbrella-fab analyze: plate forces, stiffness modes and the deployment-path energy of a
// deployed state (paper §4, §5.2.3, Fig. 13).
#include <spdlog/spdlog.h>

#include <algorithm>

#include "analysis_document.hpp"
#include "commands.hpp"
#include "deployed_input.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli {
namespace {

void log_census(const simulate::EquilibriumCensus& c) {
  for (std::size_t k = 0; k < c.equilibria.size(); ++k) {
    const auto& e = c.equilibria[k];
    std::string who;
    for (const auto& p : e.procedures) who += (who.empty() ? "" : ", ") + p;
    const std::string mirror =
        e.mirror_of >= 0 ? ", the mirror image of equilibrium " + std::to_string(e.mirror_of + 1) : "";
    spdlog::info(
        "equilibrium {}{}: deviation max {:.3f} %, elastic energy {:.4g} N*mm, lowest eigenvalue {:.3g} "
        "({}{}); reached by {}",
        k + 1, static_cast<int>(k) == c.target ? " (target)" : "", 100 * e.deviation.max_rel,
        e.elastic_energy_nmm, e.lowest_eigenvalue, e.stable ? "stable" : "not stable", mirror, who);
  }
  const bool mirrors =
      std::any_of(c.equilibria.begin(), c.equilibria.end(), [](const auto& e) { return e.mirror_of >= 0; });
  if (c.multistable)
    spdlog::info(
        "multistable: the procedure decides which shape a builder gets (umbrella-fab plan finds one that "
        "reaches the target)");
  else
    spdlog::info("monostable among the procedures tried{}",
                 mirrors ? ", up to its mirror image (the flat assembly buckling the other way: bow it the "
                           "target's way first)"
                         : "");
}

void register_analyze(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, report, plot, path_csv;
    int modes = 16, path = 0;
    bool equilibria = false;
    double same_tolerance = 2e-3;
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
                  "--report analysis.json\n"
                  "  umbrella-fab analyze deployed.json --equilibria --report analysis.json\n");
  sub->add_option("deployed", o->input, "deployed state written by `deploy`")->required();
  sub->add_option("--report", o->report, "analysis report (JSON; - for stdout)")->required();
  sub->add_option("--modes", o->modes,
                  "non-rigid stiffness modes to compute, besides the six rigid motions (0: skip)")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  sub->add_option("--path", o->path, "deployment-path intervals (0: skip)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_flag("--equilibria", o->equilibria,
                "multistability: deploy the design from rest by several procedures (all at once, staged, "
                "centre out, boundary in, the simulator's guided default), add the analysed state and list "
                "the distinct stable equilibria with their deviation, energy and lowest eigenvalue");
  sub->add_option("--same-tolerance", o->same_tolerance,
                  "two states are one equilibrium when their joints lie within this fraction of the target "
                  "diagonal (RMS, after rigid alignment)")
      ->check(CLI::Range(1e-8, 0.5))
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
      if (o->equilibria) {
        simulate::CensusOptions co;
        co.same_tolerance = o->same_tolerance;
        const simulate::EquilibriumCensus c =
            simulate::equilibrium_census(d.model.design(), d.scene.options, d.model.state(), co);
        a.report["equilibria"] = simulate::census_to_json(c);
        log_census(c);
      }
      io::write_json(o->report, a.report);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(40, register_analyze);

}  // namespace umbrella::cli
