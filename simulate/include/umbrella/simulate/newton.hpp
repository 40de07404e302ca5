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
//  * bound constraints l_e ≥ l_min on terminal-edge lengths (active set + projection).
// Non-convergence is a status in the report, not an exception (style.md §8).
#include <functional>
#include <memory>
#include <string>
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
  /// Called after every accepted iteration (iteration, energy, gradient norm).
  std::function<void(int, double, double)> on_iteration;
  void validate() const;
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
  double time_assembly_s = 0, time_factorization_s = 0, time_total_s = 0;
  std::vector<double> energy_history, gradient_history;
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

 private:
  std::unique_ptr<Impl> impl_;
};

/// `workspace`: shared with earlier solves of the same problem (nullptr: a private one).
NewtonReport solve_equilibrium(Problem& problem, const NewtonOptions& options,
                               NewtonWorkspace* workspace = nullptr);

}  // namespace umbrella::simulate
