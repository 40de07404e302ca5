#pragma once
// A deployed.json as its consumers (analyze, optimize, export, validate, run) read it: the model
// at the saved state and the scene it was deployed with, and the check that the state is an
// equilibrium of that scene, so that no analysis is made of a problem that was not solved.
#include <string>

#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::simulate {

struct LoadedDeployment {
  Model model;
  Scene scene;  ///< the recorded scene, or the defaults for a file without one
  bool scene_recorded = false;
};

/// True when the JSON file is a deployed state ("format": "umbrella-fab/deployed").
bool is_deployed_state(const nlohmann::json& j);
/// Reads a deployed.json; messages start with the file name. Warns when the file records no scene.
LoadedDeployment load_deployment(const std::string& path);
LoadedDeployment load_deployment(const nlohmann::json& j, const std::string& path);

/// |g| of the analysed energy (analysed_gradient_norm) at the state, and the largest
/// one accepted: a state the scene's deployment converged to has |g| below its tolerance.
struct Equilibrium {
  double gradient_norm = 0;
  double limit = 0;
  bool stationary() const { return gradient_norm <= limit; }
};
Equilibrium check_equilibrium(LoadedDeployment& d);
/// Throws InvalidInput naming the file and saying why when the state is not an equilibrium of
/// its scene; `use` says what was asked ("analyze").
Equilibrium require_equilibrium(LoadedDeployment& d, const std::string& path, const std::string& use);

/// The state's design with the spacing factor of its scene (what its spacers must hold and the
/// height optimisation must target). `use` names the consumer; it models one separation for
/// every umbrella, all of them actuated, so a scene with per-umbrella factors or partial
/// actuation is refused naming the field (and gravity too unless `allow_gravity`).
core::Design design_for_scene(const LoadedDeployment& d, const std::string& path, const std::string& use,
                              bool allow_gravity);

}  // namespace umbrella::simulate
