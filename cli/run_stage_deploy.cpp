// The preview and validation deployments of `run` (run_stages.hpp).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <tuple>

#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

namespace {

// Newton progress as a fraction: rounds of the weight continuation (plus the final check), and
// inside a round the decrease of log|g| towards the tolerance.
void attach_deploy_progress(simulate::DeploymentOptions& opt, Progress& bar) {
  const int rounds = static_cast<int>(opt.weights.size()) + (opt.final_check ? 1 : 0);
  const double tol = opt.newton.gradient_tolerance;
  auto state = std::make_shared<std::tuple<int, int, double>>(0, -1, 1.0);  // round, last it, g0
  opt.newton.on_iteration = [&bar, rounds, tol, state](int it, double U, double g) {
    auto& [round, last, g0] = *state;
    if (it <= last) ++round;  // a new round restarts the iteration count
    if (it == 0 || it <= last) g0 = std::max(g, tol * 10);
    last = it;
    const double inner = std::clamp(std::log(g0 / std::max(g, tol)) / std::log(g0 / tol), 0.0, 0.95);
    char detail[96];
    std::snprintf(detail, sizeof detail, "round %d/%d, Newton %d, E %.4e, |g| %.2e",
                  std::min(round + 1, rounds), rounds, it, U, g);
    // The first, softest round takes most of the Newton iterations (measured on the dome: about
    // two thirds), so it gets half of the bar; the others share the rest.
    const int r = std::min(round, rounds - 1);
    const double frac = rounds == 1 ? inner
                        : r == 0    ? 0.5 * inner
                                    : 0.5 + 0.5 * (r - 1 + inner) / (rounds - 1);
    bar.update(frac, detail);
  };
}

}  // namespace

std::string rel(const std::string& stage_dir, const std::string& file) {
  return stage_dir + "/" + file;
}

namespace {

std::string not_converged_message(const std::string& dir, const simulate::DeploymentReport& rep,
                                  const std::string& report_file) {
  return str_cat(dir, " deployment did not converge: ", rep.reason, " (|g| = ", rep.gradient_norm, " after ",
                 rep.newton_iterations, " Newton iterations; see ", report_file, ")");
}

// Writes a deployment's files: report.json, deployed.json (the state and its scene) and
// deployed.ply. A deployment that did not converge writes its report, then throws SolverError;
// with `unconverged_ok` (the preview) it writes the last state too, marked "converged": false,
// and returns the reason.
std::string write_deployment(const RunPaths& p, const std::string& dir, simulate::Model& model,
                             const simulate::DeploymentReport& rep, const simulate::DeploymentOptions& scene,
                             bool unconverged_ok) {
  const std::string report_file = p.path(rel(dir, "report.json"));
  io::write_json(report_file, simulate::deployment_report_to_json(rep));
  if (!rep.converged && !unconverged_ok) throw SolverError(not_converged_message(dir, rep, report_file));
  json state = simulate::deployed_state_to_json(model, scene);
  state["converged"] = rep.converged;
  io::write_json(p.path(rel(dir, "deployed.json")), state);
  io::write_triangle_mesh(p.path(rel(dir, "deployed.ply")), simulate::deployed_mesh(model));
  return rep.converged ? "" : str_cat("did not converge: ", rep.reason);
}

}  // namespace

simulate::DeploymentReport deploy_with_progress(simulate::Model& model, simulate::DeploymentOptions opt,
                                                const std::string& stage) {
  Progress bar(stage);
  attach_deploy_progress(opt, bar);
  const simulate::DeploymentReport rep = simulate::deploy(model, opt);
  char detail[160];
  std::snprintf(detail, sizeof detail, "%s, %d Newton iterations, deviation max %.3f %% mean %.3f %%",
                rep.converged ? "converged" : "NOT converged", rep.newton_iterations,
                100 * rep.deviation.max_rel, 100 * rep.deviation.mean_rel);
  bar.finish(detail);
  return rep;
}

// The preview (`preview`) and the validation (`validate`) deployment; only the preview may end
// unconverged (it returns why).
std::string stage_deploy(const RunPaths& p, const std::string& design_file, const std::string& dir,
                         const simulate::DeploymentOptions& opt) {
  const core::Design d = core::read_design(design_file);
  simulate::Model model(d, opt.model);
  spdlog::info("[{}] {} umbrellas, {} DoFs", dir, d.umbrellas.size(), model.num_dofs());
  const simulate::DeploymentReport rep = deploy_with_progress(model, opt, dir);
  return write_deployment(p, dir, model, rep, opt, dir == "preview");
}

}  // namespace umbrella::cli::run
