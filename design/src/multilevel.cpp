// run_multilevel_optimization (optimization.hpp): the lead-in of a height optimisation on a cheaper
// rod model, the final stage on the full one (issue 22's multi-fidelity, "fewer rod edges per
// segment, then the full model").
#include <spdlog/spdlog.h>

#include <chrono>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {
namespace {

// Appends the final stage's report to the lead-in's: iteration numbers continue, costs add up,
// the start is the lead-in's and the result the final stage's.
void append_final_stage(OptimizationReport& all, const OptimizationReport& last) {
  const int offset = all.iterations;
  for (std::size_t k = 1; k < last.history.size(); ++k) {  // [0] is the lead-in's result again
    IterationRecord r = last.history[k];
    r.iteration += offset;
    all.history.push_back(r);
  }
  all.stages.insert(all.stages.end(), last.stages.begin(), last.stages.end());
  all.iterations += last.iterations;
  all.evaluations += last.evaluations;
  all.newton_iterations += last.newton_iterations;
  all.rejected_evaluations += last.rejected_evaluations;
  all.rejection_reasons.insert(all.rejection_reasons.end(), last.rejection_reasons.begin(),
                               last.rejection_reasons.end());
  all.restarts += last.restarts;
  all.hessian_vector_products += last.hessian_vector_products;
  if (last.fit_power_stage_iteration >= 0) {
    all.fit_power_stage_start = last.fit_power_stage_start;
    all.fit_power_stage_start_deviation = last.fit_power_stage_start_deviation;
    all.fit_power_stage_iteration = last.fit_power_stage_iteration + offset;
  }
  // A polish ends at its cap by design: the run's status stays the lead-in's.
  const bool polish_at_its_cap =
      last.stages.size() == 1 && last.stages[0].name == "polish" && last.status == "MAX_ITERATIONS";
  if (!polish_at_its_cap) {
    all.status = last.status;
    all.success = last.success;
  }
  all.stop_reason +=
      "; then on the full model: " + (polish_at_its_cap ? last.stages[0].stop_reason : last.stop_reason);
  all.after = last.after;
  all.gradient_norm_after = last.gradient_norm_after;
  all.deviation_after = last.deviation_after;
  all.top_mm = last.top_mm;
  all.bottom_mm = last.bottom_mm;
}

}  // namespace

OptimizationReport run_multilevel_optimization(const simulate::Model& deployed,
                                               const OptimizationOptions& options,
                                               int cheap_edges_per_segment,
                                               std::unique_ptr<HeightOptimizer>* final_optimizer) {
  options.validate();
  UMBRELLA_REQUIRE(options.fit_power != 2.0 || options.coarse_tolerance > 0,
                   "optimize: a cheaper rod model needs a final stage on the full one: --fit-power or "
                   "--coarse-tolerance");
  UMBRELLA_REQUIRE(options.stages == OptimizationStages::All,
                   "optimize: the multilevel optimisation chooses its stages itself");
  const int full_edges = deployed.options().edges_per_segment;
  UMBRELLA_REQUIRE(
      cheap_edges_per_segment >= 5 && cheap_edges_per_segment < full_edges,
      "optimize: the cheaper rod model needs 5 or more edges per segment and fewer than the full "
      "model's ",
      full_edges, ", got ", cheap_edges_per_segment);
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  simulate::ModelOptions cheap_options = deployed.options();
  cheap_options.edges_per_segment = cheap_edges_per_segment;
  simulate::Model cheap(deployed.design(), cheap_options);
  cheap.set_state_from_model(deployed);
  OptimizationOptions lead_in = options;
  lead_in.stages = OptimizationStages::LeadIn;
  HeightOptimizer cheap_optimizer(cheap, lead_in);
  OptimizationReport all = run_height_optimization(cheap_optimizer, lead_in);
  spdlog::info(
      "optimize: lead-in on {} edges per segment: {} iterations, deviation max {:.4f} %; the final "
      "stage on {}",
      cheap_edges_per_segment, all.iterations, 100 * all.deviation_after.max_rel, full_edges);

  simulate::Model full(design_with_heights(deployed.design(), all.top_mm, all.bottom_mm), deployed.options());
  full.set_state_from_model(cheap_optimizer.model());
  OptimizationOptions last = options;
  last.stages = OptimizationStages::Final;
  // The final stage continues in the lead-in's last scene (the attraction schedule's last weight),
  // not at the first one's: measured on the reference saddle with --attraction-schedule 1e-5,1e-7,
  // a polish back at 1e-3 optimised another equilibrium than the lead-in's.
  last.simulation_attraction = cheap_optimizer.simulation_attraction();
  last.attraction_schedule.clear();
  std::unique_ptr<HeightOptimizer> full_optimizer;
  try {
    full_optimizer = std::make_unique<HeightOptimizer>(full, last);
    append_final_stage(all, run_height_optimization(*full_optimizer, last));
  } catch (const SolverError& e) {
    // Say which level failed: e.g. the reference saddle's full model at attraction 1e-7, where the
    // rigid motions held only by that attraction read as a mechanism.
    throw SolverError(str_cat("optimize: the final stage on the full model (", full_edges,
                              " edges per segment, attraction ", last.simulation_attraction,
                              ", after the lead-in on ", cheap_edges_per_segment, "): ", e.what()));
  }
  all.wall_time_s = seconds();
  if (final_optimizer) *final_optimizer = std::move(full_optimizer);
  return all;
}

}  // namespace umbrella::design
