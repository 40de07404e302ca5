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

struct StiffnessModes {
  std::vector<double> eigenvalues;  ///< generalised eigenvalues of H v = λ M v, ascending
  int rigid_modes = 6;              ///< leading near-zero modes (rigid motions) skipped
  double lowest_nontrivial = 0;     ///< eigenvalues[rigid_modes]: the reported stiffness
  std::vector<Eigen::VectorXd> vectors;
};
/// Lowest `count` modes of the deployment Hessian without the attraction term, relative to the
/// consistent mass matrix (shift-invert Lanczos, Spectra, with CHOLMOD solves; method-notes
/// §2.11). Throws SolverError.
StiffnessModes stiffness_modes(Model& m, const DeploymentOptions& scene, int count = 16);

struct PathSample {
  double lambda = 0;  ///< 0 = deployed, 1 = rest; negative: past the deployed state
  double elastic_energy = 0;
  bool converged = false;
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
