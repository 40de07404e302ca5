#pragma once
// Scene files: what a deployment models ("model only what a scene requires", architecture.md).
// A scene is a small versioned JSON document that sets DeploymentOptions:
//
//   {"format": "umbrella-fab/scene", "version": 1,
//    "name": "...", "description": "...",                     (optional, free text)
//    "actuated": "all" | [umbrella indices],                  (partial actuation, paper §6.3)
//    "attraction": 0.1 | {"weight": 0.1, "rest_share": 0.99999},   (0 removes the term)
//    "pin": "none" | "central" | ["central" and/or joint indices],
//    "gravity": false | true | {"enabled": true, "density": 1000 (kg/m³),
//                               "direction": [0, 0, -1], "acceleration": 9.81 (m/s²)},
//    "barrier": true | false,
//    "separation": 5 | {"factor": 5, "per_umbrella": [{"umbrella": 3, "factor": 6}]},   (s / t)
//    "solver": {"tolerance": 1e-8, "max_iterations": 300, "energy_limit": 2.5,
//               "mode": "direct" | "staged", "steps": 8, "weights": [1e-3, 1e-2, 1e-1, 1],
//               "subdivisions": 10, "final_check": true}}
//
// Every key is optional except format and version; a key the scene leaves out keeps the value of
// the options it is applied to (the defaults unless told otherwise). Unknown keys, wrong types
// and out-of-range values are errors naming the field ("scene.gravity.density: ..."). Indices
// are checked against the design when the deployment runs.
#include <nlohmann/json.hpp>
#include <string>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

struct Scene {
  static constexpr const char* kFormat = "umbrella-fab/scene";
  static constexpr int kVersion = 1;
  std::string name, description;
  DeploymentOptions options;
};

/// Applies a scene document on top of `base`. Throws InvalidInput naming the offending field.
Scene scene_from_json(const nlohmann::json& j, const DeploymentOptions& base = {});
/// Reads a scene file (plain or gzip JSON); messages start with the file name.
Scene read_scene(const std::string& path, const DeploymentOptions& base = {});
/// The scene that reproduces s.options (every field written; scene_from_json(scene_to_json(s))
/// gives the same options). Used to record the effective settings in reports.
nlohmann::json scene_to_json(const Scene& s);

}  // namespace umbrella::simulate
