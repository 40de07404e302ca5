// The optimisation stage of `run` (run_stages.hpp).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "deployed_input.hpp"
#include "progress.hpp"
#include "run_config.hpp"
#include "run_stages.hpp"
#include "shared.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/design/reachable.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

namespace {

// The optimisation starts from the preview's equilibrium; when the preview did not converge,
// from a deployment of the initial design with the deploy settings.
simulate::Model optimisation_start(const RunPaths& p, const json& c, json& start) {
  const std::string preview = p.path("preview/deployed.json");
  if (io::read_json(preview).value("converged", true)) {
    start = "preview";
    return load_deployment(preview).model;
  }
  spdlog::warn(
      "[optimize] the preview did not converge: deploying the initial design with the deploy settings");
  const simulate::DeploymentOptions opt = deployment_options(c["deploy"]);
  simulate::Model model(core::read_design(p.path("design/design.json")), opt.model);
  const simulate::DeploymentReport rep = deploy_with_progress(model, opt, "optimize start");
  if (!rep.converged)
    throw SolverError(str_cat("the initial design does not deploy (", rep.reason,
                              ", |g| = ", rep.gradient_norm, "): no equilibrium to optimise from"));
  start = "initial design deployed with the deploy settings (the preview did not converge)";
  return model;
}

}  // namespace

void stage_optimize(const RunPaths& p, const RunOptions& o, const json& c) {
  const json& oc = c["optimize"];
  const core::Design d = core::read_design(p.path("design/design.json"));
  json start;
  simulate::Model model = optimisation_start(p, c, start);
  design::OptimizationOptions opt;
  opt.fit_weight = oc["fit_weight"].get<double>();
  opt.energy_weight = oc["energy_weight"].get<double>();
  opt.force_weight = oc["force_weight"].get<double>();  // ι of D̂ (1e10: no plate in tension, §5.2.3)
  // optimize.objective (run --objective) switches terms off, as optimize --objective does.
  const ObjectiveTerms terms = parse_objective(oc["objective"].get<std::string>());
  if (!terms.fit) opt.fit_weight = 0;
  if (!terms.energy) opt.energy_weight = 0;
  if (!terms.force) opt.force_weight = 0;
  opt.single_height = oc["single_height"].get<bool>();
  opt.attraction_schedule = oc["attraction_schedule"].get<std::vector<double>>();
  opt.fit_power = oc["fit_power"].get<double>();
  opt.fit_power_weight = oc["fit_power_weight"].get<double>();
  opt.coarse_tolerance = oc["coarse_tolerance"].get<double>();
  opt.polish_iterations = oc["polish_iterations"].get<int>();
  opt.lead_in_window = oc["lead_in_window"].get<int>();
  opt.fit_power_window = oc["fit_power_window"].get<int>();
  opt.lead_in_subdivisions = oc["lead_in_subdivisions"].get<int>();
  opt.equilibrium.max_iterations = oc["equilibrium_iterations"].get<int>();
  opt.max_height_step = oc["max_height_step"].get<double>();
  opt.adapt_height_step = oc["adapt_height_step"].get<bool>();
  opt.algorithm = design::optimization_algorithm_from_string(oc["algorithm"]);
  opt.max_iterations = oc[o.quick ? "quick_max_iterations" : "max_iterations"].get<int>();
  Progress bar("optimize");
  opt.on_iteration = [&bar, &opt](const design::IterationRecord& r) {
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "iteration %d/%d, J %.4e (energy %.3e + fit %.3e + force %.3e), deviation max %.3f %%",
                  r.iteration, opt.max_iterations, r.terms.total, r.terms.energy, r.terms.fit, r.terms.force,
                  100 * r.deviation_max_rel);
    bar.update(static_cast<double>(r.iteration) / opt.max_iterations, detail);
  };
  opt.validate();
  const bool reachable = oc["reachable"].get<bool>();
  const design::ReachableOptions ro = reachable ? reachable_options(oc) : design::ReachableOptions{};
  UMBRELLA_REQUIRE(opt.lead_in_subdivisions == 0 || !reachable,
                   "optimize.lead_in_subdivisions and optimize.reachable do not combine");
  std::unique_ptr<design::HeightOptimizer> owned;
  const design::OptimizationReport rep = design::optimize_heights(model, opt, &owned);
  design::HeightOptimizer& hopt = *owned;
  bar.finish(
      str_cat("NLopt ", rep.status, ", ", rep.iterations, " iterations, ", rep.evaluations, " equilibria"));
  if (rep.rejected_evaluations > 0)
    spdlog::warn(
        "[optimize] {} trial(s) rejected: {} failed re-solve(s), {} beyond the height-step limit (first: {})",
        rep.rejected_evaluations, rep.failed_equilibria, rep.step_limit_rejections,
        rep.rejection_reasons.empty() ? "?" : rep.rejection_reasons.front());
  const simulate::DeploymentOptions dep = deployment_options(c["deploy"]);
  std::optional<design::ReachableReport> reach;
  if (reachable) {
    Progress rounds("optimize (reachable)");
    design::OptimizationOptions round_opt = opt;
    round_opt.on_iteration = [&rounds, &ro](const design::IterationRecord& r) {
      char detail[120];
      std::snprintf(detail, sizeof detail, "round iteration %d/%d, deviation max %.3f %%", r.iteration,
                    ro.every, 100 * r.deviation_max_rel);
      rounds.update(static_cast<double>(r.iteration) / ro.every, detail);
    };
    reach = design::optimize_reachable(hopt, round_opt, dep, ro, rep.status, rep.iterations, rep.wall_time_s);
    const design::ReachableRound& s = reach->rounds[reach->selected];
    char detail[160];
    std::snprintf(detail, sizeof detail, "from rest %.3f %% (%s), round %d of %zu", 100 * s.reachable.max_rel,
                  s.procedure.c_str(), reach->selected, reach->rounds.size() - 1);
    rounds.finish(detail);
  }
  const core::Design out = reach ? reach->design : design::design_with_heights(d, rep.top_mm, rep.bottom_mm);
  json j = {
      {"format", "umbrella-fab/optimize-report"},
      {"version", 1},
      {"units", "mm"},
      {"algorithm", oc["algorithm"]},
      // The terms that were on (a term with weight 0 is off whatever the list says).
      {"objective", ObjectiveTerms{opt.fit_weight > 0, opt.energy_weight > 0, opt.force_weight > 0}.str()},
      {"weights", {{"fit", opt.fit_weight}, {"energy", opt.energy_weight}, {"force", opt.force_weight}}},
      {"single_height", opt.single_height},
      {"attraction_schedule", opt.attraction_schedule},
      {"fit_power", opt.fit_power},
      {"fit_power_weight", opt.fit_power_weight},
      {"coarse_tolerance", opt.coarse_tolerance},
      {"polish_iterations", opt.polish_iterations},
      {"lead_in_window", opt.lead_in_window},
      {"fit_power_window", opt.fit_power_window},
      {"lead_in_subdivisions", opt.lead_in_subdivisions},
      {"equilibrium_iterations", opt.equilibrium.max_iterations},
      {"max_height_step", opt.max_height_step},
      {"adapt_height_step", opt.adapt_height_step},
      {"max_iterations", opt.max_iterations},
      {"start", start}};
  j.update(design::optimization_report_to_json(rep));
  if (reach) {
    j["reachable"] = design::reachable_report_to_json(*reach, rep.wall_time_s);
    j["reachable"]["note"] =
        "top_mm/bottom_mm/deviation_after above are the plain optimisation's; optimize/design.json is the "
        "selected round's (reachable.rounds[selected_round])";
  }
  // The equilibrium the optimiser tracked, released (the authors' validation): the plan stage's
  // target, which a deployment from rest may not reach (a multistable design).
  simulate::Model released = hopt.model();
  const simulate::DeploymentReport rel = design::release_validation(hopt, dep, &released);
  if (!rel.converged)
    throw SolverError("the release of the optimised equilibrium did not converge: " + rel.reason);
  j["released"] = {{"deviation", design::deviation_to_json(rel.deviation)},
                   {"newton_iterations", rel.newton_iterations},
                   {"file", "optimize/released.json"}};
  core::write_design(out, p.path("optimize/design.json"));
  io::write_json(
      p.path("optimize/released.json"),
      simulate::deployed_state_to_json(design::released_on_optimised_design(released, out, dep), dep));
  io::write_json(p.path("optimize/report.json"), j);
}

}  // namespace umbrella::cli::run
