// run_multilevel_optimization (optimization.hpp): the lead-in of a height optimisation on a cheaper
// rod model, the final stage on the full one (issue 22's multi-fidelity, "fewer rod edges per
// segment, then the full model").
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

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
  for (StageSummary s : last.stages) {
    s.first_iteration += offset;
    all.stages.push_back(s);
  }
  all.iterations += last.iterations;
  all.evaluations += last.evaluations;
  all.newton_iterations += last.newton_iterations;
  all.rejected_evaluations += last.rejected_evaluations;
  all.failed_equilibria += last.failed_equilibria;
  all.step_limit_rejections += last.step_limit_rejections;
  all.rejection_reasons.insert(all.rejection_reasons.end(), last.rejection_reasons.begin(),
                               last.rejection_reasons.end());
  all.restarts += last.restarts;
  all.hessian_vector_products += last.hessian_vector_products;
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
                                               std::unique_ptr<HeightOptimizer>* final_optimizer) {
  options.validate();
  const int cheap_edges_per_segment = options.lead_in_subdivisions;
  const int full_edges = deployed.options().edges_per_segment;
  UMBRELLA_REQUIRE(
      cheap_edges_per_segment >= 5 && cheap_edges_per_segment < full_edges,
      "optimize: the cheaper rod model of the lead-in needs 5 or more edges per segment and fewer "
      "than the full model's ",
      full_edges, ", got ", cheap_edges_per_segment);
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const auto t_setup = Clock::now();

  simulate::ModelOptions cheap_options = deployed.options();
  cheap_options.edges_per_segment = cheap_edges_per_segment;
  simulate::Model cheap(deployed.design(), cheap_options);
  cheap.set_state_from_model(deployed);
  OptimizationOptions lead_in = options;
  lead_in.lead_in_subdivisions = 0;  // each level is a plain optimisation
  lead_in.stages = OptimizationStages::LeadIn;
  HeightOptimizer cheap_optimizer(cheap, lead_in);
  const double setup_s = seconds_since(t_setup);
  const auto t0 = Clock::now();
  OptimizationReport all = run_height_optimization(cheap_optimizer, lead_in);
  spdlog::info(
      "optimize: lead-in on {} edges per segment: {} iterations, deviation max {:.4f} %; the final "
      "stage on {}",
      cheap_edges_per_segment, all.iterations, 100 * all.deviation_after.max_rel, full_edges);

  simulate::Model full(design_with_heights(deployed.design(), all.top_mm, all.bottom_mm), deployed.options());
  full.set_state_from_model(cheap_optimizer.model());
  OptimizationOptions last = options;
  last.lead_in_subdivisions = 0;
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
  all.setup_time_s = setup_s;
  all.wall_time_s = seconds_since(t0);
  if (final_optimizer) *final_optimizer = std::move(full_optimizer);
  return all;
}

OptimizationReport optimize_heights(const simulate::Model& deployed, const OptimizationOptions& options,
                                    std::unique_ptr<HeightOptimizer>* optimizer) {
  options.validate();
  if (options.lead_in_subdivisions > 0) {
    spdlog::info("optimize: the heights ({}): the lead-in on {} edges per segment, the last stage on {}",
                 to_string(options.algorithm), options.lead_in_subdivisions,
                 deployed.options().edges_per_segment);
    return run_multilevel_optimization(deployed, options, optimizer);
  }
  const auto t_setup = std::chrono::steady_clock::now();
  auto owned = std::make_unique<HeightOptimizer>(deployed, options);
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_setup).count();
  spdlog::info("optimize: {} heights ({}, β = {:g}, γ = {:g}, ι = {:g}, force threshold {:.3g} N)",
               owned->num_variables(), to_string(options.algorithm), options.fit_weight,
               options.energy_weight, options.force_weight,
               owned->force_threshold() * std::pow(deployed.length_scale(), 2));
  OptimizationReport rep = run_height_optimization(*owned, options);
  rep.setup_time_s = setup_s;
  if (optimizer) *optimizer = std::move(owned);
  return rep;
}

}  // namespace umbrella::design
