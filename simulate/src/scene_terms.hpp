#pragma once
// Private to simulate/: energy terms built the same way wherever a scene is turned into a
// problem (deploy, the analyses, the spacer check).
#include <memory>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

/// Gravity as the scene asks for it: each segment's mass from its material, or, with the scene's
/// own density, from a copy of the model whose materials carry that density (the same rods and
/// rest lengths).
std::unique_ptr<GravityTerm> scene_gravity(const Model& m, const DeploymentOptions& scene);

}  // namespace umbrella::simulate
