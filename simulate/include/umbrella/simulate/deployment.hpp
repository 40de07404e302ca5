#pragma once
// Deployment drivers (paper §4 "Full formulation": modes (i) and (ii); method-notes §2.9) and the
// deviation metric of the paper (Fig. 10): max / mean distance of the midsurface points (every
// X-joint and each umbrella's plate-centre midpoint) to the target, divided by the target's
// bounding-box diagonal (fractions: 0.01346 means 1.346 %).
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "umbrella/simulate/energy.hpp"
#include "umbrella/simulate/newton.hpp"

namespace umbrella::simulate {

enum class DeploymentMode {
  Direct,  ///< mode (ii): full target separation at once, actuator-weight continuation
  Staged   ///< mode (i): N steps interpolating each umbrella's separation from rest to target
};

struct DeploymentOptions {
  DeploymentMode mode = DeploymentMode::Direct;
  /// Actuator weight schedule of the one-shot mode (authors' ablations: logspace(−3, 0, 4)).
  std::vector<double> weights{1e-3, 1e-2, 1e-1, 1.0};
  int staged_steps = 8;
  /// Gradient tolerance of every weight round (or stage) but the last, > 0, or 0 for the final
  /// tolerance everywhere (authors). An intermediate round only hands its state to the next
  /// one, so solving it to 1e-8 buys nothing: the last round decides the accuracy.
  double round_tolerance = 0;
  /// s / t; <= 0 uses the design's target_spacing_factor.
  double spacing_factor = 0;
  /// Per-umbrella s / t overriding spacing_factor for the listed (actuated) umbrellas:
  /// (umbrella index, factor > 0). Each umbrella at most once.
  std::vector<std::pair<int, double>> umbrella_spacing_factors;
  /// ε during deployment and its jp share on the correspondences (authors: 0.1, 0.99999).
  double attraction = 0.1;
  double attraction_rest_share = 0.99999;
  /// Final check (paper §4): re-solve with ε = 0 and the central joint pinned, then place the
  /// equilibrium shape where a vanishing attraction would (the rigid motion minimising the
  /// attraction energy; the authors' "true equilibrium" uses ε = 1e-9 for the same purpose,
  /// which leaves Newton crawling along the nearly free rigid modes).
  bool final_check = true;
  bool place_on_target = true;
  /// The release (the final check, where the structure leaves the attraction's support and
  /// travels along its soft modes to its own equilibrium: 140 mm on the saddle) uses the
  /// curvilinear line search with this shift (NewtonOptions::curvilinear_shift; 0: the straight
  /// line of the authors) ...
  double release_curvilinear_shift = 1e-3;
  /// ... its own iteration budget (0: newton.max_iterations, as every weight round) ...
  int release_max_iterations = 1000;
  /// ... and a tighter tolerance: newton.gradient_tolerance times this factor (<= 1), not below
  /// 1e-10 unless the tolerance itself is. The release
  /// ends on the reported state, and along its softest mode |g| < 1e-8 still leaves the joints
  /// up to 5e-6 of the diagonal apart depending on the path (measured on the dome); one or two
  /// more Newton steps (quadratic convergence) make the state independent of the path.
  double release_tolerance_factor = 0.01;
  bool pin = false;  ///< pin the central joint during deployment as well
  /// Joints pinned (q and ω fixed) during deployment and the final check. When non-empty they
  /// hold the structure in place: the final check pins no central joint and the result is not
  /// moved onto the target (that would move the pins).
  std::vector<int> pinned_joints;
  /// Temporary supports (a deployment plan's posts): joints held near fixed points by stiff
  /// springs (SupportTerm; positions here in mm). Three or more hold the structure in place as
  /// pinned joints do: no central pin, no placement on the target.
  std::vector<SupportPoint> supports;
  /// The springs' k in model units (the actuators' k_h is 1): stiff enough that a held joint
  /// stays within about 1e-3 of the rod length of its post, soft enough for Newton's conditioning.
  double support_stiffness = 10;
  bool barrier = true;  ///< angle-bound barrier (only hinges whose bounds can activate)
  bool gravity = false;
  /// Density of every material for the gravity term, kg/m³ (unset: each material's own).
  std::optional<double> gravity_density;
  Vec3 gravity_direction = -Vec3::UnitZ();  ///< any non-zero vector (normalised)
  double gravity_acceleration = 9.81;       ///< m/s²
  double symmetry_break_angle = 1e-3;       ///< α on every hinge before deploying (method-notes §2.3)
  /// Start from the model's current configuration (e.g. an optimised equilibrium) instead of
  /// the rest state: no symmetry-break angles are set. With weights {1} and a small attraction
  /// this is the authors' validation of an optimised design (method-notes §3.6: release the
  /// attraction from the optimised equilibrium, pinned), which stays in the optimised
  /// equilibrium's basin where a deployment from rest may settle in another one.
  bool from_current_state = false;
  /// Umbrellas driven by actuators (empty = all; partial actuation, paper §6.3).
  std::vector<int> actuated;
  ModelOptions model;
  NewtonOptions newton;
  void validate() const;
};

/// Our faster continuation (`deploy --fast`, scene "solver": {"preset": "fast"}): intermediate
/// rounds to |g| < 1e-3 and a non-monotone line search over 10 iterates, the authors' weight
/// schedule and energy limit otherwise. On the bundled dome and saddle and on generated
/// hemisphere, cap and hills designs it reaches the same equilibrium (joints within 1e-4 mm)
/// in 25–35 % fewer iterations; a strongly path-dependent design (a cap of 0.9 of its sphere)
/// may settle in another equilibrium than with the authors' settings.
void use_fast_continuation(DeploymentOptions& options);

struct Deviation {
  double max_rel = 0, mean_rel = 0;
  double bbox_diagonal_mm = 0;
  std::vector<double> per_point_mm;  ///< distance of each query point to its closest point
};

struct DeploymentReport {
  bool converged = false;
  std::string reason;
  std::vector<NewtonReport> rounds;  ///< one per weight (direct) or stage (staged), then the check
  std::vector<std::string> terms;    ///< enabled energy terms
  std::vector<int> term_counts;      ///< elements of each entry of `terms` (rods, actuators, ...)
  std::vector<int> pinned_joints;    ///< joints pinned during deployment
  std::vector<std::pair<std::string, double>> energies;  ///< per term at the final state
  int dofs = 0, free_dofs = 0;
  int newton_iterations = 0;
  double wall_time_s = 0, assembly_s = 0, factorization_s = 0;
  double gradient_norm = 0;
  Deviation deviation;               ///< of the final state
  Deviation deviation_before_check;  ///< of the state with attraction (before the final check)
};

/// Deviation of the model's current midsurface points from the design's target (mm-based).
Deviation measure_deviation(const Model& m, const TargetSurface& target_mm);

/// Builds the problem a deployment needs and runs it; the model holds the final state.
DeploymentReport deploy(Model& model, const DeploymentOptions& options);

/// Deployed joint positions in mm, in the design's joint order.
std::vector<Vec3> joint_positions_mm(const Model& m);

}  // namespace umbrella::simulate
