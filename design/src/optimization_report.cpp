// After the optimisation: the release validation, the optimised design, plate-force summaries and
// the JSON report.
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

simulate::DeploymentReport release_validation(const HeightOptimizer& opt,
                                              const simulate::DeploymentOptions& deployment,
                                              simulate::Model* released) {
  simulate::Model m = opt.model();  // optimised rest lengths, at the optimised equilibrium
  simulate::DeploymentOptions o = deployment;
  o.mode = simulate::DeploymentMode::Direct;
  o.weights = {1.0};
  o.attraction = opt.simulation_attraction();
  o.attraction_rest_share = opt.options().simulation_rest_share;
  o.from_current_state = true;
  o.final_check = true;
  const simulate::DeploymentReport r = simulate::deploy(m, o);
  if (released) *released = std::move(m);
  return r;
}

simulate::Model released_on_optimised_design(const simulate::Model& released, const core::Design& optimised,
                                             const simulate::DeploymentOptions& deployment) {
  simulate::Model record(optimised, released.options());
  record.set_state_from(released.state(), released.length_scale());
  simulate::DeploymentOptions settle = deployment;
  settle.from_current_state = true;
  settle.weights = {1.0};
  settle.attraction = 0;
  const simulate::DeploymentReport r = simulate::deploy(record, settle);
  if (!r.converged)
    throw SolverError("the released optimised state does not settle on the optimised design: " + r.reason);
  return record;
}

core::Design design_with_heights(const core::Design& d, const std::vector<double>& top_mm,
                                 const std::vector<double>& bottom_mm) {
  core::Design out = d;
  core::set_heights(out, top_mm, bottom_mm);
  out.source.kind = "optimize";
  core::validate(out);
  return out;
}

PlateSummary summarize_plate_forces(const std::vector<simulate::PlateForce>& f) {
  PlateSummary s;
  s.min_compressive_force = f.empty() ? 0.0 : std::numeric_limits<double>::infinity();
  for (const auto& p : f) {
    if (p.separation_n > 0) ++s.tensile_count;
    s.min_compressive_force = std::min(s.min_compressive_force, p.compressive_n);
  }
  return s;
}

const StageSummary* OptimizationReport::stage(const std::string& name) const {
  for (const auto& s : stages)
    if (s.name == name) return &s;
  return nullptr;
}

nlohmann::json deviation_to_json(const simulate::Deviation& d) {
  return {{"max_rel", d.max_rel}, {"mean_rel", d.mean_rel}, {"bbox_diagonal_mm", d.bbox_diagonal_mm}};
}

namespace {
nlohmann::json terms_to_json(const ObjectiveTerms& t) {
  return {{"total", t.total},
          {"energy", t.energy},
          {"fit", t.fit},
          {"force", t.force},
          {"tensile_plates", t.tensile_plates},
          {"elastic_energy_model_units", t.elastic_energy}};
}
}  // namespace

nlohmann::json optimization_report_to_json(const OptimizationReport& r) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& it : r.history)
    h.push_back({{"iteration", it.iteration},
                 {"evaluation", it.evaluations},
                 {"terms", terms_to_json(it.terms)},
                 {"gradient_norm", it.gradient_norm},
                 // null where the evaluation computed no gradient (SLSQP's line search)
                 {"projected_gradient_norm", std::isfinite(it.projected_gradient_norm)
                                                 ? nlohmann::json(it.projected_gradient_norm)
                                                 : nlohmann::json(nullptr)},
                 {"deviation_max_rel", it.deviation_max_rel}});
  nlohmann::json out = {{"status", r.status},
                        {"stop_reason", r.stop_reason},
                        {"success", r.success},
                        {"iterations", r.iterations},
                        {"evaluations", r.evaluations},
                        {"rejected_evaluations", r.rejected_evaluations},
                        {"failed_equilibria", r.failed_equilibria},
                        {"step_limit_rejections", r.step_limit_rejections},
                        {"restarts", r.restarts},
                        {"hessian_vector_products", r.hessian_vector_products},
                        {"rejection_reasons", r.rejection_reasons},
                        {"newton_iterations", r.newton_iterations},
                        {"optimization_time_s", r.wall_time_s},
                        {"objective_before", terms_to_json(r.before)},
                        {"objective_after", terms_to_json(r.after)},
                        {"gradient_norm_before", r.gradient_norm_before},
                        {"gradient_norm_after", r.gradient_norm_after},
                        {"deviation_after", deviation_to_json(r.deviation_after)},
                        {"top_heights_mm", r.top_mm},
                        {"bottom_heights_mm", r.bottom_mm},
                        {"history", h}};
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.stages)
    stages.push_back({{"name", s.name},
                      {"status", s.status},
                      {"stop_reason", s.stop_reason},
                      {"attraction", s.attraction},
                      {"equilibrium_tolerance", s.equilibrium_tolerance},
                      {"edges_per_segment", s.edges_per_segment},
                      {"from_iteration", s.first_iteration},
                      {"objective_start", terms_to_json(s.start)},
                      {"deviation_max_rel_start", s.start_deviation_max_rel},
                      {"iterations", s.iterations},
                      {"newton_iterations", s.newton_iterations},
                      {"equilibrium_solves", s.equilibrium_solves},
                      {"time_s", s.time_s},
                      {"best_objective", s.best_total},
                      {"deviation_max_rel", s.deviation_max_rel}});
  out["stages"] = stages;
  out["setup_time_s"] = r.setup_time_s;
  return out;
}

}  // namespace umbrella::design
