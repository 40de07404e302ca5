#pragma once
// The deployed-state document (`deployed.json`) and the deployment report (`report.json`).
#include <nlohmann/json.hpp>

#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/simulate/scene.hpp"

namespace umbrella::simulate {

/// {"format": "umbrella-fab/deployed", "version": 1, "units": "mm", "joints": [...] (design
/// joint order), "midsurface_points": [...], "segments": [[polyline]...], "state": {...},
/// "scene": {...}, "design": {...}}. "scene" is the scene the state is an equilibrium of
/// (scene_to_json, its spacing factor written out), so that analyses, the optimisation and the
/// spacers use the problem that was solved, not the design's defaults.
nlohmann::json deployed_state_to_json(const Model& m, const DeploymentOptions& scene);
/// Restores the design, the exact model state and the scene of a deployed.json document (throws
/// InvalidInput naming what is missing or wrong).
struct DeployedState {
  core::Design design;
  ModelOptions options;
  ModelState state;
  /// The scene it was deployed with. A file written before scenes were recorded has none:
  /// then the defaults (the design's spacing factor, every umbrella actuated) and
  /// scene_recorded = false.
  Scene scene;
  bool scene_recorded = false;
};
DeployedState deployed_state_from_json(const nlohmann::json& j);
/// The deployed beams and plate rods as closed rectangular tubes (width × thickness swept along
/// each rod's centreline with its material frame), mm, for viewing.
core::TriangleMesh deployed_mesh(const Model& m);
/// Per-plate forces as written by `analyze` and `run`: {"tensile_count", "min_compressive_force",
/// "per_plate": [{umbrella, plate, compressive_force, tangential_force, torque}]} (N, N·mm).
nlohmann::json plate_forces_to_json(const std::vector<PlateForce>& forces);
/// The stiffness modes as `analyze` and `run` write them: {"eigenvalues", "rigid" (per mode),
/// "rigid_share", "rigid_modes", "nonrigid_modes", "lowest_nontrivial", "note"} (model units).
nlohmann::json stiffness_modes_to_json(const StiffnessModes& modes);
/// {"max_rel", "mean_rel" (fractions of the diagonal), "bbox_diagonal", "max_mm", "mean_mm"}.
nlohmann::json deviation_to_json(const Deviation& d);
/// converged, newton_iterations, wall_time_s, dofs, terms, energy, gradient_norm, deviation, ...
nlohmann::json deployment_report_to_json(const DeploymentReport& r);

}  // namespace umbrella::simulate
