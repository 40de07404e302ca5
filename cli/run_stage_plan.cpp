// The plan stage of `run` (run_stages.hpp): the deployment plan from the flat rest state to the
// optimiser's released equilibrium (umbrella-fab plan; issue 18).
#include <spdlog/spdlog.h>

#include "deployed_input.hpp"
#include "plan_files.hpp"
#include "progress.hpp"
#include "run_config.hpp"
#include "run_stages.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::cli::run {

std::string stage_plan(const RunPaths& p, const RunOptions& o, const nlohmann::json& c) {
  simulate::PlanOptions options = plan_options(c["plan"]);
  if (o.quick) options.try_orders = false;  // all at once, then supports
  const std::string target = p.path("optimize/released.json");
  LoadedDeployment d = load_deployment(target);
  require_equilibrium(d, target, "the plan");
  Progress bar("plan");
  bar.update(0, "from the flat rest state to the optimised equilibrium");
  const simulate::DeploymentPlan plan =
      simulate::plan_deployment(d.model.design(), d.scene.options, d.model.state(), options);
  nlohmann::json j = simulate::plan_to_json(plan);
  j["input"] = "optimize/released.json";
  j["target"]["source"] = "the optimiser's equilibrium, released (optimize/released.json)";
  write_plan_files(plan, j, d.model.design(), d.scene.options, p.path("plan"));
  bar.finish(str_cat(plan.procedure.name, ": ", plan.reaches_target ? "reaches" : "does not reach",
                     " the target, final deviation max ", 100 * plan.outcome.deviation.max_rel, " %"));
  if (plan.reaches_target) return "";
  // Information for the builder, not a failure of the run: the report says so and the later
  // stages go on with the design (validated from rest with the defaults).
  return str_cat("no procedure tried reaches the optimised equilibrium; the closest (", plan.procedure.name,
                 ") ends ", 100 * plan.distance_to_target, " % of the diagonal away");
}

}  // namespace umbrella::cli::run
