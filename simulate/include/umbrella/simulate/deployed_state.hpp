#pragma once
// The deployed-state document (`deployed.json`) and the deployment report (`report.json`).
#include <nlohmann/json.hpp>

#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

/// {"format": "umbrella-fab/deployed", "version": 1, "units": "mm", "joints": [...] (design
/// joint order), "midsurface_points": [...], "segments": [[polyline]...], "design": {...}}.
nlohmann::json deployed_state_to_json(const Model& m);
/// Restores the design and the exact model state of a deployed.json document (throws
/// InvalidInput naming what is missing).
struct DeployedState {
  core::Design design;
  ModelOptions options;
  ModelState state;
};
DeployedState deployed_state_from_json(const nlohmann::json& j);
/// The deployed beams and plate rods as closed rectangular tubes (width × thickness swept along
/// each rod's centreline with its material frame), mm, for viewing.
core::TriangleMesh deployed_mesh(const Model& m);
/// Per-plate forces as written by `analyze` and `run`: {"tensile_count", "min_compressive_force",
/// "per_plate": [{umbrella, plate, compressive_force, tangential_force, torque}]} (N, N·mm).
nlohmann::json plate_forces_to_json(const std::vector<PlateForce>& forces);
/// converged, newton_iterations, wall_time_s, dofs, terms, energy, gradient_norm, deviation, ...
nlohmann::json deployment_report_to_json(const DeploymentReport& r);

}  // namespace umbrella::simulate
