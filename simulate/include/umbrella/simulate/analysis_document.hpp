#pragma once
// The analysis of a deployed state as `analyze` and `run` write it (validate/analysis.json):
// plate forces, stiffness modes, the deployment path, and the equilibrium check and scene they
// were made for.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_input.hpp"

namespace umbrella::simulate {

struct AnalysisDocument {
  nlohmann::json report;  ///< units mm, N, N·mm; model units for the eigenvalues
  std::vector<PlateForce> forces;
  StiffnessModes modes;  ///< empty when no modes were asked for
  DeploymentPath path;   ///< energies in N·mm; empty when no path was asked for
  int tensile_plates = 0;
};

/// Analyses `d` (which must be an equilibrium of its scene: require_equilibrium first) with
/// `nonrigid_modes` non-rigid stiffness modes and `path_intervals` path intervals (0: skip
/// either). `progress(fraction, what)` is told before each part.
AnalysisDocument analyse_deployment(LoadedDeployment& d, const Equilibrium& equilibrium, int nonrigid_modes,
                                    int path_intervals,
                                    const std::function<void(double, const std::string&)>& progress = {});

/// The deployment path's energies as CSV ("# units" line, header, one sample per line).
std::string deployment_path_csv(const DeploymentPath& path);

}  // namespace umbrella::simulate
