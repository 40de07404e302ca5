#pragma once
// Design optimisation of the per-umbrella top and bottom heights (paper §5.2; method-notes §3):
//   minimise J(p) = (γ/U0)·E_el(x*(p)) + (β/l0²)·T_obj(x*(p)) + (ι/l0²)·D̂(x*(p))   s.t.  p ≥ H_min,
// where x*(p) is the equilibrium of the optimisation scene (actuators w = 1, attraction 1e-3 with
// jp = 0.1, angle barrier; method-notes §2.6 "optimization") for the arm rest lengths that the
// heights p define, U0 the elastic energy at the start, l0 the deployed rod bounding box and D̂
// the plate-force term (plate_force_objective.hpp, paper §5.2.3).
// Gradients by the adjoint method (paper §5.2.4, method-notes §3.5); NLopt does the descent.
//
// Variables are heights H in model units (mm / Model::length_scale()): [top_0..top_{nu−1},
// bottom_0..bottom_{nu−1}] or, with single_height, one H per umbrella for both sides. A TA arm
// (top plate T-joint → X-joint) takes its owner's top variable, an ANB arm (X-joint → bottom
// plate T-joint) the bottom variable of the umbrella whose bottom plate it reaches. Each arm's
// rest length is L_s = H − c_s with the constant offset c_s of the design (t/2 with pivots), so
// dL_s/dH = 1 and the rest state stays zero-energy for every p (paper §3.3.4).
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/design/plate_force_objective.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::design {

/// NLopt's gradient algorithms, and our bound-constrained trust-region Newton-CG with exact
/// Hessian-vector products (NLopt has no Hessian interface).
enum class OptimizationAlgorithm { Lbfgs, Mma, Slsqp, TNewton, NewtonCg };

/// Which of an optimisation's stages run (OptimizationOptions::stages). A run splits into the
/// lead-in (the least-squares stages: the first and the attraction schedule's) and the final
/// stage (the fit-power stage, or with coarse_tolerance the polish): run_multilevel_optimization
/// runs the lead-in on a cheaper rod model and the final stage on the full one.
enum class OptimizationStages {
  All,
  LeadIn,  ///< the least-squares stages only (with the lead-in rule when fit_power is set)
  Final    ///< the final stage only (the fit-power stage, else the polish, else the first stage)
};
const char* to_string(OptimizationAlgorithm a);
/// "lbfgs", "mma", "slsqp", "tnewton", "newton-cg"; throws InvalidInput naming the value otherwise.
OptimizationAlgorithm optimization_algorithm_from_string(const std::string& s);

/// Objective value and its terms (already weighted), at one equilibrium.
struct ObjectiveTerms {
  double total = std::numeric_limits<double>::infinity();
  double energy = 0;          ///< (γ/U0)·E_el
  double fit = 0;             ///< (β/l0²)·T_obj
  double force = 0;           ///< (ι/l0²)·D̂ (0 when the term is off)
  double elastic_energy = 0;  ///< raw E_el, model units
  int tensile_plates = -1;    ///< plates whose arms pull the spacer apart (−1: not evaluated)
};

struct IterationRecord {
  int iteration = 0;
  int evaluations = 0;
  ObjectiveTerms terms;
  double gradient_norm = 0;
  double projected_gradient_norm = 0;  ///< components held at their lower bound removed
  double deviation_max_rel = 0;
};

/// When an optimisation (stage) has converged — the design has stopped improving (issue 22). On
/// the dome the maximum deviation stops improving after ~15 iterations and oscillates by ±5 %
/// while J keeps creeping down in the energy term for 60 more, so a rule on the latest values
/// never fires; it compares the best-so-far values over a window instead. Converged when either
///  * over the last `window` accepted iterations J fell by less than `objective_change` (relative
///    to the current J) and the best maximum deviation so far improved by less than
///    `deviation_change` (relative to it): the shape and the objective both stalled; or
///  * the projected gradient norm fell below `gradient_ratio` × its value at the stage's start.
/// max_iterations stays the cap; the report says which rule stopped (OptimizationReport::stop_reason).
struct ConvergenceRule {
  int window = 10;                 ///< accepted iterations; 0 switches the rule off
  double objective_change = 0.03;  ///< relative decrease of J over the window (>= 1: the deviation alone)
  double deviation_change = 0.01;  ///< relative improvement of the best max deviation over the window
  double gradient_ratio = 1e-3;    ///< projected gradient norm relative to the stage's first
  void validate() const;
};

/// Applies a ConvergenceRule to the accepted iterates of one stage.
class ConvergenceMonitor {
 public:
  explicit ConvergenceMonitor(const ConvergenceRule& rule) : rule_(rule) {}
  /// Forgets the iterates (a new attraction stage starts its own window).
  void reset();
  /// Records an accepted iterate (the stage's start first); `projected_gradient_norm` may be NaN
  /// when unknown. Returns why the stage has converged, or an empty string.
  std::string add(double J, double deviation_max_rel, double projected_gradient_norm);

 private:
  ConvergenceRule rule_;
  std::vector<double> J_, best_deviation_;
  double gradient0_ = std::numeric_limits<double>::quiet_NaN();
};

struct OptimizationOptions {
  /// γ: weight of the elastic energy, normalised by U0 (authors: 1; 0 = "fit only").
  double energy_weight = 1.0;
  /// β: weight of the fitting term, normalised by l0² (authors: 1e6; 0 = "energy only").
  double fit_weight = 1e6;
  /// ι: weight of the plate-force term D̂, normalised by l0² (authors: 1e8 or 1e10; 0 = off).
  double force_weight = 0;
  /// w_n, w_t, w_τ of D̂ (authors: 1, 0, 0) and its threshold ε in N; NaN: the authors' automatic
  /// ε = min(30th percentile of the plate separations at the start, 0).
  double force_normal_weight = 1, force_tangential_weight = 0, force_torque_weight = 0;
  double force_threshold_n = std::numeric_limits<double>::quiet_NaN();
  /// jp of the fitting term (share of the weight on the correspondences m̄; authors: 0.1).
  double fit_rest_share = 0.1;
  /// A last stage for the maximum deviation (issue 22): after the least-squares stages, the fit's
  /// surface part becomes Σ W_s·(2/p)·s_ref·(s/s_ref)^(p/2) (s = ½ distance², s_ref = ½ r_ref²),
  /// a smooth minimax that weights the worst points more, with weight `fit_power_weight` in place
  /// of β. The least-squares optimum of the dome leaves its plate centres ~0.2 % of the diagonal
  /// outside the target and its X joints inside; the max deviation is what a builder measures.
  /// fit_power 2: no such stage (the authors' objective); otherwise p in [4, 32].
  double fit_power = 2.0;
  double fit_power_weight = 1e8;
  /// With a fit-power stage, the least-squares stages before it only lead the design into the
  /// minimax stage's basin: they stop once their best max deviation has improved by less than
  /// `convergence.deviation_change` over this many accepted iterations while J fell by less than
  /// 10 % in them (on the dome J creeps down in the energy term for 40 more iterations at a flat
  /// deviation, and the minimax stage recovers the deviation in a few). 0: they stop by
  /// `convergence` like any stage.
  int lead_in_window = 5;
  /// The fit-power stage's J is a smooth surrogate of the max deviation, so the stage stops by the
  /// best max deviation alone, over this many accepted iterations, and returns its accepted
  /// iterate with the lowest max deviation, its start included, rather than the lowest J (every
  /// algorithm): on the dome 10 more iterations lowered J by 3 % and raised the max deviation from
  /// 0.200 to 0.217 %. 0: by `convergence`.
  int fit_power_window = 6;
  /// r_ref as a fraction of l0: points at that distance weigh as in least squares.
  double fit_power_reference = 2e-3;
  OptimizationStages stages = OptimizationStages::All;
  /// Multi-fidelity on a cheaper rod model (issue 22): > 0 runs the lead-in (the least-squares
  /// stages) on a model of the same design with this many edges per segment, in [5, 200] and fewer
  /// than the deployed model's, and the final stage (fit_power's, or coarse_tolerance's polish, one
  /// of which is required) on the full model (optimize_heights, run_multilevel_optimization). On
  /// the 114-umbrella dome with 5 of 10 edges: 0.085 % from rest in 0.99 deployments, against
  /// 0.0775 % in 1.65 on the full model throughout. 0: off.
  int lead_in_subdivisions = 0;
  /// Multi-fidelity (issue 22, the user's speed/accuracy trade): > 0 solves the equilibria of the
  /// least-squares stages (first, attraction schedule) only to this |g| (1e-5: half the Newton
  /// iterations per evaluation on the dome; the adjoint gradient is then that much less exact).
  /// The last stage runs at `equilibrium.gradient_tolerance`: the fit-power stage when there is
  /// one, otherwise a polish stage of at most `polish_iterations` accepted iterations. 0: off.
  double coarse_tolerance = 0;
  int polish_iterations = 3;
  /// Attraction weight and jp of the simulation scene during optimisation (authors: 1e-3, 0.1).
  double simulation_attraction = 1e-3;
  double simulation_rest_share = 0.1;
  /// Further simulation attraction weights after `simulation_attraction`, one optimisation stage
  /// each from the previous stage's best heights (the authors' ablation loop 1e-3 → 1e-7,
  /// method-notes §3.6): a smaller pull makes the optimised equilibrium the structure's own.
  std::vector<double> attraction_schedule;
  /// One height per umbrella (H_t = H_b), the comparison of paper Fig. 7.
  bool single_height = false;
  OptimizationAlgorithm algorithm = OptimizationAlgorithm::Lbfgs;
  /// Stop after this many accepted (objective-decreasing) iterations, per attraction stage. Default 100.
  int max_iterations = 100;
  /// The usual exit: stop once the design has stopped improving (ConvergenceRule).
  ConvergenceRule convergence;
  /// newton-cg: initial trust radius as a fraction of min_height, and the stop on the projected
  /// gradient norm relative to max(1, |J|).
  double trust_radius = 0.05;
  double gradient_tolerance = 1e-6;
  /// Restarts of NLopt from the best point after a line-search failure that followed progress.
  int max_restarts = 5;
  /// Hard cap on objective evaluations (each needs an equilibrium solve); <= 0: 5 × max_iterations.
  int max_evaluations = 0;
  /// NLopt stopping rules, set explicitly (loose defaults end L-BFGS/SLSQP "roundoff-limited").
  double relative_objective_tolerance = 1e-7;
  double relative_parameter_tolerance = 1e-7;
  /// Trial heights farther than this from the last accepted ones (max over the variables, as a
  /// fraction of min_height) are rejected without a solve: a line search's first trial along a
  /// large gradient (the saddle: |dJ/dp| ~ 1e4) lands where the warm-started equilibrium cannot
  /// converge in the iteration budget, and each such failure costs the whole budget. The
  /// rejection makes the line search back off at no cost (a trust region on the equilibrium's
  /// warm start). <= 0: no limit.
  double max_height_step = 0.25;
  /// The limit above as a trust region on the equilibrium's basin (issue 22, item 4): after a
  /// failed re-solve (iteration limit, mechanism) trial steps are limited to a quarter of the
  /// failed one (at least 1/64 of max_height_step); after a re-solve that took at most a quarter
  /// of the equilibrium's iteration budget the limit doubles again, up to max_height_step. A
  /// trial beyond the limit is rejected without a solve, which NLopt's line search answers as it
  /// does a failed solve (+∞): on the reference saddle (attraction 1e-5, 1e-7; 200 iterations per
  /// re-solve) the same iterates and design in 60 s instead of 94 s, 26 failed re-solves instead of
  /// 51, each of which had cost its whole budget. false: the fixed limit.
  bool adapt_height_step = true;
  /// Newton settings of every equilibrium re-solve (400 iterations, authors: 50; limit 2.5, 1e-8).
  simulate::NewtonOptions equilibrium = default_equilibrium();
  /// Called once per accepted iteration with a progress record.
  std::function<void(const IterationRecord&)> on_iteration;
  void validate() const;
  static simulate::NewtonOptions default_equilibrium();
};

/// Where a HeightOptimizer's time goes (cumulative wall seconds since construction; issue 22's
/// profile of one evaluation): the first-order prediction of the equilibrium, the Newton re-solve,
/// the objective terms, the factorisation of the equilibrium Hessian that the adjoint and the
/// prediction share (analysis_s: its symbolic analysis, part of factorization_s), and the rest of gradient().
struct EvaluationProfile {
  int evaluations = 0, gradients = 0, factorizations = 0, analyses = 0;
  int reused_factorizations = 0;  ///< the Newton solve's own factor of the same Hessian used instead
  int failed_solves = 0;          ///< re-solves that did not converge (rejected evaluations)
  int step_limit_rejections = 0;  ///< trials beyond the height-step limit, rejected without a solve
  double prediction_s = 0, equilibrium_s = 0, terms_s = 0, deviation_s = 0;
  double analysis_s = 0, factorization_s = 0, adjoint_s = 0;
  double assembly_s = 0, metric_s = 0;  ///< parts of factorization_s: the Hessian, the mass metric
};

/// The optimisation problem: owns a copy of the model (at a deployed state) and the simulation
/// Problem, which stay alive across evaluations so that every equilibrium is warm-started from the
/// last accepted one.
class HeightOptimizer {
 public:
  /// `deployed` must be near a deployed equilibrium of its design (e.g. after simulate::deploy).
  /// Re-solves it in the optimisation scene; throws SolverError when that fails.
  HeightOptimizer(const simulate::Model& deployed, const OptimizationOptions& options);
  ~HeightOptimizer();
  HeightOptimizer(const HeightOptimizer&) = delete;
  HeightOptimizer& operator=(const HeightOptimizer&) = delete;

  int num_variables() const;
  /// Heights (model units) of the input design, clamped to the lower bound.
  Eigen::VectorXd initial_parameters() const;
  Eigen::VectorXd lower_bounds() const;
  /// Arm rest lengths L = Mᵀp − c for heights p (one entry per segment; plates keep theirs).
  Eigen::VectorXd segment_rest_lengths(const Eigen::VectorXd& p) const;
  /// Sums ∂J/∂L over the arms each variable controls (∂J/∂p = M ∂J/∂L).
  Eigen::VectorXd to_parameter_gradient(const Eigen::VectorXd& dJ_dL) const;

  /// J at the equilibrium for heights p, solved from the last accepted equilibrium. On a failed
  /// solve, returns total = +∞ with `reason` set and restores the last accepted state; a rejection
  /// is logged here (a warning; debug for a trial beyond the height-step limit, which is no failure).
  ObjectiveTerms evaluate(const Eigen::VectorXd& p, std::string* reason = nullptr);
  /// Remembers the equilibrium of the last successful evaluate() as the best so far, and makes it
  /// the warm start of the next evaluate(): re-solving the best heights after NLopt has wandered
  /// off (a line search's trial points) then takes zero or one Newton step instead of a long solve
  /// from a distant state that may hit the iteration limit.
  void remember_best();
  void restore_best();
  /// Changes the simulation scene's attraction weight and re-solves the accepted equilibrium in
  /// it (throws SolverError when that fails); the result becomes the accepted and best state.
  void set_simulation_attraction(double weight);
  double simulation_attraction() const;
  /// Switches the objective's fitting term to the power-p form (OptimizationOptions::fit_power)
  /// with weight β = `weight` (same normalisation by l0²). The equilibrium is unchanged: the
  /// fit is not part of the simulation scene; call evaluate() to get J in the new form.
  void set_fit_power(double power, double weight);
  double fit_power() const;
  /// The |g| tolerance of the equilibrium re-solves from the next evaluate() on (multi-fidelity).
  void set_equilibrium_tolerance(double tolerance);
  double equilibrium_tolerance() const;
  /// Heights of the accepted equilibrium (model units; the initial parameters before the first
  /// evaluate()).
  Eigen::VectorXd parameters() const;
  /// Makes `state` (a state of this optimizer's model, e.g. another equilibrium of the same
  /// heights that a deployment from rest reaches, converted with Model::set_state_from) the tracked
  /// equilibrium at heights p: re-solved in the optimisation scene from it, it becomes the accepted
  /// and best state, so that the optimisation goes on from that branch (issue 18, optimising the
  /// reachable state). Throws SolverError when the re-solve fails; the previous state is kept.
  void set_tracked_state(const Eigen::VectorXd& p, const simulate::ModelState& state);
  /// dJ/dp by the adjoint method at the equilibrium of the last successful evaluate().
  Eigen::VectorXd gradient();
  /// H_J·δp, the design Hessian of J(p) = J(x*(p), p) times a direction, at the equilibrium of the
  /// last successful evaluate(), from the second-order sensitivities (paper §5.2.4, method-notes
  /// §3.5): δx = −H⁻¹(∂²U/∂x∂p)δp; δw = H⁻¹ D_(δx,δp)[J_x − H w]; H_J δp = D_(δx,δp)[J_p − U_px w]
  /// − U_px δw. The third-derivative pieces D_(δx,δp)[·] (directional derivatives of Hessian-times-
  /// w products; the authors use forward-mode AD) are central differences along (δx, δp) of exact
  /// first/second-derivative expressions, accurate to O(ε²).
  Eigen::VectorXd hessian_vector_product(const Eigen::VectorXd& dp);
  /// J's explicit and total derivative pieces at the current state (exposed for tests):
  /// ∂E_el/∂p at fixed x.
  Eigen::VectorXd elastic_parameter_gradient() const;

  const simulate::Model& model() const;
  const OptimizationOptions& options() const;
  double initial_elastic_energy() const;
  double fit_l0() const;
  /// ε of D̂ in model force units (0 when the term is off).
  double force_threshold() const;
  /// Deviation of the current equilibrium from the target (mm-based, paper Fig. 10).
  simulate::Deviation deviation() const;
  /// Top and bottom heights in mm for heights p (single-height: the same vector twice).
  std::pair<std::vector<double>, std::vector<double>> heights_mm(const Eigen::VectorXd& p) const;
  int equilibrium_solves() const;
  /// The current limit on a trial's height step in mm (OptimizationOptions::max_height_step,
  /// adapted with adapt_height_step); +∞ without a limit.
  double height_step_limit_mm() const;
  int newton_iterations() const;
  const EvaluationProfile& profile() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What one optimisation stage cost and where it left the design (OptimizationReport::stages).
struct StageSummary {
  std::string name;  ///< "first", "attraction", "fit_power", "polish" (its equilibrium_tolerance says which
                     ///< ran coarse)
  std::string status, stop_reason;  ///< how the stage ended
  double attraction = 0, equilibrium_tolerance = 0;
  int edges_per_segment = 0;  ///< of the rod model it ran on (run_multilevel_optimization: two)
  /// Where it started: the accepted iterations of the run before it, J there in the stage's own
  /// form (the fit-power stage's minimax J is not comparable with the least-squares stages') and
  /// the max deviation there (for the fit-power stage: what the least-squares stages reached).
  int first_iteration = 0;
  ObjectiveTerms start;
  double start_deviation_max_rel = 0;
  int iterations = 0, newton_iterations = 0, equilibrium_solves = 0;
  double time_s = 0;
  double best_total = 0;         ///< best J at its end (in that stage's form)
  double deviation_max_rel = 0;  ///< at its last accepted iteration
};

struct OptimizationReport {
  std::string
      status;  ///< "CONVERGED" (ConvergenceRule), "MAX_ITERATIONS", NLopt's result ("FTOL_REACHED", ...)
  std::string stop_reason;  ///< why it stopped, in words (the rule that fired, or the status)
  bool success = false;     ///< NLopt returned a success code (> 0)
  int iterations = 0;       ///< accepted, objective-decreasing iterations
  int evaluations = 0;      ///< objective evaluations (equilibrium solves)
  int newton_iterations = 0;
  int rejected_evaluations = 0;     ///< returned +∞, never accepted: the two kinds below and bad heights
  int failed_equilibria = 0;        ///< of which re-solves that failed (each cost its iteration budget)
  int step_limit_rejections = 0;    ///< of which trials beyond the height-step limit (no solve)
  int restarts = 0;                 ///< NLopt restarts after line-search failures (max_restarts)
  int hessian_vector_products = 0;  ///< newton-cg only
  std::vector<std::string> rejection_reasons;
  ObjectiveTerms before, after;
  double gradient_norm_before = 0, gradient_norm_after = 0;
  /// optimize_heights: the optimiser's construction (the re-solve of the deployed state in the
  /// optimisation scene; with a cheaper lead-in model, that model's, after the state transfer),
  /// not part of wall_time_s, which counts the stages (with a lead-in model, the second
  /// optimiser's construction too: it is the change of level).
  double setup_time_s = 0;
  double wall_time_s = 0;
  simulate::Deviation deviation_before;   ///< validated deployment of the input design
  simulate::Deviation deviation_after;    ///< optimisation equilibrium at the final heights
  std::vector<double> top_mm, bottom_mm;  ///< final heights
  std::vector<IterationRecord> history;
  std::vector<StageSummary> stages;  ///< in the order they ran
  /// The first stage of that name ("first", "attraction", "fit_power", "polish"), or nullptr.
  const StageSummary* stage(const std::string& name) const;
};

/// Runs NLopt on an optimizer from p0 (defaults to initial_parameters()). The optimizer is left
/// at the best equilibrium found.
OptimizationReport run_height_optimization(HeightOptimizer& opt, const OptimizationOptions& options);
/// The same from heights `start` (model units) and the optimizer's accepted equilibrium there
/// (e.g. after set_tracked_state): the first stage at the optimizer's current attraction, then
/// options.attraction_schedule.
OptimizationReport run_height_optimization(HeightOptimizer& opt, const OptimizationOptions& options,
                                           const Eigen::VectorXd& start);

/// The optimisation `options` describe, from a deployed model: on a HeightOptimizer of `deployed`
/// (run_height_optimization), or with options.lead_in_subdivisions > 0 the lead-in on that cheaper
/// rod model first (run_multilevel_optimization). What the CLI, the run stage, Python and the
/// benchmarks call. `optimizer` (optional) receives the optimiser of `deployed`'s model at its best
/// equilibrium (for the validation and the outputs).
OptimizationReport optimize_heights(const simulate::Model& deployed, const OptimizationOptions& options,
                                    std::unique_ptr<HeightOptimizer>* optimizer = nullptr);

/// Issue 22's multi-fidelity on a cheaper rod model: the lead-in (OptimizationStages::LeadIn) on a
/// model of the same design with options.lead_in_subdivisions edges per segment, started from
/// `deployed`'s state carried down (Model::set_state_from_model: no deployment of its own), then
/// the final stage (OptimizationStages::Final: the fit-power stage, or the polish) on a model like
/// `deployed`'s with the lead-in's heights, from the cheap optimum's equilibrium carried up. The
/// report covers both in order (stages, with their edges per segment; iterations; history; costs,
/// the transfers and the second optimiser's setup included in wall_time_s); `before` is the cheap
/// model's start, `after` and the heights the full model's. Throws InvalidInput when options have
/// no final stage (neither fit_power nor coarse_tolerance) or the cheap model is not cheaper.
/// `final_optimizer` (optional) receives the full model's optimiser at its best equilibrium.
OptimizationReport run_multilevel_optimization(const simulate::Model& deployed,
                                               const OptimizationOptions& options,
                                               std::unique_ptr<HeightOptimizer>* final_optimizer = nullptr);

/// The authors' validation of an optimised design (method-notes §3.6): from the optimiser's
/// current (final) equilibrium, actuators at w = 1, the attraction released with the central
/// joint pinned, then the shape placed on the target. `deployment` supplies the model and Newton
/// settings. The released model is returned in `released` when given.
simulate::DeploymentReport release_validation(const HeightOptimizer& opt,
                                              const simulate::DeploymentOptions& deployment,
                                              simulate::Model* released = nullptr);

/// The released state (release_validation's `released`) as a model of the optimised design
/// `optimised` (design_with_heights of the report's heights): the released model carries the
/// optimised rest lengths on the input design, whose length unit (the rest bounding box) differs
/// with the heights. Converted and settled by a Newton step or two under `deployment` without
/// attraction, so that it is an equilibrium of the design a deployed.json records. Throws
/// SolverError when it does not settle.
simulate::Model released_on_optimised_design(const simulate::Model& released, const core::Design& optimised,
                                             const simulate::DeploymentOptions& deployment);

/// The report as JSON (units mm; objective terms already weighted; history per accepted
/// iteration), the part that `optimize --report` and `run` share.
nlohmann::json optimization_report_to_json(const OptimizationReport& r);
nlohmann::json deviation_to_json(const simulate::Deviation& d);

/// The input design with its heights replaced (core::set_heights), source kind "optimize".
core::Design design_with_heights(const core::Design& d, const std::vector<double>& top_mm,
                                 const std::vector<double>& bottom_mm);

struct PlateSummary {
  int tensile_count = 0;             ///< plates whose arms pull the spacer apart (sep > 0)
  double min_compressive_force = 0;  ///< N
};
PlateSummary summarize_plate_forces(const std::vector<simulate::PlateForce>& f);

}  // namespace umbrella::design
