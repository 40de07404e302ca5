// umbrella-fab analyze: plate forces, stiffness modes and the deployment-path energy of a
// deployed state (paper §4, §5.2.3, Fig. 13).
#include <spdlog/spdlog.h>

#include "commands.hpp"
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
  CLI::App* sub = add_command(app, "analyze",
                              "Analyse a deployed state: per-plate forces (spacer compression, paper "
                              "§5.2.3), the lowest stiffness modes "
                              "(H v = λ M v without the attraction term) and, with --path, the elastic "
                              "energy along the deployment path "
                              "(bistability, Fig. 13).",
                              "  umbrella-fab analyze deployed.json --modes 16 --report analysis.json\n"
                              "  umbrella-fab analyze deployed.json --path 20 --plot path.svg --csv path.csv "
                              "--report analysis.json\n");
  sub->add_option("deployed", o->input, "deployed state written by `deploy`")->required();
  sub->add_option("--report", o->report, "analysis report (JSON)")->required();
  sub->add_option("--modes", o->modes, "number of stiffness modes (0: skip)")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  sub->add_option("--path", o->path, "deployment-path intervals (0: skip)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--plot", o->plot, "SVG plot of the deployment-path energy");
  sub->add_option("--csv", o->path_csv, "CSV of the deployment-path energy");
  sub->callback([o, &action] {
    action = [o] {
      const simulate::DeployedState ds = simulate::deployed_state_from_json(io::read_json(o->input));
      simulate::Model model(ds.design, ds.options);
      model.set_state(ds.state);
      simulate::DeploymentOptions scene;
      scene.model = ds.options;
      nlohmann::json rep{
          {"units", "mm"}, {"force_units", "N"}, {"torque_units", "N*mm"}, {"input", o->input}};
      const auto forces = simulate::plate_forces(model);
      rep["plates"] = simulate::plate_forces_to_json(forces);
      const int tensile = rep["plates"]["tensile_count"];
      const double min_comp = rep["plates"]["min_compressive_force"];
      spdlog::info("plates: {} of {} in tension (spacer would not hold); min compressive force {:.4g} N",
                   tensile, forces.size(), min_comp);
      if (o->modes > 0) {
        const auto modes = simulate::stiffness_modes(model, scene, o->modes);
        rep["stiffness"] = {
            {"eigenvalues", modes.eigenvalues},
            {"rigid_modes", modes.rigid_modes},
            {"lowest_nontrivial", modes.lowest_nontrivial},
            {"note",
             "generalised eigenvalues of the Hessian (attraction omitted) w.r.t. the consistent "
             "mass matrix, model units"}};
        spdlog::info("stiffness: lowest non-trivial eigenvalue {:.6g}", modes.lowest_nontrivial);
      }
      if (o->path > 0) {
        const auto path = simulate::deployment_path(model, scene, o->path);
        const double e_scale = std::pow(model.length_scale(), 3);  // model energy -> N·mm
        nlohmann::json samples = nlohmann::json::array();
        for (const auto& s : path.samples)
          samples.push_back({{"deployment_fraction", 1 - s.lambda},
                             {"elastic_energy_nmm", e_scale * s.elastic_energy},
                             {"converged", s.converged}});
        rep["deployment_path"] = {{"samples", samples}, {"has_interior_barrier", path.has_interior_barrier}};
        if (!o->plot.empty()) {
          simulate::DeploymentPath scaled = path;
          for (auto& s : scaled.samples) s.elastic_energy *= e_scale;
          const std::string svg = simulate::deployment_path_svg(scaled);
          core::write_file_atomically(o->plot, [&](std::ostream& os) { os << svg; });
        }
        if (!o->path_csv.empty())
          core::write_file_atomically(o->path_csv, [&](std::ostream& os) {
            os << "# units: elastic energy in N*mm\ndeployment_fraction,elastic_energy_nmm,converged\n";
            for (const auto& s : path.samples)
              os << 1 - s.lambda << ',' << e_scale * s.elastic_energy << ',' << (s.converged ? 1 : 0) << '\n';
          });
        spdlog::info("deployment path: {} samples, energy barrier between rest and deployed: {}",
                     path.samples.size(), path.has_interior_barrier ? "yes (bistable)" : "no");
      }
      io::write_json(o->report, rep);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(40, register_analyze);

}  // namespace umbrella::cli
