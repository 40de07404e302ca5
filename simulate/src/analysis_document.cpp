// The analysis document (see analysis_document.hpp).
#include "umbrella/simulate/analysis_document.hpp"

#include <cmath>
#include <sstream>

#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::simulate {

AnalysisDocument analyse_deployment(LoadedDeployment& d, const Equilibrium& equilibrium, int nonrigid_modes,
                                    int path_intervals,
                                    const std::function<void(double, const std::string&)>& progress) {
  auto tell = [&](double f, const char* what) {
    if (progress) progress(f, what);
  };
  AnalysisDocument a;
  a.report = {{"units", "mm"},
              {"force_units", "N"},
              {"torque_units", "N*mm"},
              {"scene", scene_to_json(d.scene)},
              {"scene_recorded", d.scene_recorded},
              {"equilibrium",
               {{"gradient_norm", equilibrium.gradient_norm},
                {"limit", equilibrium.limit},
                {"note", "|g| of the analysed energy (no attraction) at the state, model units"}}}};
  a.forces = plate_forces(d.model);
  a.report["plates"] = plate_forces_to_json(a.forces);
  a.tensile_plates = a.report["plates"]["tensile_count"];
  if (nonrigid_modes > 0) {
    tell(0.1, "stiffness modes");
    a.modes = stiffness_modes(d.model, d.scene.options, nonrigid_modes);
    a.report["stiffness"] = stiffness_modes_to_json(a.modes);
  }
  if (path_intervals > 0) {
    tell(0.3, "deployment path");
    a.path = deployment_path(d.model, d.scene.options, path_intervals);
    const double e_scale = std::pow(d.model.length_scale(), 3);  // model energy -> N·mm
    nlohmann::json samples = nlohmann::json::array();
    for (auto& s : a.path.samples) {
      s.elastic_energy *= e_scale;
      samples.push_back({{"deployment_fraction", 1 - s.lambda},
                         {"elastic_energy_nmm", s.elastic_energy},
                         {"converged", s.converged}});
    }
    a.report["deployment_path"] = {{"samples", samples},
                                   {"has_interior_barrier", a.path.has_interior_barrier}};
  }
  return a;
}

std::string deployment_path_csv(const DeploymentPath& path) {
  std::ostringstream os;
  os << "# units: elastic energy in N*mm\ndeployment_fraction,elastic_energy_nmm,converged\n";
  for (const auto& s : path.samples)
    os << 1 - s.lambda << ',' << s.elastic_energy << ',' << (s.converged ? 1 : 0) << '\n';
  return os.str();
}

}  // namespace umbrella::simulate
