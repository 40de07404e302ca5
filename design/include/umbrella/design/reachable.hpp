#pragma once
// Optimising the reachable state (issue 18, item 3). The height optimiser tracks one equilibrium
// x(p) by warm-started Newton solves; on a multistable design (the optimised reference saddle) a
// builder who deploys the flat assembly from rest may end in another one. Here the optimisation
// goes in rounds: after each round the optimised design is planned from rest (plan_deployment,
// by default without supports: the builder should not need posts), and when the plan ends in
// another equilibrium than the tracked one, the optimiser's tracked equilibrium is replaced by
// the state the builder actually gets and the next round improves that one. It stops when the
// state reached from rest is the tracked one and the optimiser has converged, or at the round cap.
// The result is the round whose design lands closest to the target from rest, with the state it
// lands in as the optimiser's equilibrium.
#include <Eigen/Core>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umbrella/design/optimization.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::design {

struct ReachableOptions {
  int every = 20;       ///< accepted optimiser iterations per round
  int max_rounds = 10;  ///< optimisation rounds after the first plan
  /// A round's design counts as a result only when the state it reaches from rest is stable with
  /// a margin: its lowest stiffness eigenvalue at least this fraction of round 0's. Measured on
  /// the reference saddle: the rounds bring the state reached from rest from 4.71 % to 2.05 %, and
  /// its lowest eigenvalue from 8.3e-3 to 1.4e-4, a structure nearly a mechanism (the released
  /// tracked state next to it is already unstable). 0: any stable state counts.
  double min_stiffness_ratio = 0.1;
  /// The rounds' optimiser. Newton-CG by default: on the optimised reference saddle at attraction
  /// 1e-7 most L-BFGS trials lie where the equilibrium solve fails (a line search's first trial
  /// is ~10× too long there), 6 accepted iterations in 61 evaluations and 25 s; the trust region
  /// keeps its radius across iterations: 10 in 17 evaluations and 6 s (measured, issue 18).
  OptimizationAlgorithm algorithm = OptimizationAlgorithm::NewtonCg;
  /// The plan of each round; by default insertion orders are tried but no temporary supports.
  simulate::PlanOptions plan = without_supports();
  void validate() const;  ///< throws InvalidInput naming the field
  static simulate::PlanOptions without_supports();
};

struct ReachableRound {
  int round = 0;       ///< 0: the design handed over (the plain optimisation's result)
  int iterations = 0;  ///< accepted optimiser iterations of this round (round 0: of the plain optimisation)
  std::string optimiser_status;
  std::vector<double> top_mm, bottom_mm;  ///< this round's heights
  simulate::Deviation tracked;            ///< the optimiser's equilibrium, released (the plan's target)
  simulate::Deviation reachable;          ///< where the plan from rest ends
  std::string procedure;                  ///< the procedure that reaches it (no supports unless allowed)
  /// The plan's closest attempt; `procedure` differs when that one ended in an unstable state.
  std::string plan_procedure;
  bool stable = false;  ///< the reachable state is a stable equilibrium (lowest eigenvalue > 0)
  double reachable_eigenvalue = std::numeric_limits<double>::quiet_NaN();
  /// Stable, with a lowest eigenvalue >= min_stiffness_ratio × round 0's.
  bool stiff_enough = false;
  int supports = 0;     ///< temporary supports of the plan
  double distance = 0;  ///< shape_distance reachable ↔ tracked (fraction of the diagonal)
  /// shape_distance between the optimiser's equilibrium as it tracks it (attraction on) and
  /// released: large when the attraction holds a shape the structure does not keep on its own.
  double release_distance = 0;
  /// The design is done: the state reached from rest is the tracked one, released, and the
  /// release does not move it (distance and release_distance < plan.same_tolerance).
  bool same = false;
  /// The tracked equilibrium was replaced by the reachable one after this round; the re-solve in
  /// the optimisation scene moved it by restart_distance (-1: no restart).
  bool restarted = false;
  double restart_distance = -1;
  double optimise_s = 0, plan_s = 0, wall_time_s = 0;
  /// One deployment from rest of this round's design ("all at once", the plan's first attempt).
  double deployment_s = 0;
  simulate::ModelState reachable_state;  ///< of Model(design_with_heights(...), scene.model), on the target
  simulate::ModelState tracked_state;    ///< the optimiser's, before any restart (its model's units)
  Eigen::VectorXd parameters;            ///< the optimiser's heights (model units)
};

struct ReachableReport {
  ReachableOptions options;
  std::vector<ReachableRound> rounds;
  /// The round whose design is the result: the smallest max deviation of a state reached from rest
  /// that is stiff_enough (then: stable; else the last round).
  int selected = -1;
  bool converged = false;  ///< the last plan reached the tracked state and the optimiser had converged
  std::string stop_reason;
  core::Design design;              ///< the selected round's design
  double reference_eigenvalue = 0;  ///< round 0's lowest eigenvalue (0 when it was not stable)
  double wall_time_s = 0;
  /// The cost unit: the mean wall time of one deployment from rest of the rounds' designs.
  double deployment_s = 0;
};

/// Rounds of `options.max_iterations = every` accepted iterations at the optimizer's current
/// attraction (the attraction schedule is not repeated), each followed by a plan from rest, from
/// the optimizer's accepted equilibrium (e.g. after run_height_optimization, whose status is
/// `status`). `scene` is the deployment scene of the plans and releases. The optimizer is left at
/// the selected round's heights and the state its plan reaches from rest (re-solved in the
/// optimisation scene), so that releasing it gives the state a builder gets.
ReachableReport optimize_reachable(HeightOptimizer& opt, const OptimizationOptions& options,
                                   const simulate::DeploymentOptions& scene, const ReachableOptions& ro,
                                   const std::string& status, int iterations = 0, double optimise_s = 0);

/// {"rounds": [...], "selected_round", "converged", "stop_reason", "reachable": {deviation,
/// procedure, supports}, "cost": {...}} in mm and seconds; `plain_optimisation_s` is the wall time of
/// the optimisation before the rounds (the cost is stated against it and against one deployment).
nlohmann::json reachable_report_to_json(const ReachableReport& r, double plain_optimisation_s);

}  // namespace umbrella::design
