#pragma once
// Equilibrium solver (paper §4 "Equilibrium solver"; method-notes §2.8): Newton's method on the
// total potential energy with
//  * sparse Cholesky LLᵀ (CHOLMOD, simplicial or supernodal by its own rule), symbolic analysis
//    reused across iterations;
//  * Hessian modification H + τ (‖H‖/‖M‖) M with the mass metric M (full by default, see
//    HessianMetric), τ grown ×4 until the factorisation succeeds;
//  * escape from saddle points along the most negative curvature direction;
//  * energy-limited backtracking line search: a trial point whose elastic energy exceeds
//    `energy_increase_limit` × the current one counts as +∞ (paper §4);
//  * bound constraints l_e ≥ l_min on terminal-edge lengths (active set + projection);
//  * optionally a curvilinear line search (second-order correction, see NewtonOptions).
// Non-convergence is a status in the report, not an exception (style.md §8).
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "umbrella/simulate/energy.hpp"

namespace umbrella::simulate {

/// The metric M of the Hessian modification H + τM. Full: the consistent mass matrix (paper §4,
/// "full (non-lumped) mass matrix"); Lumped: per-vertex lumped masses through the reduced
/// coordinates, which is what the authors' code does (method-notes §2.8).
enum class HessianMetric { Full, Lumped };

struct NewtonOptions {
  int max_iterations = 300;            ///< authors: 300 (600 to start an optimisation)
  double gradient_tolerance = 1e-8;    ///< ‖g_free‖₂ in model units (authors: 1e-8)
  double energy_increase_limit = 2.5;  ///< elastic energy may grow at most this factor per step
  double beta = 1e-6;                  ///< initial Hessian-modification shift (authors: 1e-6)
  int max_line_search_steps = 25;
  double armijo = 1e-2;
  /// Non-monotone line search (Grippo, Lampariello & Lucidi 1986): a trial is compared with the
  /// largest energy of the last `nonmonotone_window` iterates instead of the current one. 1 is
  /// the monotone Armijo rule of the authors.
  int nonmonotone_window = 1;
  bool negative_curvature_escape = true;
  HessianMetric metric = HessianMetric::Full;
  /// Curvilinear line search (issue 17, "a release that converges"). Trial points lie on the
  /// parabola x(t) = x0 + t d + t² c instead of the line x0 + t d, with the correction
  ///   c = −(H + κ s M)⁻¹ g(x0 + d),   s = ‖H‖/‖M‖ (the metric scale of the modification),
  /// the step that brings the gradient back to zero after the full Newton step, low-pass
  /// filtered by the shift so that only the stiff (stretch-dominated) part of the residual is
  /// corrected. Along a soft, nearly isometric mode the straight step leaves the curved valley
  /// of stiff rod lengths and the energy grows with t⁴ (measured on the saddle's release: at
  /// t = 1 the quadratic model predicts −8e-9, the line gives +2.8e-8, the parabola −1.2e-8), so
  /// the line search halves; the parabola follows the valley to second order. κ = 0 keeps the
  /// straight line (the authors). The correction is used only where the Hessian was positive
  /// definite unshifted; the shifted matrix shares the Hessian's pattern and is refactorised
  /// every `curvilinear_refresh` iterations (a stale filter is as good: the correction only has
  /// to be second-order right).
  double curvilinear_shift = 0;
  int curvilinear_refresh = 4;
  /// Every `stall_window` iterations a solve whose |g| fell less than tenfold over the window
  /// estimates its lowest stiffness; when it is zero (relative eigenvalue below
  /// `mechanism_threshold`) the solve stops and reports the mechanism instead of running into
  /// the iteration limit. 0 disables the check.
  int stall_window = 50;
  double mechanism_threshold = 1e-13;
  /// Called after every accepted iteration (iteration, energy, gradient norm).
  std::function<void(int, double, double)> on_iteration;
  void validate() const;
};

/// A zero-stiffness mode found where a solve stalled (a genuine mechanism: the structure can move
/// along it without changing its energy to second order, e.g. an unactuated umbrella that
/// folds, or gravity on a linkage). `mode` is M-normalised, over all variables.
struct MechanismReport {
  bool detected = false;
  double eigenvalue = 0;           ///< lowest generalised eigenvalue of H v = λ M v
  double relative_eigenvalue = 0;  ///< λ / (‖H‖/‖M‖): 0 is a mechanism, 1 the stiffest mode
  double slope = 0;                ///< −g·v: the energy's decrease rate along the mode
  std::vector<std::pair<int, double>> joints;  ///< joints that move most, with |Δq| / max|Δq|
  Eigen::VectorXd mode;
};

struct NewtonReport {
  bool converged = false;
  int iterations = 0;
  double energy = 0;
  double gradient_norm = 0;
  std::string reason;  ///< why it stopped ("gradient below tolerance", "line search failed", ...)
  int indefinite_iterations = 0;
  int negative_curvature_steps = 0;
  int factorizations = 0;
  int curvilinear_steps = 0;  ///< accepted steps on the corrected parabola
  double time_assembly_s = 0, time_factorization_s = 0, time_total_s = 0;
  std::vector<double> energy_history, gradient_history;
  MechanismReport mechanism;  ///< filled when a stalled solve turned out to be a mechanism
};

/// What consecutive solves of one problem can share: the Hessian's sparsity pattern and slot
/// table, CHOLMOD's symbolic analysis and the buffers. A deployment's weight rounds and final
/// check solve the same problem with other weights, so they pass one workspace and pay the
/// analysis once (a round of a few iterations otherwise spends most of its time there). Tied to
/// the first problem it serves; a solve of another problem (other DoF count) starts it afresh.
class NewtonWorkspace {
 public:
  NewtonWorkspace();
  ~NewtonWorkspace();
  NewtonWorkspace(const NewtonWorkspace&) = delete;
  NewtonWorkspace& operator=(const NewtonWorkspace&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }
  void reset();  ///< forget everything (a fresh workspace)

  /// The last solve with this workspace: an id unique to it (program-wide), and whether it
  /// converged with the Hessian itself (no shift) factorised at the returned iterate. The design
  /// optimisation's adjoint solves with that factor instead of assembling and factorising the same
  /// matrix again (issue 22); valid until the next solve with this workspace.
  long last_solve_id() const;
  bool has_final_factor() const;
  /// H⁻¹b at the last solve's final iterate, with the fixed variables (and the active length
  /// bounds) zeroed in b and in the result; requires has_final_factor().
  Eigen::VectorXd solve_with_final_factor(const Eigen::VectorXd& b);
  /// The variables that factorisation held fixed (the problem's and the active bounds).
  const std::vector<bool>& final_fixed() const;

 private:
  std::unique_ptr<Impl> impl_;
};

/// `workspace`: shared with earlier solves of the same problem (nullptr: a private one).
NewtonReport solve_equilibrium(Problem& problem, const NewtonOptions& options,
                               NewtonWorkspace* workspace = nullptr);

}  // namespace umbrella::simulate
