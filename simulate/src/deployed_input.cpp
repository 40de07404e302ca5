// Reading deployed states for their consumers (see deployed_input.hpp).
#include "umbrella/simulate/deployed_input.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "umbrella/core/error.hpp"
#include "umbrella/core/json_text.hpp"
#include "umbrella/simulate/analysis.hpp"

namespace umbrella::simulate {

bool is_deployed_state(const nlohmann::json& j) {
  return j.is_object() && j.value("format", "") == "umbrella-fab/deployed";
}

LoadedDeployment load_deployment(const nlohmann::json& j, const std::string& path) {
  DeployedState ds;
  try {
    ds = deployed_state_from_json(j);
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat(path, ": ", e.what()));
  }
  LoadedDeployment d{Model(ds.design, ds.options), ds.scene, ds.scene_recorded};
  try {
    d.model.set_state(ds.state);
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat(path, ": ", e.what()));
  }
  if (!d.scene_recorded)
    spdlog::warn("{}: no scene recorded (an older file): assuming the design's defaults", path);
  return d;
}

LoadedDeployment load_deployment(const std::string& path) {
  return load_deployment(core::read_json_file(path), path);
}

Equilibrium check_equilibrium(LoadedDeployment& d) {
  Equilibrium e;
  e.gradient_norm = analysed_gradient_norm(d.model, d.scene.options);
  // A converged deployment ends with |g| below its tolerance (below 100× when Newton stopped at
  // round-off); a state of another problem is orders of magnitude off (a spacing factor of 6
  // read as 5: |g| ≈ 1e-2).
  e.limit = std::max(1e3 * d.scene.options.newton.gradient_tolerance, 1e-7);
  return e;
}

Equilibrium require_equilibrium(LoadedDeployment& d, const std::string& path, const std::string& use) {
  const Equilibrium e = check_equilibrium(d);
  if (!e.stationary())
    throw InvalidInput(str_cat(
        path, ": the state is not an equilibrium of its scene (|g| = ", e.gradient_norm,
        " of the energy without attraction, more than ", e.limit, "), so ", use,
        " would be of another problem",
        d.scene_recorded ? "" : "; the file records no scene and was probably deployed with other settings",
        !d.scene_recorded || d.scene.options.final_check
            ? ""
            : "; it was deployed without the final check, with the attraction still pulling",
        ". Re-solve it: umbrella-fab deploy --from ", path, " -o STATE.json"));
  spdlog::debug("{}: equilibrium of its scene, |g| = {:.3e}", path, e.gradient_norm);
  return e;
}

core::Design design_for_scene(const LoadedDeployment& d, const std::string& path, const std::string& use,
                              bool allow_gravity) {
  const DeploymentOptions& o = d.scene.options;
  const auto refuse = [&](const char* field, const std::string& what) {
    throw InvalidInput(str_cat(path, ": scene.", field, ": ", what, "; ", use,
                               " models every umbrella actuated at one separation"));
  };
  if (!o.actuated.empty())
    refuse("actuated", str_cat("the state actuates ", o.actuated.size(), " of ",
                               d.model.design().umbrellas.size(), " umbrellas"));
  if (!o.umbrella_spacing_factors.empty())
    refuse("separation.per_umbrella",
           str_cat(o.umbrella_spacing_factors.size(), " umbrella(s) have a spacing factor of their own"));
  if (o.gravity && !allow_gravity) refuse("gravity", "the state was deployed under gravity");
  core::Design design = d.model.design();
  if (o.spacing_factor > 0 && o.spacing_factor != design.params.target_spacing_factor) {
    spdlog::info("{}: spacing factor {} of the state's scene (the design says {})", path, o.spacing_factor,
                 design.params.target_spacing_factor);
    design.params.target_spacing_factor = o.spacing_factor;
  }
  return design;
}

}  // namespace umbrella::simulate
