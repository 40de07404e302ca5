#pragma once
// The settings of `run` (run.hpp: the defaults and how a --config file merges over them) turned
// into the options of the library calls the stages make.
#include <nlohmann/json.hpp>
#include <string>

#include "umbrella/design/from_target.hpp"
#include "umbrella/design/reachable.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli::run {

/// The `design` section as design options for a design named `name`.
design::DesignOptions design_options(const nlohmann::json& c, const std::string& name);
/// The `deploy` section as deployment options (checked; throws InvalidInput naming the key).
simulate::DeploymentOptions deployment_options(const nlohmann::json& c);
/// The preview's deployment options: `deploy` with the `preview` section's Newton budget.
simulate::DeploymentOptions preview_options(const nlohmann::json& c);
/// The `plan` section as plan options (checked; throws InvalidInput naming the key).
simulate::PlanOptions plan_options(const nlohmann::json& c);
/// The `optimize` section's reachable_* settings (optimize --reachable) as round options
/// (checked; throws InvalidInput naming the key).
design::ReachableOptions reachable_options(const nlohmann::json& optimize_section);
/// A design file (.json, .json.gz) rather than a target surface: the design stage only copies it.
bool is_design_file(const std::string& path);

}  // namespace umbrella::cli::run
