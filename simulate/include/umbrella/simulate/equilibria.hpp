#pragma once
// Multistability and deployment plans (issue 18; paper §6.3's open problem). The same heights
// may have several stable equilibria; which one a builder gets depends on the procedure.
//  - equilibrium_census: deploys a design from rest by several procedures, adds a given state
//    (e.g. the optimiser's equilibrium, released) and clusters the final states into distinct
//    equilibria (joint RMS distance after rigid alignment), each with its energy, deviation,
//    lowest stiffness eigenvalue and the procedures that reach it.
//  - plan_deployment: the simplest procedure that reaches a target equilibrium from rest; when
//    no insertion order does, temporary supports hold a few joints at their target positions
//    while the spacers go in, and are removed at the end.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "umbrella/simulate/procedure.hpp"

namespace umbrella::simulate {

struct FoundEquilibrium {
  ModelState state;                     ///< placed on the target
  std::vector<std::string> procedures;  ///< every procedure (or "given state") that ends here
  Deviation deviation;
  double elastic_energy_nmm = 0;
  /// Lowest non-rigid eigenvalue of H v = λ M v (no attraction): > 0 at a stable equilibrium.
  double lowest_eigenvalue = 0;
  bool stable = false;
  double distance_to_given = -1;  ///< shape_distance to the given state (-1: none given)
  /// The index of an equilibrium found earlier whose mirror image this one is (-1: none): the
  /// flat structure buckled to the other side (the dome as a bowl), which a builder avoids by
  /// bowing it the target's way first, or undoes by pushing it through.
  int mirror_of = -1;
};

struct EquilibriumCensus {
  std::vector<FoundEquilibrium> equilibria;  ///< by ascending max deviation
  std::vector<ProcedureOutcome> outcomes;    ///< every procedure tried, in order
  /// Two or more stable equilibria that are not mirror images of one another: shapes a builder
  /// may end in depending on the procedure. (A mirror pair is the buckling side, not a shape.)
  bool multistable = false;
  int target = -1;  ///< the equilibrium closest to the target surface (index in equilibria)
  double same_tolerance = 0;
};

struct CensusOptions {
  /// Two states are the same equilibrium when their shape_distance is below this.
  double same_tolerance = 2e-3;
  /// An equilibrium is the mirror image of another when its reflected midsurface lies within
  /// this of the other's. Looser than same_tolerance: the reflection swaps the top and bottom
  /// layers, which are alike but not equal (the reference dome's pair: 0.24 %, energies equal
  /// to 1e-4; the optimised saddle's two shapes lie 10 % apart).
  double mirror_tolerance = 1e-2;
  int stages = 4;
  bool stiffness = true;  ///< compute each equilibrium's lowest eigenvalue (a stiffness solve each)
  void validate() const;  ///< throws InvalidInput naming the field
};

/// `given`: a state of `design` that is an equilibrium of `scene` (e.g. `deploy`'s output or the
/// optimiser's released equilibrium), counted as procedure "given state". Procedures that do
/// not converge are listed in `outcomes` but found no equilibrium.
EquilibriumCensus equilibrium_census(const core::Design& design, const DeploymentOptions& scene,
                                     const std::optional<ModelState>& given,
                                     const CensusOptions& options = {});

struct PlannedSupport {
  int joint = -1;
  Vec3 position_mm;           ///< where the post holds the joint, in the target's frame
  double post_height_mm = 0;  ///< above the lowest point of the target equilibrium (the floor)
};

struct DeploymentPlan {
  bool reaches_target = false;
  DeploymentProcedure procedure;         ///< the plan (or the best attempt)
  ProcedureOutcome outcome;              ///< its simulation from rest
  std::vector<PlannedSupport> supports;  ///< temporary supports the plan needs (may be empty)
  double distance_to_target = 0;         ///< shape_distance of the plan's final state to the target
  Deviation target_deviation;            ///< of the target state itself
  std::vector<ProcedureOutcome> tried;   ///< every attempt, in order, with its distance below
  std::vector<double> tried_distance;
  /// Lowest non-rigid eigenvalue of each attempt's final state, computed (when the target is not
  /// reached) for the closest attempts until a stable one is found; NaN where not computed. The
  /// plan is then the closest *stable* attempt.
  std::vector<double> tried_lowest_eigenvalue;
  double same_tolerance = 0;
};

struct PlanOptions {
  double same_tolerance = 2e-3;  ///< reached when shape_distance to the target is below this
  int stages = 4;
  /// Try the insertion orders (staged, centre out, boundary in) after "all at once"; without,
  /// the plan goes from all at once straight to supports.
  bool try_orders = true;
  /// Numbers of supports tried, in order, when no insertion order reaches the target.
  std::vector<int> support_counts{3, 6, 12, 24};
  void validate() const;  ///< throws InvalidInput naming the field
};

/// A procedure a person can follow from the flat rest state to `target` (a state of `design`
/// that is an equilibrium of `scene`). Never falls back silently: reaches_target says whether
/// it does, and the plan is then the closest attempt.
DeploymentPlan plan_deployment(const core::Design& design, const DeploymentOptions& scene,
                               const ModelState& target, const PlanOptions& options = {});

/// The attempt of `plan` a builder can keep: the closest one (tried_distance) whose final state is
/// stable, its lowest eigenvalue computed where plan.tried_lowest_eigenvalue does not hold it yet
/// (and recorded there); the closest converged attempt when none is stable; -1 when none
/// converged. plan_deployment takes it when no attempt reaches the target.
int closest_stable_attempt(const core::Design& design, const DeploymentOptions& scene, DeploymentPlan& plan);

/// The census as `analyze --equilibria` and `run` write it: {"multistable", "target",
/// "same_tolerance", "equilibria": [{procedures, deviation, elastic_energy_nmm,
/// lowest_eigenvalue, stable, distance_to_given}], "procedures": [{name, converged, reason,
/// newton_iterations, wall_time_s, deviation, equilibrium (index or null)}], "note"}.
nlohmann::json census_to_json(const EquilibriumCensus& c);
/// The plan as `plan` writes it (plan.json): the procedure's steps with each one's deviation and
/// energy, the supports (mm), the final deviation and every attempt.
nlohmann::json plan_to_json(const DeploymentPlan& p);

/// One simulated procedure: {name, converged, reason, newton_iterations, wall_time_s, deviation,
/// elastic_energy_nmm, steps: [{label, converged, reason, newton_iterations, deviation,
/// elastic_energy_nmm}]}.
nlohmann::json procedure_outcome_to_json(const ProcedureOutcome& r);

/// The procedure a plan document (plan_to_json's output, e.g. plan/plan.json) describes: its
/// steps (umbrellas with their fractions, supports at their simulated positions), the initial
/// bow. What `run`'s validation follows to deploy by the plan. Throws InvalidInput naming the
/// field when the document is not a plan or a field is missing or out of range.
DeploymentProcedure procedure_from_plan_json(const nlohmann::json& plan);

}  // namespace umbrella::simulate
