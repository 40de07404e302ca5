#pragma once
// Deployment procedures: what a person in the workshop does to a flat-assembled umbrella mesh,
// step by step, simulated from its rest state (issue 18; paper §6.3: "applying different
// actuation sequences might lead to different deployed shapes").
//
// A step pulls a set of umbrellas' plates towards their spacers (all the way or part of it),
// possibly with temporary supports holding a few joints, and solves for the equilibrium with
// nothing else acting: no target attraction (a builder has none), the central joint pinned
// unless three or more supports hold the structure. Only the simulation's own default
// ("guided": attraction on, then released) uses the attraction, and it is labelled as such.
#include <string>
#include <vector>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

struct DeploymentStep {
  std::string label;
  /// Umbrellas with their spacer (actuator) in this step, each with the fraction of the way from
  /// its rest separation to the target one (1: the spacer in). Empty: every umbrella of the
  /// scene, fully. Umbrellas not listed are free (no spacer yet).
  std::vector<std::pair<int, double>> umbrellas;
  std::vector<SupportPoint> supports;  ///< positions in mm
  /// The simulation's default deployment instead (attraction of the scene during the step,
  /// then released): not something a builder can do.
  bool guided = false;
};

/// The builder's first gesture: the flat assembly bowed slightly by hand before the spacers go in,
/// z += a_xx x² + a_xy x y + a_yy y² about `centre` (rest-state coordinates, mm). Pulled flat,
/// the structure buckles to one side or to its mirror image (the dome as a bowl: the same energy,
/// 32 % from the target); the bow says which.
struct InitialBow {
  Vec3 centre = Vec3::Zero();
  double a_xx = 0, a_xy = 0, a_yy = 0;  ///< 1/mm
  double amplitude_mm = 0;              ///< the largest |z| change at a joint
  bool any() const { return a_xx != 0 || a_xy != 0 || a_yy != 0; }
};

struct DeploymentProcedure {
  std::string name;         ///< short, e.g. "centre out"
  std::string description;  ///< one sentence for the report
  std::vector<DeploymentStep> steps;
  InitialBow bow;  ///< applied to the rest state before the first step (none by default)
};

/// The bow towards `reference` (a deployed state of the same design): the quadratic part of its
/// joints' heights over the rest state (after rigid alignment), scaled to `amplitude` (a fraction
/// of the target diagonal; 2 % by default: 18 mm on the 0.9 m dome, what a hand does to the flat
/// assembly). Measured: 0.5 % left the bundled force-optimised dome buckling to its mirror image
/// whatever the order; 2 % brings it and the reference dome to the target with every spacer at
/// once, and does not change the optimised reference saddle's outcome (another shape; supports).
InitialBow bow_towards(const Model& reference, double amplitude = 2e-2);

struct StepOutcome {
  std::string label;
  bool converged = false;
  std::string reason;
  int newton_iterations = 0;
  Deviation deviation;  ///< of the step's state placed on the target (shape only)
  double elastic_energy_nmm = 0;
  ModelState state;  ///< the step's end state, placed on the target (for pictures of the steps)
};

struct ProcedureOutcome {
  std::string procedure;
  bool converged = false;
  std::string reason;  ///< "converged" or the failing step and why
  std::vector<StepOutcome> steps;
  ModelState state;     ///< the final state, placed on the target
  ModelState start;     ///< the flat assembly as the first step starts from it (bowed, if it is)
  Deviation deviation;  ///< of the final state
  double elastic_energy_nmm = 0;
  int newton_iterations = 0;
  double wall_time_s = 0;
};

/// Simulates `p` from the rest state of `design` under `scene` (its spacing factor, gravity,
/// barrier, solver settings; its attraction only in guided steps). The last step should leave
/// every umbrella of the scene fully actuated and no support: the final state is then the
/// structure's own equilibrium, placed on the target by the rigid motion a vanishing
/// attraction would choose (shape unchanged).
ProcedureOutcome simulate_procedure(const core::Design& design, const DeploymentOptions& scene,
                                    const DeploymentProcedure& p);

/// The umbrellas the scene actuates (all of them when the scene names none).
std::vector<int> scene_umbrellas(const core::Design& design, const DeploymentOptions& scene);

/// The procedures every analysis tries, cheapest for a builder first: all at once; in `stages`
/// equal increments; centre out and boundary in (three groups by distance from the centre);
/// and the simulation's guided default.
std::vector<DeploymentProcedure> standard_procedures(const core::Design& design,
                                                     const DeploymentOptions& scene, int stages = 4);

/// Moves the model rigidly to where a vanishing attraction to its target would put it (the
/// final check's placement, method-notes §3.6).
void place_on_target(Model& m, const DeploymentOptions& scene);

/// The rigid motion (R, t) with R a_i + t closest to b_i in the least-squares sense (Kabsch; a
/// rotation, never a mirror image).
std::pair<Eigen::Matrix3d, Vec3> rigid_alignment(const std::vector<Vec3>& a, const std::vector<Vec3>& b);
/// RMS distance of two sets of joint positions (any unit) after the best rigid alignment, divided
/// by `diagonal`: the measure of "the same equilibrium" (issue 17's 0.5 % RMS of the joints).
double shape_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double diagonal);

}  // namespace umbrella::simulate
