#pragma once
// Analyses of a deployed equilibrium (paper §4 "Stiffness analysis", §5.2.3, §6 "Bistability"):
// per-plate forces, lowest stiffness modes and the elastic energy along the deployment path.
#include <string>
#include <vector>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

/// Forces the arms apply to one plate (paper §5.2.3; method-notes §2.10), elastic energy only:
/// f = −∂E/∂q, τ = −∂E/∂ω (at ω = 0). `separation` = n·f with n the plate's outward normal:
/// > 0 means the arms pull the plates apart, which a passive spacer cannot resist.
struct PlateForce {
  int umbrella = -1;
  bool top = true;
  double separation_n = 0;   ///< N (positive: tension on the spacer)
  double compressive_n = 0;  ///< f^c = ∂E/∂q · n = −separation, N
  double tangential_n = 0;   ///< |f − (f·n)n|, N
  double torque_nmm = 0;     ///< |τ|, N·mm
};
std::vector<PlateForce> plate_forces(const Model& m);

/// The six rigid motions of the structure at the model's state as variable vectors (columns:
/// translations along x, y, z, then rotations about the axes through the joints' centroid), to
/// first order: positions move by t + a × (p − c), joint rotations ω by a, each interior edge's
/// material angle θ by a·t_e (its reference director is transported along the turning tangent,
/// which leaves out the spin about the tangent), hinge angles and edge lengths not at all.
/// The model must be at ω = 0, θ = 0 (reset_parametrization).
Eigen::MatrixXd rigid_motion_basis(const Model& m);

struct StiffnessModes {
  std::vector<double> eigenvalues;  ///< generalised eigenvalues of H v = λ M v, ascending
  /// Per mode: the share of its M-norm in the span of the six rigid motions (1: a rigid motion).
  std::vector<double> rigid_share;
  std::vector<bool> rigid;       ///< rigid_share > 1/2
  int rigid_modes = 0;           ///< modes classified as rigid motions
  int nonrigid_modes = 0;        ///< the others
  double lowest_nontrivial = 0;  ///< the smallest non-rigid eigenvalue: the reported stiffness
  std::vector<Eigen::VectorXd> vectors;
};
/// The lowest modes of the deployment Hessian without the attraction term, relative to the
/// consistent mass matrix (shift-invert Lanczos, Spectra, with CHOLMOD solves; method-notes
/// §2.11), until `nonrigid` modes that are not rigid motions are among them: at least
/// nonrigid + 6. A mode is a rigid motion by its shape, not its place in the order (at an
/// equilibrium the six have λ ≈ 0, and a very soft structure may have a λ below theirs).
/// Throws SolverError.
StiffnessModes stiffness_modes(Model& m, const DeploymentOptions& scene, int nonrigid = 10);

/// How far the model's state is from an equilibrium of the energy the analyses use: |g| of
/// rods + the scene's actuators (actuated umbrellas, their target separations, the last weight)
/// + barrier + gravity, without the attraction, over the variables the scene's final check
/// leaves free (its pins, or the central joint). A state deployed under another scene (another
/// spacing factor, actuated set, gravity) or with the attraction still on has a large |g|, and
/// every analysis of it (modes, forces, path) would be of the wrong problem.
double analysed_gradient_norm(Model& m, const DeploymentOptions& scene);

struct PathSample {
  double lambda = 0;  ///< 0 = deployed, 1 = rest; negative: past the deployed state
  double elastic_energy = 0;
  bool converged = false;
  /// The configuration at this sample (for pictures and report.html's deployment slider).
  ModelState state;
};
struct DeploymentPath {
  std::vector<PathSample> samples;    ///< ordered from rest (λ = 1) to past-deployed
  bool has_interior_barrier = false;  ///< an energy maximum strictly inside the path (bistability)
};
/// Mode (i) of paper §4 and Fig. 13: each umbrella's separation interpolated between its
/// deployed and rest value, pinned central joint, no attraction, w = 1; warm-started from the
/// deployed state; `steps` intervals plus 3 extrapolated steps past the deployed state.
DeploymentPath deployment_path(Model& m, const DeploymentOptions& scene, int steps = 20);

/// SVG plot of a deployment path (energy vs deployment fraction).
std::string deployment_path_svg(const DeploymentPath& p);

}  // namespace umbrella::simulate
