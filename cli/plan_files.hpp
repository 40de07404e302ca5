#pragma once
// The files of a deployment plan, as `plan` and `run`'s plan stage write them into a folder:
// plan.json, supports.csv, assembly-order.csv (the builder's checklist, one action per line in
// order), final.json (the state the plan ends in) and, when the plan needs
// temporary supports, the posts as parts (supports.step, supports.stl, supports-floor.dxf) with
// their bill of materials in plan.json.
#include <nlohmann/json.hpp>
#include <string>

#include "umbrella/fab/parts/bom.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli {

/// Writes the folder `dir` (created when missing); `document` is plan_to_json(plan) plus what
/// the caller adds, and gains "bom" when there are supports. Every file atomically.
void write_plan_files(const simulate::DeploymentPlan& plan, nlohmann::json& document,
                      const core::Design& design, const simulate::DeploymentOptions& scene,
                      const std::string& dir);

/// What the plan document `plan` (plan.json, cited as `source`) adds to the BOM and the assembly
/// map of a design with `umbrellas` umbrellas: each spacer's step and the support posts. Throws
/// InvalidInput when it is not a plan or names an umbrella the design does not have.
fab::DeploymentOrder deployment_order_from_plan(const nlohmann::json& plan, const std::string& source,
                                                std::size_t umbrellas);

}  // namespace umbrella::cli
