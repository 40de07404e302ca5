// The height problem of the design optimisation (paper §5.2): J(p) at the equilibrium x*(p), its
// gradient by the adjoint method and exact Hessian-vector products (HeightOptimizer). One cohesive
// algorithm: the equilibrium re-solves, the adjoint and the second-order products share the
// factorised Hessian and the state bookkeeping of Impl.
#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <tuple>

#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"

namespace umbrella::design {

using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

namespace {

core::TriangleMesh scaled(const core::TriangleMesh& t, double s) {
  core::TriangleMesh r = t;
  for (auto& v : r.vertices) v *= s;
  return r;
}

// Rows/columns of fixed variables become identity rows (as in the Newton solver).
void apply_fixed(SpMat& H, const std::vector<bool>& fixed) {
  for (int k = 0; k < H.outerSize(); ++k)
    for (SpMat::InnerIterator it(H, k); it; ++it)
      if (fixed[it.row()] || fixed[it.col()]) it.valueRef() = (it.row() == it.col()) ? 1.0 : 0.0;
}

// Adds the wall time of its scope to a profile entry.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total), t0_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point t0_;
};

double max_row_sum(const SpMat& A) {
  VectorXd rs = VectorXd::Zero(A.rows());
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) rs[it.row()] += std::abs(it.value());
  return rs.size() ? rs.maxCoeff() : 0.0;
}

}  // namespace

struct HeightOptimizer::Impl {
  simulate::Model model;
  OptimizationOptions opt;
  std::unique_ptr<simulate::Problem> problem;
  /// The equilibrium solves of every design evaluation share one pattern and analysis.
  std::unique_ptr<simulate::NewtonWorkspace> newton_workspace = std::make_unique<simulate::NewtonWorkspace>();
  std::shared_ptr<const simulate::TargetSurface> target_model, target_mm;
  std::unique_ptr<simulate::AttractionTerm> fit;  // the objective's own fitter (re-projects every call)
  double fit_power = 2;                           // of fit's surface part (set_fit_power)
  std::unique_ptr<PlateForceObjective> force;     // D̂; evaluated always (tension count), weighted by ι
  double U0 = 1;
  double force_scale = 0;  // ι/l0²
  int nu = 0, nvars = 0;
  std::vector<int> var_of_segment;  // −1: plate segment (rest length not a design variable)
  std::vector<double> arm_offset;   // c_s = H_s − L_s (model units)
  VectorXd p0, lower;
  simulate::ModelState accepted;
  VectorXd accepted_rest;  // rest lengths of the accepted state
  VectorXd accepted_p;     // heights of the accepted state (empty before the first evaluate)
  VectorXd best_p;
  simulate::ModelState best;
  VectorXd best_rest;
  // Factorisation of the equilibrium Hessian at the accepted state (adjoint solves and the
  // first-order prediction of the next equilibrium share it); valid while factor_version matches.
  int accepted_version = 0, factor_version = -1;
  // The factorisation is either our own (`factor`) or, when the equilibrium solve that produced
  // the accepted state converged with an unshifted Hessian, the Newton solver's of that very
  // matrix (issue 22: 12 ms of the dome's ~90 ms per evaluation went into repeating it); the
  // solve id tells whether the workspace still holds it.
  bool factor_is_newton = false;
  int newton_factor_version = -1;  // accepted_version whose solve left a reusable factor
  long newton_factor_solve = -1;   // that solve's id
  std::unique_ptr<Eigen::CholmodDecomposition<SpMat, Eigen::Lower>> factor;
  std::vector<bool> factor_fixed;
  std::vector<int> analyzed_outer, analyzed_inner;  // the pattern factor's analysis was done for
  simulate::Triplets hessian_triplets;
  int predictions_used = 0, predictions_tried = 0;
  int solves = 0, newton_iterations = 0;
  double step_scale = 1;  ///< of max_height_step (OptimizationOptions::adapt_height_step)
  /// The |g| tolerance the accepted (and the best) equilibrium was solved to.
  double accepted_tolerance = std::numeric_limits<double>::infinity();
  double best_tolerance = std::numeric_limits<double>::infinity();
  /// The height-step limit in model units (+∞ without one): max_height_step, and as adapted.
  double full_step_limit() const {
    if (opt.max_height_step <= 0) return std::numeric_limits<double>::infinity();
    return opt.max_height_step * model.design().params.min_height / model.length_scale();
  }
  double step_limit() const { return step_scale * full_step_limit(); }
  EvaluationProfile profile;

  explicit Impl(const simulate::Model& m) : model(m) {}

  void apply_rest_lengths(const VectorXd& L) {
    for (int s = 0; s < L.size(); ++s) model.set_segment_rest_length(s, L[s]);
  }
  VectorXd rest_lengths() const {
    VectorXd L(static_cast<int>(model.segments().size()));
    for (int s = 0; s < L.size(); ++s) L[s] = model.segment_rest_length(s);
    return L;
  }
  ObjectiveTerms terms() const {
    ObjectiveTerms t;
    t.elastic_energy = model.elastic_energy();
    t.energy = opt.energy_weight / U0 * t.elastic_energy;
    t.fit = fit->evaluate(model, nullptr, nullptr);
    const PlateForceValue f = force->evaluate(model);
    t.force = force_scale * f.value;
    t.tensile_plates = f.tensile_plates;
    t.total = t.energy + t.fit + t.force;
    return t;
  }
  // Fixed variables of the adjoint system: the problem's, plus terminal lengths at their bound
  // with the gradient pushing down (the Newton solver's active set).
  std::vector<bool> fixed_variables(const VectorXd& g) const {
    std::vector<bool> fixed = problem->fixed();
    const double lo = model.terminal_length_lower_bound();
    for (const auto& te : model.terminals())
      if (model.x()[te.length_dof] <= lo * (1 + 1e-12) && g[te.length_dof] > 0) fixed[te.length_dof] = true;
    return fixed;
  }

  // (∂²E/∂L∂x)·v at the model's (x, L) = d/dh [∂E/∂L(x + h v)] at h = 0, by a central difference
  // along v: exact up to O(h²) (h²/6 times the third directional derivative); h moves the largest
  // variable by 1e-6 model units, far above round-off of ∂E/∂L. U depends on L only through E_el.
  VectorXd mixed_rest_length_product(const VectorXd& v) {
    const double vmax = v.lpNorm<Eigen::Infinity>();
    if (vmax == 0) return VectorXd::Zero(static_cast<int>(model.segments().size()));
    const double h = 1e-6 / vmax;
    const VectorXd x = model.x();
    model.set_x(x + h * v);
    const VectorXd plus = model.elastic_energy_rest_length_gradient();
    model.set_x(x - h * v);
    const VectorXd minus = model.elastic_energy_rest_length_gradient();
    model.set_x(x);
    return (plus - minus) / (2 * h);
  }

  // After an equilibrium solve that became the accepted state (call after ++accepted_version).
  void note_newton_factor() {
    if (!newton_workspace->has_final_factor()) return;
    newton_factor_version = accepted_version;
    newton_factor_solve = newton_workspace->last_solve_id();
  }
  // A re-solve after a change of the scene (attraction weight, equilibrium tolerance, tracked
  // state) from the model's current state, with the budget the authors give the start of an
  // optimisation (600 iterations).
  simulate::NewtonReport solve_scene_change() {
    simulate::NewtonOptions newton = opt.equilibrium;
    newton.max_iterations = std::max(newton.max_iterations, 600);
    const simulate::NewtonReport r = simulate::solve_equilibrium(*problem, newton, newton_workspace.get());
    ++solves;
    newton_iterations += r.iterations;
    return r;
  }
  // Makes the model's converged state the accepted equilibrium (its heights unchanged).
  void accept_current_state() {
    model.reset_parametrization();
    accepted = model.state();
    accepted_tolerance = opt.equilibrium.gradient_tolerance;
    ++accepted_version;
    note_newton_factor();
  }
  // The workspace still holds the factor of the solve that produced the accepted state.
  bool newton_factor_usable() const {
    return newton_factor_version == accepted_version && newton_workspace->has_final_factor() &&
           newton_workspace->last_solve_id() == newton_factor_solve;
  }
  bool factor_valid() const {
    if (factor_version != accepted_version) return false;
    return factor_is_newton ? newton_factor_usable() : factor != nullptr;
  }
  VectorXd solve_with_factor(const VectorXd& b) {
    return factor_is_newton ? newton_workspace->solve_with_final_factor(b) : VectorXd(factor->solve(b));
  }

  // H = ∂²U/∂x² of the simulation scene at the accepted x* (paper §5.2.4), fixed and active-bound
  // variables removed, factorised once per accepted state.
  void factorize_at_accepted() {
    if (factor_valid()) return;
    if (newton_factor_usable()) {
      factor_is_newton = true;
      factor_fixed = newton_workspace->final_fixed();
      factor_version = accepted_version;
      ++profile.reused_factorizations;
      return;
    }
    factor_is_newton = false;
    ScopedTimer timer(profile.factorization_s);
    ++profile.factorizations;
    model.set_state(accepted);
    apply_rest_lengths(accepted_rest);
    model.reset_parametrization();
    const int n = model.num_dofs();
    VectorXd gU = VectorXd::Zero(n);
    SpMat H(n, n);
    {
      ScopedTimer assembly_timer(profile.assembly_s);
      hessian_triplets.clear();  // keeps its capacity: no reallocation per evaluation
      // Only the lower triangle, which is all the factorisation reads (as the Newton solver
      // assembles): the rods, most of the work, then skip the upper triangle's triplets.
      for (const auto& term : problem->terms()) term->evaluate_lower(model, &gU, &hessian_triplets);
      H.setFromTriplets(hessian_triplets.begin(), hessian_triplets.end());
      H = SpMat(H.triangularView<Eigen::Lower>());  // terms that emit both triangles
    }
    factor_fixed = fixed_variables(gU);
    apply_fixed(H, factor_fixed);
    // CHOLMOD picks simplicial or supernodal itself (as in the Newton solver: the rod Hessians are
    // too sparse for a supernodal factorisation to pay); LLᵀ, so an indefinite H fails. The
    // symbolic analysis is redone only when the pattern changes (it does not between evaluations:
    // fixed variables keep their entries as zeros), 5 ms of the dome's ~35 ms per factorisation.
    analyze_if_new_pattern(H);
    factor->factorize(H);
    if (factor->info() != Eigen::Success) factorize_shifted(H);
    factor_version = accepted_version;
  }

  void analyze_if_new_pattern(const SpMat& A) {
    const bool same = factor && analyzed_outer.size() == static_cast<std::size_t>(A.outerSize() + 1) &&
                      std::equal(analyzed_outer.begin(), analyzed_outer.end(), A.outerIndexPtr()) &&
                      analyzed_inner.size() == static_cast<std::size_t>(A.nonZeros()) &&
                      std::equal(analyzed_inner.begin(), analyzed_inner.end(), A.innerIndexPtr());
    if (same) return;
    ScopedTimer analysis_timer(profile.analysis_s);
    ++profile.analyses;
    factor = std::make_unique<Eigen::CholmodDecomposition<SpMat, Eigen::Lower>>();
    factor->setMode(Eigen::CholmodAuto);
    factor->cholmod().final_asis = 0;
    factor->cholmod().final_ll = 1;
    factor->cholmod().print = 0;
    factor->analyzePattern(A);
    analyzed_outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
    analyzed_inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
  }

  // H indefinite at x* (rare): shift it by the mass metric, τ grown ×4 until the factorisation
  // succeeds (the adjoint is then only approximate; logged). The metric is assembled only here,
  // 6 ms per evaluation on the dome when it was built every time.
  void factorize_shifted(const SpMat& H) {
    const int n = model.num_dofs();
    SpMat M(n, n);
    {
      ScopedTimer metric_timer(profile.metric_s);
      simulate::Triplets mt;
      model.mass_metric(mt);
      M.setFromTriplets(mt.begin(), mt.end());
    }
    apply_fixed(M, factor_fixed);
    const SpMat Hm = H + 0.0 * M;  // the union pattern, shared by every shifted matrix
    analyze_if_new_pattern(Hm);
    double tau = 0;
    const double scale =
        max_row_sum(SpMat(H.selfadjointView<Eigen::Lower>())) / std::max(max_row_sum(M), 1e-300);
    for (int tries = 0; tries < 60; ++tries) {
      tau = tau == 0 ? 1e-10 : 4 * tau;
      factor->factorize(SpMat(Hm + (tau * scale) * M));
      if (factor->info() == Eigen::Success) break;
    }
    if (factor->info() != Eigen::Success) {
      factor.reset();
      analyzed_outer.clear();
      throw SolverError("optimize: the equilibrium Hessian could not be factorised");
    }
    spdlog::warn("optimize: equilibrium Hessian indefinite, adjoint solved with metric shift {:.2e}", tau);
  }

  // First-order prediction of the equilibrium for new rest lengths L (method-notes §3.5): from
  // g(x*, L_acc) = 0, δx = −H⁻¹ (∂²E/∂x∂L) δL. The mixed product is a central difference of ∇E
  // over L along δL (exact to O(h²)). Kept only when it lowers the energy, as the authors do
  // (or the largest of 1, 1/2, 1/4, 1/8 of it that does);
  // the model is at the accepted state with rest lengths L on entry and on a rejected prediction.
  void predict_equilibrium(const VectorXd& L) {
    const VectorXd dL = L - accepted_rest;
    const double dLmax = dL.lpNorm<Eigen::Infinity>();
    if (dLmax == 0) return;
    try {
      factorize_at_accepted();
    } catch (const SolverError&) {
      return;  // no prediction; the Newton solve starts from the accepted state
    }
    model.set_state(accepted);
    ++predictions_tried;
    const int n = model.num_dofs();
    const double h = std::min(1.0, 1e-6 / dLmax);
    auto gradient_at = [&](double t) {
      apply_rest_lengths(accepted_rest + t * dL);
      VectorXd g = VectorXd::Zero(n);
      model.elastic_energy(&g, nullptr);
      return g;
    };
    VectorXd rhs = (gradient_at(h) - gradient_at(-h)) / (2 * h);
    apply_rest_lengths(L);
    for (int i = 0; i < n; ++i)
      if (factor_fixed[i]) rhs[i] = 0;
    const VectorXd dx = -solve_with_factor(rhs);
    if (!dx.allFinite()) return;
    const double U_start = problem->energy();
    const VectorXd x0 = model.x();
    const double lo = model.terminal_length_lower_bound();
    // Backtracking along the prediction: a large design step (a line search's first trial) can
    // overshoot where the energy is far from quadratic, and a rejected prediction then leaves the
    // Newton solve a long way from the accepted state (the dome's first trial: 36 iterations
    // instead of 25). A fraction of the step that lowers the energy is still a better start.
    for (double t = 1; t >= 0.125; t *= 0.5) {
      VectorXd x = x0 + t * dx;
      for (const auto& te : model.terminals()) x[te.length_dof] = std::max(x[te.length_dof], lo);
      model.set_x(x);
      const double U_pred = problem->energy();
      if (std::isfinite(U_pred) && U_pred < U_start) {
        model.reset_parametrization();
        ++predictions_used;
        return;
      }
      model.set_state(accepted);
    }
  }
};

HeightOptimizer::HeightOptimizer(const simulate::Model& deployed, const OptimizationOptions& options)
    : impl_(std::make_unique<Impl>(deployed)) {
  options.validate();
  Impl& I = *impl_;
  I.opt = options;
  simulate::Model& m = I.model;
  const core::Design& d = m.design();
  const double D = m.length_scale();
  I.nu = static_cast<int>(d.umbrellas.size());
  I.nvars = options.single_height ? I.nu : 2 * I.nu;
  I.target_mm = std::make_shared<simulate::TargetSurface>(d.target);
  I.target_model = std::make_shared<simulate::TargetSurface>(scaled(d.target, 1.0 / D));

  // Variable map M (method-notes §3.1): every arm hangs off exactly one plate T-joint (PT/PB).
  const int ns = static_cast<int>(d.segments.size());
  I.var_of_segment.assign(ns, -1);
  I.arm_offset.assign(ns, 0.0);
  I.p0 = VectorXd::Zero(I.nvars);
  for (int s = 0; s < ns; ++s) {
    const auto& seg = d.segments[s];
    if (seg.kind != core::SegmentKind::Arm) continue;
    int plate_joint = -1;
    for (int j : seg.joints)
      if (d.joints[j].label == "PT" || d.joints[j].label == "PB") plate_joint = j;
    UMBRELLA_REQUIRE(plate_joint >= 0 && !d.joints[plate_joint].umbrellas.empty(), "optimize: arm segment ",
                     s, " (", seg.label, ") does not end at a plate T-joint (PT/PB)");
    const bool top = d.joints[plate_joint].label == "PT";
    const int u = d.joints[plate_joint].umbrellas[0];
    UMBRELLA_REQUIRE(u >= 0 && u < I.nu, "optimize: joint ", plate_joint, " names umbrella ", u,
                     " which does not exist");
    const int v = top || options.single_height ? u : I.nu + u;
    const double H = (top ? d.umbrellas[u].top_height : d.umbrellas[u].bottom_height) / D;
    I.var_of_segment[s] = v;
    I.arm_offset[s] = H - m.segment_rest_length(s);
  }
  // Initial heights; single height starts from the top heights (as the authors' variant does).
  for (int u = 0; u < I.nu; ++u) {
    I.p0[u] = d.umbrellas[u].top_height / D;
    if (!options.single_height) I.p0[I.nu + u] = d.umbrellas[u].bottom_height / D;
  }
  I.lower = VectorXd::Constant(I.nvars, d.params.min_height / D);
  I.p0 = I.p0.cwiseMax(I.lower);

  // The optimisation scene (method-notes §2.6 "optimization"): actuators at full weight,
  // barrier, attraction 1e-3 with jp = 0.1 and l0 = the *rest* rod bounding box (as in deploy()).
  I.problem = std::make_unique<simulate::Problem>(m);
  I.problem->add(std::make_unique<simulate::RodElasticTerm>(m));
  simulate::ActuatorSettings act;
  const double s_target = d.params.target_spacing() / D;
  for (int u = 0; u < I.nu; ++u) act.umbrellas.push_back(u);
  act.weights.assign(I.nu, 1.0);
  act.target_spacing.assign(I.nu, s_target);
  I.problem->add(std::make_unique<simulate::ActuatorTerm>(act));
  I.problem->add(std::make_unique<simulate::AngleBarrierTerm>(m));
  {
    const simulate::Model rest(d, m.options());
    I.problem->add(std::make_unique<simulate::AttractionTerm>(
        rest, I.target_model,
        simulate::AttractionSettings{options.simulation_attraction, options.simulation_rest_share, 1.0}));
  }
  I.problem->fix_rigid_angles();

  I.apply_rest_lengths(segment_rest_lengths(I.p0));
  simulate::NewtonOptions first = options.equilibrium;
  first.max_iterations = std::max(first.max_iterations, 600);  // authors: 600 to start an optimisation
  const simulate::NewtonReport r = simulate::solve_equilibrium(*I.problem, first, I.newton_workspace.get());
  ++I.solves;
  I.newton_iterations += r.iterations;
  if (!r.converged)
    throw SolverError(
        str_cat("optimize: the initial equilibrium of the optimisation scene failed: ", r.reason));
  m.reset_parametrization();
  I.accepted = m.state();
  I.accepted_tolerance = first.gradient_tolerance;
  I.accepted_rest = I.rest_lengths();
  I.U0 = m.elastic_energy();
  UMBRELLA_REQUIRE(I.U0 > 0, "optimize: the deployed elastic energy is zero (is the model deployed?)");
  // The objective's fitter: l0 = the deployed rod bounding box (method-notes §3.2).
  I.fit = std::make_unique<simulate::AttractionTerm>(
      m, I.target_model, simulate::AttractionSettings{options.fit_weight, options.fit_rest_share, 1.0});
  // D̂ (paper §5.2.3): forces are N / D² in model units; l0 as for the fit (method-notes §3.2).
  PlateForceWeights fw;
  fw.normal = options.force_normal_weight;
  fw.tangential = options.force_tangential_weight;
  fw.torque = options.force_torque_weight;
  fw.threshold = std::isnan(options.force_threshold_n) ? PlateForceObjective::automatic_threshold(m)
                                                       : options.force_threshold_n / (D * D);
  I.force = std::make_unique<PlateForceObjective>(m, fw);
  const double l0 = m.rod_bbox_diagonal();
  I.force_scale = options.force_weight / (l0 * l0);
}

HeightOptimizer::~HeightOptimizer() = default;

int HeightOptimizer::num_variables() const {
  return impl_->nvars;
}
VectorXd HeightOptimizer::initial_parameters() const {
  return impl_->p0;
}
VectorXd HeightOptimizer::lower_bounds() const {
  return impl_->lower;
}
double HeightOptimizer::height_step_limit_mm() const {
  return impl_->step_limit() * impl_->model.length_scale();
}
const simulate::Model& HeightOptimizer::model() const {
  return impl_->model;
}
const OptimizationOptions& HeightOptimizer::options() const {
  return impl_->opt;
}
double HeightOptimizer::initial_elastic_energy() const {
  return impl_->U0;
}
double HeightOptimizer::fit_l0() const {
  return impl_->model.rod_bbox_diagonal();
}
double HeightOptimizer::force_threshold() const {
  return impl_->force->weights().threshold;
}
int HeightOptimizer::equilibrium_solves() const {
  return impl_->solves;
}
int HeightOptimizer::newton_iterations() const {
  return impl_->newton_iterations;
}
const EvaluationProfile& HeightOptimizer::profile() const {
  return impl_->profile;
}

simulate::Deviation HeightOptimizer::deviation() const {
  ScopedTimer timer(impl_->profile.deviation_s);
  return simulate::measure_deviation(impl_->model, *impl_->target_mm);
}

VectorXd HeightOptimizer::segment_rest_lengths(const VectorXd& p) const {
  const Impl& I = *impl_;
  UMBRELLA_REQUIRE(p.size() == I.nvars, "optimize: expected ", I.nvars, " variables, got ", p.size());
  VectorXd L(static_cast<int>(I.var_of_segment.size()));
  for (int s = 0; s < L.size(); ++s) {
    const int v = I.var_of_segment[s];
    L[s] = v < 0 ? (I.accepted_rest.size() ? I.accepted_rest[s] : I.model.segment_rest_length(s))
                 : p[v] - I.arm_offset[s];
  }
  return L;
}

VectorXd HeightOptimizer::to_parameter_gradient(const VectorXd& dJ_dL) const {
  const Impl& I = *impl_;
  VectorXd g = VectorXd::Zero(I.nvars);
  for (int s = 0; s < dJ_dL.size(); ++s)
    if (I.var_of_segment[s] >= 0) g[I.var_of_segment[s]] += dJ_dL[s];  // dL_s/dp_v = 1
  return g;
}

std::pair<std::vector<double>, std::vector<double>> HeightOptimizer::heights_mm(const VectorXd& p) const {
  const Impl& I = *impl_;
  const double D = I.model.length_scale();
  // Variables at their bound map back to exactly min_height (not min_height·(1 − 1e-16)).
  const double h_min = I.model.design().params.min_height;
  auto to_mm = [&](int v) { return p[v] <= I.lower[v] ? h_min : D * p[v]; };
  std::vector<double> top(I.nu), bottom(I.nu);
  for (int u = 0; u < I.nu; ++u) {
    top[u] = to_mm(u);
    bottom[u] = to_mm(I.opt.single_height ? u : I.nu + u);
  }
  return {top, bottom};
}

ObjectiveTerms HeightOptimizer::evaluate(const VectorXd& p, std::string* reason) {
  Impl& I = *impl_;
  UMBRELLA_REQUIRE(p.size() == I.nvars, "optimize: expected ", I.nvars, " variables, got ", p.size());
  // A rejected trial is logged here, where its kind is known: one beyond the height-step limit is
  // that limit at work (no solve), debug only; any other is a warning.
  auto reject = [&](const std::string& why, spdlog::level::level_enum level = spdlog::level::warn) {
    I.model.set_state(I.accepted);
    I.apply_rest_lengths(I.accepted_rest);
    spdlog::log(level, "optimize: trial heights rejected: {}", why);
    if (reason) *reason = why;
    return ObjectiveTerms{};
  };
  if (!p.allFinite()) return reject("non-finite heights");
  const VectorXd L = segment_rest_lengths(p);
  if (L.minCoeff() <= 0) return reject("an arm rest length would be <= 0");
  const bool has_step = I.accepted_p.size() == p.size();
  const double step = has_step ? (p - I.accepted_p).lpNorm<Eigen::Infinity>() : 0.0;
  // A trial at the limit itself is solved (NLopt's backtracking lands on a quarter of a failed step).
  if (has_step && step > I.step_limit() * (1 + 1e-9)) {
    ++I.profile.step_limit_rejections;
    return reject(str_cat("trial step of ", step * I.model.length_scale(), " mm exceeds the limit of ",
                          I.step_limit() * I.model.length_scale(), " mm (max_height_step",
                          I.step_scale < 1 ? ", reduced after a failed re-solve" : "", ")"),
                  spdlog::level::debug);
  }
  ++I.profile.evaluations;
  if (has_step && step == 0 && I.accepted_tolerance <= I.opt.equilibrium.gradient_tolerance) {
    // The accepted equilibrium's own heights (the best ones re-evaluated at a stage's start or the
    // run's end): its state, without a re-solve. Measured on the reference saddle at attraction
    // 1e-5: a state accepted as stationary to round-off (|g| 5.9e-7) crept along its soft mode for
    // 200 iterations when re-solved, and the run ended in a failure after its work was done.
    I.model.set_state(I.accepted);
    I.apply_rest_lengths(I.accepted_rest);
    ObjectiveTerms t;
    {
      ScopedTimer timer(I.profile.terms_s);
      t = I.terms();
    }
    if (!std::isfinite(t.total)) return reject("objective is not finite at the equilibrium");
    if (reason) reason->clear();
    return t;
  }
  // Warm start from the last accepted equilibrium, moved by the first-order prediction of the
  // equilibrium change (method-notes §3.5) when that lowers the energy.
  I.model.set_state(I.accepted);
  I.apply_rest_lengths(L);
  {
    // The prediction's own time, without the factorisation it may trigger (counted there).
    const double factorization0 = I.profile.factorization_s;
    {
      ScopedTimer timer(I.profile.prediction_s);
      I.predict_equilibrium(L);
    }
    I.profile.prediction_s -= I.profile.factorization_s - factorization0;
  }
  simulate::NewtonReport r;
  {
    ScopedTimer timer(I.profile.equilibrium_s);
    r = simulate::solve_equilibrium(*I.problem, I.opt.equilibrium, I.newton_workspace.get());
  }
  ++I.solves;
  I.newton_iterations += r.iterations;
  spdlog::debug(
      "optimize: evaluation {}: {} Newton iterations, {:.3f} s ({}), prediction {}/{} used, |g| {:.2e}",
      I.profile.evaluations, r.iterations, r.time_total_s, r.reason, I.predictions_used, I.predictions_tried,
      fmt::join(r.gradient_history, " "));
  if (I.opt.adapt_height_step && has_step && I.opt.max_height_step > 0) {
    // A trust region on the equilibrium's basin (OptimizationOptions::adapt_height_step).
    if (!r.converged)
      I.step_scale = std::max(1.0 / 64, std::min(I.step_scale, step / I.full_step_limit()) / 4);
    else if (4 * r.iterations <= I.opt.equilibrium.max_iterations)
      I.step_scale = std::min(1.0, 2 * I.step_scale);
  }
  if (!r.converged) {
    ++I.profile.failed_solves;
    return reject("equilibrium failed: " + r.reason);
  }
  I.model.reset_parametrization();
  ObjectiveTerms t;
  {
    ScopedTimer timer(I.profile.terms_s);
    t = I.terms();
  }
  if (!std::isfinite(t.total)) return reject("objective is not finite at the equilibrium");
  I.accepted = I.model.state();
  I.accepted_rest = L;
  I.accepted_p = p;
  I.accepted_tolerance = I.opt.equilibrium.gradient_tolerance;
  ++I.accepted_version;
  I.note_newton_factor();
  if (reason) reason->clear();
  return t;
}

void HeightOptimizer::remember_best() {
  impl_->best = impl_->accepted;
  impl_->best_rest = impl_->accepted_rest;
  impl_->best_p = impl_->accepted_p;
  impl_->best_tolerance = impl_->accepted_tolerance;
}

void HeightOptimizer::set_simulation_attraction(double weight) {
  Impl& I = *impl_;
  UMBRELLA_REQUIRE(std::isfinite(weight) && weight > 0, "optimize: attraction weight must be > 0, got ",
                   weight);
  auto* attraction = I.problem->find<simulate::AttractionTerm>();
  UMBRELLA_REQUIRE(attraction != nullptr, "optimize: the simulation scene has no attraction term");
  attraction->set_weight(weight);
  I.model.set_state(I.accepted);
  I.apply_rest_lengths(I.accepted_rest);
  const simulate::NewtonReport r = I.solve_scene_change();
  if (!r.converged)
    throw SolverError(str_cat("optimize: re-solving with attraction ", weight, " failed: ", r.reason));
  I.accept_current_state();
  remember_best();
}

void HeightOptimizer::set_fit_power(double power, double weight) {
  Impl& I = *impl_;
  UMBRELLA_REQUIRE(std::isfinite(weight) && weight > 0, "optimize: fit weight must be > 0, got ", weight);
  I.fit->set_surface_power(power, I.opt.fit_power_reference * fit_l0());
  I.fit->set_weight(weight);
  I.fit_power = power;
}

double HeightOptimizer::fit_power() const {
  return impl_->fit_power;
}

void HeightOptimizer::set_equilibrium_tolerance(double tolerance) {
  UMBRELLA_REQUIRE(std::isfinite(tolerance) && tolerance > 0 && tolerance < 1,
                   "optimize: the equilibrium tolerance must lie in (0, 1), got ", tolerance);
  Impl& I = *impl_;
  I.opt.equilibrium.gradient_tolerance = tolerance;
  if (tolerance >= I.accepted_tolerance) return;
  // A tighter tolerance re-solves the accepted equilibrium to it, with the budget of a scene change
  // (as set_simulation_attraction): on the reference saddle at attraction 1e-5 the polish's first
  // re-solve from a state converged to 1e-4 creeps along the soft mode for more than 200 iterations.
  I.model.set_state(I.accepted);
  I.apply_rest_lengths(I.accepted_rest);
  const simulate::NewtonReport r = I.solve_scene_change();
  if (!r.converged) {
    I.model.set_state(I.accepted);
    throw SolverError(
        str_cat("optimize: re-solving the accepted equilibrium to |g| < ", tolerance, " failed: ", r.reason));
  }
  I.accept_current_state();
  remember_best();
}

double HeightOptimizer::equilibrium_tolerance() const {
  return impl_->opt.equilibrium.gradient_tolerance;
}

double HeightOptimizer::simulation_attraction() const {
  const auto* attraction = impl_->problem->find<simulate::AttractionTerm>();
  return attraction ? attraction->weight() : 0.0;
}

VectorXd HeightOptimizer::parameters() const {
  return impl_->accepted_p.size() ? impl_->accepted_p : impl_->p0;
}

void HeightOptimizer::set_tracked_state(const VectorXd& p, const simulate::ModelState& state) {
  Impl& I = *impl_;
  const VectorXd L = segment_rest_lengths(p);
  UMBRELLA_REQUIRE(p.allFinite() && L.minCoeff() > 0,
                   "optimize: the heights of the tracked state are invalid");
  I.model.set_state(state);  // throws InvalidInput when the state is not of this model
  I.apply_rest_lengths(L);
  I.model.reset_parametrization();
  const simulate::NewtonReport r = I.solve_scene_change();
  if (!r.converged) {
    I.model.set_state(I.accepted);
    I.apply_rest_lengths(I.accepted_rest);
    throw SolverError(str_cat("optimize: the new tracked equilibrium did not settle: ", r.reason));
  }
  I.accepted_rest = L;
  I.accepted_p = p;
  I.accept_current_state();
  remember_best();
}

void HeightOptimizer::restore_best() {
  Impl& I = *impl_;
  if (I.best_rest.size() == 0) return;
  I.accepted = I.best;
  I.accepted_rest = I.best_rest;
  I.accepted_p = I.best_p;
  I.accepted_tolerance = I.best_tolerance;
  ++I.accepted_version;
  I.model.set_state(I.accepted);
  I.apply_rest_lengths(I.accepted_rest);
}

VectorXd HeightOptimizer::elastic_parameter_gradient() const {
  return to_parameter_gradient(impl_->model.elastic_energy_rest_length_gradient());
}

VectorXd HeightOptimizer::hessian_vector_product(const VectorXd& dp) {
  Impl& I = *impl_;
  simulate::Model& m = I.model;
  UMBRELLA_REQUIRE(dp.size() == I.nvars, "optimize: expected ", I.nvars, " variables, got ", dp.size());
  I.factorize_at_accepted();  // leaves the model at the accepted state and rest lengths
  const int n = m.num_dofs();
  const std::vector<bool>& fixed = I.factor_fixed;
  auto zero_fixed = [&](VectorXd v) {
    for (int i = 0; i < n; ++i)
      if (fixed[i]) v[i] = 0;
    return v;
  };
  const VectorXd x0 = m.x();
  const VectorXd L0 = I.accepted_rest;
  VectorXd dL = VectorXd::Zero(L0.size());
  for (int s = 0; s < dL.size(); ++s)
    if (I.var_of_segment[s] >= 0) dL[s] = dp[I.var_of_segment[s]];  // dL_s/dp_v = 1

  // ∂J/∂x (the adjoint right-hand side) and H·v for the simulation scene at the model's (x, L).
  auto objective_x_gradient = [&]() {
    VectorXd gE = VectorXd::Zero(n), gT = VectorXd::Zero(n);
    m.elastic_energy(&gE, nullptr);
    I.fit->evaluate(m, &gT, nullptr);
    VectorXd r = (I.opt.energy_weight / I.U0) * gE + gT;
    if (I.force_scale > 0) {
      VectorXd dD;
      I.force->evaluate(m, &dD, nullptr);
      r += I.force_scale * dD;
    }
    return r;
  };
  auto hessian_times = [&](const VectorXd& v) {
    simulate::Triplets trip;
    VectorXd g = VectorXd::Zero(n);
    I.problem->evaluate(&g, &trip);
    SpMat H(n, n);
    H.setFromTriplets(trip.begin(), trip.end());
    const SpMat lower = H.triangularView<Eigen::Lower>();
    return VectorXd(lower.selfadjointView<Eigen::Lower>() * v);
  };
  auto mixed_times = [&](const VectorXd& v) { return I.mixed_rest_length_product(v); };
  // ∂J/∂L at fixed w: the gradient formula of gradient() as a function of (x, L).
  auto parameter_gradient_at_fixed_w = [&](const VectorXd& w) {
    VectorXd seed = VectorXd::Zero(n);
    if (I.force_scale > 0) {
      VectorXd dD;
      I.force->evaluate(m, &dD, &seed);
      seed *= I.force_scale;
    }
    return VectorXd((I.opt.energy_weight / I.U0) * m.elastic_energy_rest_length_gradient() +
                    mixed_times(seed - w));
  };
  auto move_to = [&](double t, const VectorXd& dx) {
    m.set_x(x0 + t * dx);
    I.apply_rest_lengths(L0 + t * dL);
  };

  const VectorXd w = I.solve_with_factor(zero_fixed(objective_x_gradient()));
  // δx = −H⁻¹ (∂²U/∂x∂L) δL; U depends on L only through E_el.
  VectorXd b;
  {
    const double h = 1e-6 / std::max(dL.lpNorm<Eigen::Infinity>(), 1e-300);
    VectorXd gp = VectorXd::Zero(n), gm = VectorXd::Zero(n);
    I.apply_rest_lengths(L0 + h * dL);
    m.elastic_energy(&gp, nullptr);
    I.apply_rest_lengths(L0 - h * dL);
    m.elastic_energy(&gm, nullptr);
    I.apply_rest_lengths(L0);
    b = (gp - gm) / (2 * h);
  }
  const VectorXd dx = -I.solve_with_factor(zero_fixed(b));
  // Directional derivatives along (δx, δL) at fixed w, by central differences.
  const double scale = std::max(dx.lpNorm<Eigen::Infinity>(), dL.lpNorm<Eigen::Infinity>());
  if (!(scale > 0) || !std::isfinite(scale)) return VectorXd::Zero(I.nvars);
  const double eps = 1e-4 / scale;
  move_to(eps, dx);
  const VectorXd Fp = objective_x_gradient() - hessian_times(w);
  const VectorXd Gp = parameter_gradient_at_fixed_w(w);
  move_to(-eps, dx);
  const VectorXd Fm = objective_x_gradient() - hessian_times(w);
  const VectorXd Gm = parameter_gradient_at_fixed_w(w);
  move_to(0, dx);
  const VectorXd dw = I.solve_with_factor(zero_fixed((Fp - Fm) / (2 * eps)));
  const VectorXd HdL = (Gp - Gm) / (2 * eps) - mixed_times(dw);
  return to_parameter_gradient(HdL);
}

VectorXd HeightOptimizer::gradient() {
  Impl& I = *impl_;
  simulate::Model& m = I.model;
  m.set_state(I.accepted);
  m.reset_parametrization();
  const int n = m.num_dofs();
  I.factorize_at_accepted();
  ++I.profile.gradients;
  ScopedTimer timer(I.profile.adjoint_s);
  const std::vector<bool>& fixed = I.factor_fixed;
  // ∂J/∂x = (γ/U0) ∂E/∂x + ∂T/∂x (closest points re-projected: envelope theorem, §2.6).
  VectorXd gE = VectorXd::Zero(n), gT = VectorXd::Zero(n);
  m.elastic_energy(&gE, nullptr);
  I.fit->evaluate(m, &gT, nullptr);
  VectorXd dJdx = (I.opt.energy_weight / I.U0) * gE + gT;
  // D̂ depends on x through ∇E_el and the plate normals, and on L through ∇E_el: seed s.
  VectorXd force_seed = VectorXd::Zero(n);
  if (I.force_scale > 0) {
    VectorXd dD;
    I.force->evaluate(m, &dD, &force_seed);
    dJdx += I.force_scale * dD;
    force_seed *= I.force_scale;
  }
  for (int i = 0; i < n; ++i)
    if (fixed[i]) dJdx[i] = 0;
  const VectorXd w = I.solve_with_factor(dJdx);

  // ∂J/∂L explicit part: (γ/U0) ∂E/∂L at fixed x (the fit term does not depend on p), plus
  // D̂'s (∂²E/∂L∂x)·s; the adjoint part is −(∂²U/∂L∂x)·w. U depends on p only through E_el, so
  // both are one mixed product (∂²E/∂L∂x)·v with v = ι/l0²·s − w.
  VectorXd dJdL = (I.opt.energy_weight / I.U0) * m.elastic_energy_rest_length_gradient();
  dJdL += I.mixed_rest_length_product(force_seed - w);
  return to_parameter_gradient(dJdL);
}

}  // namespace umbrella::design
