// Energy terms of a scene (scene_terms.hpp).
#include "scene_terms.hpp"

namespace umbrella::simulate {

std::unique_ptr<GravityTerm> scene_gravity(const Model& m, const DeploymentOptions& scene) {
  const double g_mm_s2 = 1000 * scene.gravity_acceleration;
  if (!scene.gravity_density) return std::make_unique<GravityTerm>(m, g_mm_s2, scene.gravity_direction);
  core::Design heavy = m.design();
  for (auto& material : heavy.materials) material.density = *scene.gravity_density;
  Model masses(heavy, m.options());
  for (int s = 0; s < static_cast<int>(m.segments().size()); ++s)
    masses.set_segment_rest_length(s, m.segment_rest_length(s));
  return std::make_unique<GravityTerm>(masses, g_mm_s2, scene.gravity_direction);
}

}  // namespace umbrella::simulate
