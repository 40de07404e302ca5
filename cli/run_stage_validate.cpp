// The validation stage of `run` (run_stages.hpp; issue 18 item 5): deploy the optimised design
// the way the plan says a builder does, so that the figure `run` reports is the one a builder
// gets, not the one of the simulator's attraction-guided default.
#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

namespace {

// The procedures' placement: the best fit of the shape, correspondences first (procedure.hpp); the
// simulator's default deployment uses the correspondences alone, and the same shape can read
// differently.
constexpr const char* kPlanPlacement =
    "the best rigid fit of the shape: the correspondences, then the closest points of the target";

json validation_report(const simulate::ProcedureOutcome& r, const simulate::DeploymentProcedure& proc,
                       const std::string& plan_file) {
  json j = simulate::procedure_outcome_to_json(r);
  j.erase("name");
  j["units"] = "mm";
  j["procedure"] = {{"name", proc.name}, {"description", proc.description}, {"source", plan_file}};
  j["placement"] = kPlanPlacement;
  j["note"] =
      "the optimised design deployed from its flat rest state by the plan, step by step, with no target "
      "attraction; the final state has every spacer in and nothing else holding it (the central joint "
      "pinned)";
  return j;
}

}  // namespace

std::string validated_procedure(const json& report) {
  const json& proc = report.at("procedure");
  return str_cat("deployed from rest by the plan: ", proc.value("name", ""), " (",
                 proc.value("description", ""), "); placed by ", report.value("placement", ""));
}

void stage_validate(const RunPaths& p, const std::string& design_file, const std::string& plan_file,
                    const simulate::DeploymentOptions& opt) {
  const core::Design d = core::read_design(design_file);
  const simulate::DeploymentProcedure proc =
      simulate::procedure_from_plan_json(io::read_json(p.path(plan_file)));
  Progress bar("validate");
  bar.update(0, str_cat("from rest by the plan: ", proc.name, ", ", proc.steps.size(), " step(s)"));
  const simulate::ProcedureOutcome r = simulate::simulate_procedure(d, opt, proc);
  const std::string report = p.path("validate/report.json");
  io::write_json(report, validation_report(r, proc, plan_file));
  if (!r.converged)
    throw SolverError(str_cat("validate: the deployment by the plan (", proc.name,
                              ") did not converge: ", r.reason, " (see ", report, ")"));
  simulate::Model m(d, opt.model);
  m.set_state(r.state);
  simulate::DeploymentOptions recorded = opt;
  recorded.from_current_state = false;
  json state = simulate::deployed_state_to_json(m, recorded);
  state["converged"] = true;
  state["procedure"] = proc.name;
  io::write_json(p.path("validate/deployed.json"), state);
  io::write_triangle_mesh(p.path("validate/deployed.ply"), simulate::deployed_mesh(m));
  bar.finish(str_cat(proc.name, ": ", r.newton_iterations, " Newton iterations, deviation max ",
                     100 * r.deviation.max_rel, " %"));
}

}  // namespace umbrella::cli::run
