// Optimising the state a builder reaches from rest (reachable.hpp; issue 18, item 3).
#include "umbrella/design/reachable.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <tuple>

#include "umbrella/core/error.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::design {

using Eigen::VectorXd;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The optimiser's own budget rule ended the round (not its convergence): more rounds may help.
bool stopped_by_cap(const std::string& status) {
  return status == "MAX_ITERATIONS" || status == "MAXEVAL_REACHED";
}

// The number of posts of a plan attempt, from its name ("3 supports"; 0 for an insertion order).
int supports_of(const std::string& procedure) {
  int n = 0;
  return std::sscanf(procedure.c_str(), "%d supports", &n) == 1 ? n : 0;
}

// Releases the optimiser's equilibrium and plans the design from rest towards it: the round's
// tracked and reachable states. The reachable state is the plan's closest attempt when it is a
// stable equilibrium; a builder cannot keep an unstable one (measured on the saddle: centre out
// once ended 1.1 % of the diagonal from the tracked state at a point where H is indefinite), so
// the next closest stable attempt is taken instead.
void plan_round(const HeightOptimizer& opt, const simulate::DeploymentOptions& scene,
                const ReachableOptions& ro, ReachableRound& r) {
  const auto t0 = std::chrono::steady_clock::now();
  const core::Design& input = opt.model().design();
  r.parameters = opt.parameters();
  std::tie(r.top_mm, r.bottom_mm) = opt.heights_mm(r.parameters);
  const core::Design d = design_with_heights(input, r.top_mm, r.bottom_mm);
  r.tracked_state = opt.model().state();
  simulate::Model released = opt.model();
  const simulate::DeploymentReport rel = release_validation(opt, scene, &released);
  if (!rel.converged)
    throw SolverError(
        str_cat("reachable round ", r.round, ": releasing the tracked equilibrium failed: ", rel.reason));
  r.tracked = rel.deviation;
  // Measured on the saddle target's 42-umbrella design: tracked at attraction 0.1 at 0.69 %, it
  // springs to 13 % when released; the plan then "reaches" the released state, which the optimiser
  // never optimised.
  r.release_distance = simulate::shape_distance(simulate::joint_positions_mm(opt.model()),
                                                simulate::joint_positions_mm(released),
                                                simulate::TargetSurface(input.target).bbox_diagonal());
  const simulate::Model target = released_on_optimised_design(released, d, scene);
  simulate::DeploymentPlan plan = simulate::plan_deployment(d, scene, target.state(), ro.plan);
  if (!plan.outcome.converged)
    throw SolverError(str_cat("reachable round ", r.round, ": no deployment from rest converged (",
                              plan.outcome.reason, ")"));
  r.plan_procedure = plan.procedure.name;
  // The plan's outcome converged, so some attempt did: chosen >= 0.
  const int chosen = simulate::closest_stable_attempt(d, scene, plan);
  r.reachable_eigenvalue = plan.tried_lowest_eigenvalue[chosen];
  r.stable = std::isfinite(r.reachable_eigenvalue) && r.reachable_eigenvalue > 0;
  const simulate::ProcedureOutcome& reached = plan.tried[chosen];
  r.reachable = reached.deviation;
  r.reachable_state = reached.state;
  r.procedure = reached.procedure;
  r.supports = supports_of(reached.procedure);
  r.distance = plan.tried_distance[chosen];
  r.same = r.distance < ro.plan.same_tolerance && r.release_distance < ro.plan.same_tolerance;
  r.deployment_s = plan.tried.front().wall_time_s;
  r.plan_s = seconds_since(t0);
}

// Makes the round's reachable state the optimiser's tracked equilibrium at the round's heights
// (converted to the optimiser's length unit, which is the input design's) and returns how far the
// re-solve in the optimisation scene moved it: a strong attraction may pull it back to the old
// branch.
double track_reachable(HeightOptimizer& opt, const simulate::DeploymentOptions& scene,
                       const ReachableRound& r) {
  const core::Design d = design_with_heights(opt.model().design(), r.top_mm, r.bottom_mm);
  simulate::Model placed(d, scene.model);
  placed.set_state(r.reachable_state);
  simulate::Model converted = opt.model();
  converted.set_state_from(r.reachable_state, placed.length_scale());
  opt.set_tracked_state(r.parameters, converted.state());
  return simulate::shape_distance(simulate::joint_positions_mm(opt.model()),
                                  simulate::joint_positions_mm(placed),
                                  simulate::TargetSurface(d.target).bbox_diagonal());
}

}  // namespace

simulate::PlanOptions ReachableOptions::without_supports() {
  simulate::PlanOptions p;
  p.support_counts.clear();
  return p;
}

void ReachableOptions::validate() const {
  UMBRELLA_REQUIRE(every >= 1 && every <= 100000, "reachable: every ", every, " is not in 1..100000");
  UMBRELLA_REQUIRE(max_rounds >= 1 && max_rounds <= 1000, "reachable: max_rounds ", max_rounds,
                   " is not in 1..1000");
  UMBRELLA_REQUIRE(std::isfinite(min_stiffness_ratio) && min_stiffness_ratio >= 0 && min_stiffness_ratio <= 1,
                   "reachable: min_stiffness_ratio ", min_stiffness_ratio, " is not in [0, 1]");
  plan.validate();
}

ReachableReport optimize_reachable(HeightOptimizer& opt, const OptimizationOptions& options,
                                   const simulate::DeploymentOptions& scene, const ReachableOptions& ro,
                                   const std::string& status, int iterations, double optimise_s) {
  ro.validate();
  const auto t0 = std::chrono::steady_clock::now();
  OptimizationOptions round_options = options;
  round_options.attraction_schedule.clear();  // the rounds stay at the last stage's attraction
  round_options.max_iterations = ro.every;
  round_options.algorithm = ro.algorithm;
  round_options.max_evaluations = 0;  // 5 × every
  ReachableReport rep;
  rep.options = ro;
  std::string last_status = status;
  for (int round = 0;; ++round) {
    const auto round_t0 = std::chrono::steady_clock::now();
    ReachableRound r;
    r.round = round;
    r.iterations = iterations;
    r.optimise_s = optimise_s;
    if (round > 0) {
      const OptimizationReport o = run_height_optimization(opt, round_options, opt.parameters());
      last_status = o.status;
      r.iterations = o.iterations;
      r.optimise_s = o.wall_time_s;
    }
    r.optimiser_status = last_status;
    plan_round(opt, scene, ro, r);
    spdlog::info(
        "reachable: round {} ({} iterations, {}): tracked {:.3f} %, from rest ({}, {} supports) {:.3f} %, "
        "{:.3g} % of the diagonal apart",
        round, r.iterations, last_status, 100 * r.tracked.max_rel, r.procedure, r.supports,
        100 * r.reachable.max_rel, 100 * r.distance);
    const bool done = r.same && !stopped_by_cap(last_status);
    if (done) {
      rep.converged = true;
      rep.stop_reason = "the state reached from rest is the tracked equilibrium and the optimiser converged";
    } else if (round >= ro.max_rounds) {
      rep.stop_reason = str_cat("reached the cap of ", ro.max_rounds, " rounds (max_rounds)");
    } else if (!r.same) {
      try {
        r.restart_distance = track_reachable(opt, scene, r);
        r.restarted = true;
      } catch (const SolverError& e) {
        // The optimiser keeps its old equilibrium (set_tracked_state restores it); the rounds end
        // here with what they found, and the reason (measured on the saddle target's 42-umbrella
        // design at attraction 1e-7: a zero-stiffness mode, the structure not held).
        rep.stop_reason = str_cat("the state reached from rest cannot be tracked: ", e.what());
        r.wall_time_s = seconds_since(round_t0);
        rep.rounds.push_back(std::move(r));
        break;
      }
      spdlog::info(
          "reachable: tracking the state reached from rest ({:.3g} % of the diagonal from it after "
          "the re-solve with attraction {:g})",
          100 * r.restart_distance, opt.simulation_attraction());
      if (r.restart_distance > ro.plan.same_tolerance)
        rep.stop_reason = str_cat(
            "the optimisation scene's attraction (", opt.simulation_attraction(),
            ") pulls the state reached from rest back to another equilibrium; a smaller last attraction "
            "(--attraction-schedule ...,1e-7) keeps it");
    }
    r.wall_time_s = seconds_since(round_t0);
    rep.rounds.push_back(std::move(r));
    if (!rep.stop_reason.empty()) break;
  }
  // The result: the design a builder deploys closest to the target, among the rounds whose state
  // reached from rest is stable with a margin (stiff_enough); then among the stable ones; else the
  // last round. The optimiser is left at the state reached from rest of that design, so that the
  // release, `--released` and a later plan describe what the builder gets.
  const ReachableRound& first = rep.rounds.front();
  rep.reference_eigenvalue = first.stable ? first.reachable_eigenvalue : 0.0;
  for (ReachableRound& k : rep.rounds)
    k.stiff_enough = k.stable && k.reachable_eigenvalue >= ro.min_stiffness_ratio * rep.reference_eigenvalue;
  auto rank = [](const ReachableRound& k) { return k.stiff_enough ? 2 : k.stable ? 1 : 0; };
  rep.selected = static_cast<int>(rep.rounds.size()) - 1;
  double sum = 0;
  for (std::size_t k = 0; k < rep.rounds.size(); ++k) {
    sum += rep.rounds[k].deployment_s;
    const ReachableRound& c = rep.rounds[k];
    const ReachableRound& best = rep.rounds[rep.selected];
    if (rank(c) > rank(best) ||
        (rank(c) == rank(best) && rank(c) > 0 && c.reachable.max_rel < best.reachable.max_rel))
      rep.selected = static_cast<int>(k);
  }
  rep.deployment_s = sum / static_cast<double>(rep.rounds.size());
  const ReachableRound& s = rep.rounds[rep.selected];
  const core::Design& input = opt.model().design();
  rep.design = design_with_heights(input, s.top_mm, s.bottom_mm);
  try {
    track_reachable(opt, scene, s);
  } catch (const SolverError& e) {
    // Not trackable in the optimisation scene (a mode only the reached state's freedom has):
    // the optimiser is left at that round's own equilibrium, whose release the report gives.
    spdlog::warn(
        "reachable: round {}'s state reached from rest cannot be tracked ({}); the optimiser is left "
        "at that round's own equilibrium",
        rep.selected, e.what());
    opt.set_tracked_state(s.parameters, s.tracked_state);
  }
  rep.wall_time_s = seconds_since(t0);
  spdlog::info(
      "reachable: round {} selected: from rest ({}) {:.3f} % (tracked {:.3f} %); {} rounds, {:.1f} s = "
      "{:.1f} "
      "deployments from rest; {}",
      rep.selected, s.procedure, 100 * s.reachable.max_rel, 100 * s.tracked.max_rel, rep.rounds.size(),
      rep.wall_time_s, rep.wall_time_s / rep.deployment_s, rep.stop_reason);
  return rep;
}

nlohmann::json reachable_report_to_json(const ReachableReport& r, double plain_optimisation_s) {
  nlohmann::json rounds = nlohmann::json::array();
  for (const ReachableRound& k : r.rounds)
    rounds.push_back(
        {{"round", k.round},
         {"iterations", k.iterations},
         {"optimiser_status", k.optimiser_status},
         {"tracked", {{"deviation", deviation_to_json(k.tracked)}}},
         {"reachable",
          {{"deviation", deviation_to_json(k.reachable)},
           {"procedure", k.procedure},
           {"supports", k.supports},
           {"stable", k.stable},
           {"stiff_enough", k.stiff_enough},
           {"lowest_eigenvalue", std::isfinite(k.reachable_eigenvalue)
                                     ? nlohmann::json(k.reachable_eigenvalue)
                                     : nlohmann::json()}}},
         {"plan_procedure", k.plan_procedure},
         {"distance", k.distance},
         {"same_equilibrium", k.same},
         {"release_distance", k.release_distance},
         {"restarted", k.restarted},
         {"restart_distance", k.restarted ? nlohmann::json(k.restart_distance) : nlohmann::json()},
         {"optimise_s", k.optimise_s},
         {"plan_s", k.plan_s},
         {"wall_time_s", k.wall_time_s},
         {"deployment_s", k.deployment_s},
         {"cost_deployments", k.wall_time_s / k.deployment_s},
         {"top_mm", k.top_mm},
         {"bottom_mm", k.bottom_mm}});
  const ReachableRound& s = r.rounds.at(r.selected);
  return {
      {"every", r.options.every},
      {"max_rounds", r.options.max_rounds},
      {"algorithm", to_string(r.options.algorithm)},
      {"plan",
       {{"orders", r.options.plan.try_orders},
        {"supports", r.options.plan.support_counts},
        {"same_tolerance", r.options.plan.same_tolerance}}},
      {"min_stiffness_ratio", r.options.min_stiffness_ratio},
      {"reference_eigenvalue", r.reference_eigenvalue},
      {"rounds", rounds},
      {"selected_round", r.selected},
      {"converged", r.converged},
      {"stop_reason", r.stop_reason},
      {"reachable",
       {{"deviation", deviation_to_json(s.reachable)},
        {"procedure", s.procedure},
        {"supports", s.supports},
        {"stable", s.stable},
        {"stiff_enough", s.stiff_enough},
        {"lowest_eigenvalue",
         std::isfinite(s.reachable_eigenvalue) ? nlohmann::json(s.reachable_eigenvalue) : nlohmann::json()},
        {"same_as_tracked", s.same},
        {"tracked_deviation", deviation_to_json(s.tracked)}}},
      {"cost",
       {{"note",
         "the rounds' wall time (plans from rest and optimisation), in seconds and as a multiple of one "
         "deployment from rest of the same design measured in this run (the plans' all-at-once attempts); "
         "plain_optimisation: the optimisation before the rounds"},
        {"wall_time_s", r.wall_time_s},
        {"deployment_s", r.deployment_s},
        {"deployments", r.wall_time_s / r.deployment_s},
        {"plain_optimisation_s", plain_optimisation_s},
        {"plain_optimisation_deployments", plain_optimisation_s / r.deployment_s},
        {"relative_to_plain_optimisation", plain_optimisation_s > 0
                                               ? nlohmann::json(r.wall_time_s / plain_optimisation_s)
                                               : nlohmann::json()}}}};
}

}  // namespace umbrella::design
