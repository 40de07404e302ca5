#include "umbrella/design/optimization.hpp"

#include <spdlog/spdlog.h>
#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlopt.hpp>
#include <tuple>

#include "umbrella/core/error.hpp"

namespace umbrella::design {

using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

const char* to_string(OptimizationAlgorithm a) {
  switch (a) {
    case OptimizationAlgorithm::Lbfgs:
      return "lbfgs";
    case OptimizationAlgorithm::Mma:
      return "mma";
    case OptimizationAlgorithm::Slsqp:
      return "slsqp";
    case OptimizationAlgorithm::TNewton:
      return "tnewton";
    case OptimizationAlgorithm::NewtonCg:
      return "newton-cg";
  }
  return "?";
}

OptimizationAlgorithm optimization_algorithm_from_string(const std::string& s) {
  for (auto a : {OptimizationAlgorithm::Lbfgs, OptimizationAlgorithm::Mma, OptimizationAlgorithm::Slsqp,
                 OptimizationAlgorithm::TNewton, OptimizationAlgorithm::NewtonCg})
    if (s == to_string(a)) return a;
  throw InvalidInput(str_cat("--algorithm: \"", s, "\" is not one of lbfgs, mma, slsqp, tnewton, newton-cg"));
}

simulate::NewtonOptions OptimizationOptions::default_equilibrium() {
  simulate::NewtonOptions n;
  n.max_iterations = 50;  // method-notes §3.5: design evaluations allow 50 iterations
  n.energy_increase_limit = 2.5;
  n.gradient_tolerance = 1e-8;
  return n;
}

void OptimizationOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(energy_weight) && energy_weight >= 0,
                   "optimize: energy weight must be >= 0, got ", energy_weight);
  UMBRELLA_REQUIRE(std::isfinite(fit_weight) && fit_weight >= 0, "optimize: fit weight must be >= 0, got ",
                   fit_weight);
  UMBRELLA_REQUIRE(std::isfinite(force_weight) && force_weight >= 0,
                   "optimize: force weight must be >= 0, got ", force_weight);
  UMBRELLA_REQUIRE(std::isfinite(force_normal_weight) && force_normal_weight >= 0 &&
                       std::isfinite(force_tangential_weight) && force_tangential_weight >= 0 &&
                       std::isfinite(force_torque_weight) && force_torque_weight >= 0,
                   "optimize: the force term's normal, tangential and torque weights must be >= 0");
  UMBRELLA_REQUIRE(std::isnan(force_threshold_n) || std::isfinite(force_threshold_n),
                   "optimize: the force threshold must be finite (or NaN for automatic)");
  UMBRELLA_REQUIRE(energy_weight > 0 || fit_weight > 0 || force_weight > 0,
                   "optimize: every objective term is switched off");
  UMBRELLA_REQUIRE(fit_rest_share >= 0 && fit_rest_share <= 1, "optimize: fit jp must lie in [0, 1]");
  UMBRELLA_REQUIRE(simulation_rest_share >= 0 && simulation_rest_share <= 1,
                   "optimize: simulation jp must lie in [0, 1]");
  UMBRELLA_REQUIRE(std::isfinite(simulation_attraction) && simulation_attraction > 0,
                   "optimize: simulation attraction must be > 0 (it fixes the rigid motion), got ",
                   simulation_attraction);
  UMBRELLA_REQUIRE(std::isfinite(max_height_step), "optimize: max_height_step must be finite");
  for (double w : attraction_schedule)
    UMBRELLA_REQUIRE(std::isfinite(w) && w > 0, "optimize: attraction schedule weights must be > 0, got ", w);
  UMBRELLA_REQUIRE(std::isfinite(trust_radius) && trust_radius > 0, "optimize: trust_radius must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(gradient_tolerance) && gradient_tolerance >= 0,
                   "optimize: gradient_tolerance must be >= 0");
  UMBRELLA_REQUIRE(max_restarts >= 0 && max_restarts <= 1000, "optimize: max_restarts must lie in [0, 1000]");
  UMBRELLA_REQUIRE(max_iterations >= 1 && max_iterations <= 100000,
                   "optimize: --max-iters must lie in [1, 100000], got ", max_iterations);
  UMBRELLA_REQUIRE(relative_objective_tolerance >= 0 && relative_parameter_tolerance >= 0,
                   "optimize: tolerances must be >= 0");
  equilibrium.validate();
}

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
  std::unique_ptr<Eigen::CholmodDecomposition<SpMat, Eigen::Lower>> factor;
  std::vector<bool> factor_fixed;
  int predictions_used = 0, predictions_tried = 0;
  int solves = 0, newton_iterations = 0;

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

  // H = ∂²U/∂x² of the simulation scene at the accepted x* (paper §5.2.4), fixed and active-bound
  // variables removed, factorised once per accepted state.
  void factorize_at_accepted() {
    if (factor && factor_version == accepted_version) return;
    model.set_state(accepted);
    apply_rest_lengths(accepted_rest);
    model.reset_parametrization();
    const int n = model.num_dofs();
    VectorXd gU = VectorXd::Zero(n);
    simulate::Triplets trip;
    problem->evaluate(&gU, &trip);
    factor_fixed = fixed_variables(gU);
    SpMat H(n, n);
    H.setFromTriplets(trip.begin(), trip.end());
    SpMat M(n, n);
    {
      simulate::Triplets mt;
      model.mass_metric(mt);
      M.setFromTriplets(mt.begin(), mt.end());
    }
    H += 0.0 * M;  // share the metric's pattern so a shifted matrix has the same structure
    apply_fixed(H, factor_fixed);
    apply_fixed(M, factor_fixed);
    // CHOLMOD picks simplicial or supernodal itself (as in the Newton solver: the rod Hessians are
    // too sparse for a supernodal factorisation to pay); LLᵀ, so an indefinite H fails.
    factor = std::make_unique<Eigen::CholmodDecomposition<SpMat, Eigen::Lower>>();
    factor->setMode(Eigen::CholmodAuto);
    factor->cholmod().final_asis = 0;
    factor->cholmod().final_ll = 1;
    factor->cholmod().print = 0;
    factor->analyzePattern(H);
    factor->factorize(H);
    double tau = 0;
    const double scale = max_row_sum(H) / std::max(max_row_sum(M), 1e-300);
    for (int tries = 0; factor->info() != Eigen::Success && tries < 60; ++tries) {
      // Indefinite at x*: shift by the metric (the adjoint is then only approximate; logged).
      tau = tau == 0 ? 1e-10 : 4 * tau;
      factor->factorize(SpMat(H + (tau * scale) * M));
    }
    if (factor->info() != Eigen::Success) {
      factor.reset();
      throw SolverError("optimize: the equilibrium Hessian could not be factorised");
    }
    if (tau > 0)
      spdlog::warn("optimize: equilibrium Hessian indefinite, adjoint solved with metric shift {:.2e}", tau);
    factor_version = accepted_version;
  }

  // First-order prediction of the equilibrium for new rest lengths L (method-notes §3.5): from
  // g(x*, L_acc) = 0, δx = −H⁻¹ (∂²E/∂x∂L) δL. The mixed product is a central difference of ∇E
  // over L along δL (exact to O(h²)). Kept only when it lowers the energy, as the authors do;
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
    const VectorXd dx = -factor->solve(rhs);
    if (!dx.allFinite()) return;
    const double U_start = problem->energy();
    VectorXd x = model.x() + dx;
    const double lo = model.terminal_length_lower_bound();
    for (const auto& te : model.terminals()) x[te.length_dof] = std::max(x[te.length_dof], lo);
    model.set_x(x);
    const double U_pred = problem->energy();
    if (std::isfinite(U_pred) && U_pred < U_start) {
      model.reset_parametrization();
      ++predictions_used;
    } else {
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

simulate::Deviation HeightOptimizer::deviation() const {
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
  auto reject = [&](const std::string& why) {
    I.model.set_state(I.accepted);
    I.apply_rest_lengths(I.accepted_rest);
    if (reason) *reason = why;
    return ObjectiveTerms{};
  };
  if (!p.allFinite()) return reject("non-finite heights");
  const VectorXd L = segment_rest_lengths(p);
  if (L.minCoeff() <= 0) return reject("an arm rest length would be <= 0");
  if (I.opt.max_height_step > 0 && I.accepted_p.size() == p.size()) {
    const double step = (p - I.accepted_p).lpNorm<Eigen::Infinity>();
    const double limit = I.opt.max_height_step * I.model.design().params.min_height / I.model.length_scale();
    if (step > limit)
      return reject(str_cat("trial step of ", step * I.model.length_scale(), " mm exceeds the limit of ",
                            limit * I.model.length_scale(), " mm (max_height_step)"));
  }
  // Warm start from the last accepted equilibrium, moved by the first-order prediction of the
  // equilibrium change (method-notes §3.5) when that lowers the energy.
  I.model.set_state(I.accepted);
  I.apply_rest_lengths(L);
  I.predict_equilibrium(L);
  const simulate::NewtonReport r =
      simulate::solve_equilibrium(*I.problem, I.opt.equilibrium, I.newton_workspace.get());
  ++I.solves;
  I.newton_iterations += r.iterations;
  if (!r.converged) return reject("equilibrium failed: " + r.reason);
  I.model.reset_parametrization();
  const ObjectiveTerms t = I.terms();
  if (!std::isfinite(t.total)) return reject("objective is not finite at the equilibrium");
  I.accepted = I.model.state();
  I.accepted_rest = L;
  I.accepted_p = p;
  ++I.accepted_version;
  if (reason) reason->clear();
  return t;
}

void HeightOptimizer::remember_best() {
  impl_->best = impl_->accepted;
  impl_->best_rest = impl_->accepted_rest;
  impl_->best_p = impl_->accepted_p;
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
  simulate::NewtonOptions newton = I.opt.equilibrium;
  newton.max_iterations = std::max(newton.max_iterations, 600);
  const simulate::NewtonReport r = simulate::solve_equilibrium(*I.problem, newton, I.newton_workspace.get());
  ++I.solves;
  I.newton_iterations += r.iterations;
  if (!r.converged)
    throw SolverError(str_cat("optimize: re-solving with attraction ", weight, " failed: ", r.reason));
  I.model.reset_parametrization();
  I.accepted = I.model.state();
  ++I.accepted_version;
  remember_best();
}

double HeightOptimizer::simulation_attraction() const {
  const auto* attraction = impl_->problem->find<simulate::AttractionTerm>();
  return attraction ? attraction->weight() : 0.0;
}

void HeightOptimizer::restore_best() {
  Impl& I = *impl_;
  if (I.best_rest.size() == 0) return;
  I.accepted = I.best;
  I.accepted_rest = I.best_rest;
  I.accepted_p = I.best_p;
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

  const VectorXd w = I.factor->solve(zero_fixed(objective_x_gradient()));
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
  const VectorXd dx = -I.factor->solve(zero_fixed(b));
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
  const VectorXd dw = I.factor->solve(zero_fixed((Fp - Fm) / (2 * eps)));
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
  const VectorXd w = I.factor->solve(dJdx);

  // ∂J/∂L explicit part: (γ/U0) ∂E/∂L at fixed x (the fit term does not depend on p), plus
  // D̂'s (∂²E/∂L∂x)·s; the adjoint part is −(∂²U/∂L∂x)·w. U depends on p only through E_el, so
  // both are one mixed product (∂²E/∂L∂x)·v with v = ι/l0²·s − w.
  VectorXd dJdL = (I.opt.energy_weight / I.U0) * m.elastic_energy_rest_length_gradient();
  dJdL += I.mixed_rest_length_product(force_seed - w);
  return to_parameter_gradient(dJdL);
}

namespace {

std::string nlopt_status(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "SUCCESS";
    case nlopt::STOPVAL_REACHED:
      return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED:
      return "FTOL_REACHED";
    case nlopt::XTOL_REACHED:
      return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED:
      return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED:
      return "MAXTIME_REACHED";
    case nlopt::FAILURE:
      return "FAILURE";
    case nlopt::INVALID_ARGS:
      return "INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY:
      return "OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED:
      return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP:
      return "FORCED_STOP";
    default:
      return "UNKNOWN";
  }
}

nlopt::algorithm nlopt_algorithm(OptimizationAlgorithm a) {
  switch (a) {
    case OptimizationAlgorithm::Lbfgs:
      return nlopt::LD_LBFGS;
    case OptimizationAlgorithm::Mma:
      return nlopt::LD_MMA;
    case OptimizationAlgorithm::Slsqp:
      return nlopt::LD_SLSQP;
    case OptimizationAlgorithm::TNewton:
      return nlopt::LD_TNEWTON_PRECOND_RESTART;
    case OptimizationAlgorithm::NewtonCg:
      break;  // our own (newton_cg below), not NLopt
  }
  return nlopt::LD_LBFGS;
}

}  // namespace

namespace {

// Steihaug–Toint truncated CG for min gᵀd + ½dᵀHd, ‖d‖ ≤ Δ, over the free variables (the others
// stay 0). Returns d and H d; stops on negative curvature or the boundary (there: to the sphere).
struct CgResult {
  VectorXd d, Hd;
  int products = 0;
  std::string stop;
};
CgResult steihaug_cg(const std::function<VectorXd(const VectorXd&)>& H, const VectorXd& g,
                     const std::vector<bool>& free, double radius, int max_iterations, double rel_tol) {
  const int n = static_cast<int>(g.size());
  auto mask = [&](VectorXd v) {
    for (int i = 0; i < n; ++i)
      if (!free[i]) v[i] = 0;
    return v;
  };
  CgResult out{VectorXd::Zero(n), VectorXd::Zero(n), 0, "max iterations"};
  VectorXd r = mask(-g), dir = r;
  const double r0 = r.norm();
  if (r0 == 0) {
    out.stop = "zero gradient";
    return out;
  }
  auto to_boundary = [&](const VectorXd& d, const VectorXd& p) {
    // τ ≥ 0 with ‖d + τp‖ = Δ.
    const double a = p.squaredNorm(), b = 2 * d.dot(p), c = d.squaredNorm() - radius * radius;
    return (-b + std::sqrt(std::max(b * b - 4 * a * c, 0.0))) / (2 * a);
  };
  for (int k = 0; k < max_iterations; ++k) {
    const VectorXd Hp = mask(H(dir));
    ++out.products;
    const double curvature = dir.dot(Hp);
    if (curvature <= 0) {
      const double tau = to_boundary(out.d, dir);
      out.d += tau * dir;
      out.Hd += tau * Hp;
      out.stop = "negative curvature";
      return out;
    }
    const double alpha = r.squaredNorm() / curvature;
    if ((out.d + alpha * dir).norm() >= radius) {
      const double tau = to_boundary(out.d, dir);
      out.d += tau * dir;
      out.Hd += tau * Hp;
      out.stop = "trust region boundary";
      return out;
    }
    out.d += alpha * dir;
    out.Hd += alpha * Hp;
    const VectorXd r_new = r - alpha * Hp;
    if (r_new.norm() <= rel_tol * r0) {
      out.stop = "converged";
      return out;
    }
    dir = r_new + (r_new.squaredNorm() / r.squaredNorm()) * dir;
    r = r_new;
  }
  return out;
}

}  // namespace

// Bound-constrained trust-region Newton-CG (the authors' Knitro "active-set + CG" in spirit):
// the variables at their lower bound with the gradient pushing outwards are held; Steihaug CG
// on the others with exact Hessian-vector products (hessian_vector_product); the step is
// projected onto the bounds, and accepted when J decreases by at least 10 % of the model's
// prediction; the radius grows after good steps and shrinks after poor or rejected ones.
void run_newton_cg(HeightOptimizer& hopt, const OptimizationOptions& options, OptimizationReport& rep,
                   VectorXd& p, double& J, VectorXd& g) {
  const VectorXd lower = hopt.lower_bounds();
  const int nv = static_cast<int>(p.size());
  const int max_evaluations =
      options.max_evaluations > 0 ? options.max_evaluations : 5 * options.max_iterations;
  double radius = options.trust_radius * lower.minCoeff();
  int evaluations = 1, products = 0;
  rep.status = "MAX_ITERATIONS";
  std::string why;
  while (rep.iterations < options.max_iterations) {
    std::vector<bool> free(nv, true);
    VectorXd pg = g;  // projected gradient
    for (int i = 0; i < nv; ++i)
      if (p[i] <= lower[i] * (1 + 1e-12) && g[i] > 0) {
        free[i] = false;
        pg[i] = 0;
      }
    if (pg.norm() <= options.gradient_tolerance * std::max(1.0, std::abs(J))) {
      rep.status = "GRADIENT_TOLERANCE";
      break;
    }
    const CgResult cg = steihaug_cg([&](const VectorXd& v) { return hopt.hessian_vector_product(v); }, g,
                                    free, radius, std::max(10, nv), 0.1);
    products += cg.products;
    VectorXd d = (p + cg.d).cwiseMax(lower) - p;
    const bool projected = (d - cg.d).lpNorm<Eigen::Infinity>() > 0;
    VectorXd Hd = cg.Hd;
    if (projected) {
      Hd = hopt.hessian_vector_product(d);
      ++products;
    }
    const double predicted = -(g.dot(d) + 0.5 * d.dot(Hd));
    if (!(predicted > 0)) {
      radius *= 0.25;
      if (radius < 1e-12 * lower.minCoeff()) {
        rep.status = "TRUST_REGION_COLLAPSED";
        break;
      }
      continue;
    }
    if (evaluations >= max_evaluations) {
      rep.status = "MAXEVAL_REACHED";
      break;
    }
    ++evaluations;
    const ObjectiveTerms t = hopt.evaluate(p + d, &why);
    const double actual = std::isfinite(t.total) ? J - t.total : -HUGE_VAL;
    if (!std::isfinite(t.total)) {
      ++rep.rejected_evaluations;
      rep.rejection_reasons.push_back(why);
      spdlog::warn("optimize: newton-cg trial rejected: {}", why);
    }
    const double rho = actual / predicted;
    spdlog::debug("newton-cg: radius {:.3e}, |d| {:.3e}, CG {} ({}), predicted {:.3e}, actual {:.3e}", radius,
                  d.norm(), cg.products, cg.stop, predicted, actual);
    if (rho > 0.1) {
      const double previous = J;
      p += d;
      J = t.total;
      hopt.remember_best();
      g = hopt.gradient();
      ++rep.iterations;
      IterationRecord rec{rep.iterations, evaluations, t, g.norm(), hopt.deviation().max_rel};
      rep.history.push_back(rec);
      if (options.on_iteration) options.on_iteration(rec);
      if (rho > 0.75 && d.norm() > 0.8 * radius) radius *= 2;
      if (std::abs(previous - J) <= options.relative_objective_tolerance * std::abs(J)) {
        rep.status = "FTOL_REACHED";
        break;
      }
    } else {
      hopt.restore_best();  // back to the equilibrium at p (the trial moved the warm start)
      radius = 0.25 * std::min(radius, d.norm());
      if (radius < 1e-12 * lower.minCoeff()) {
        rep.status = "TRUST_REGION_COLLAPSED";
        break;
      }
    }
  }
  rep.success = rep.status != "TRUST_REGION_COLLAPSED";
  rep.evaluations = evaluations;
  rep.hessian_vector_products = products;
}

OptimizationReport run_height_optimization(HeightOptimizer& hopt, const OptimizationOptions& options) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  OptimizationReport rep;
  const int nv = hopt.num_variables();
  const VectorXd lower = hopt.lower_bounds();
  VectorXd p = hopt.initial_parameters();
  const int newton0 = hopt.newton_iterations();

  std::string why;
  rep.before = hopt.evaluate(p, &why);
  if (!std::isfinite(rep.before.total)) throw SolverError("optimize: the initial equilibrium failed: " + why);
  hopt.remember_best();
  VectorXd g = hopt.gradient();
  rep.gradient_norm_before = g.norm();
  VectorXd best_p = p;
  double best_J = rep.before.total;
  {
    IterationRecord rec{0, 1, rep.before, rep.gradient_norm_before, hopt.deviation().max_rel};
    rep.history.push_back(rec);
    if (options.on_iteration) options.on_iteration(rec);
  }

  // Leave the optimizer at the best equilibrium (warm start from it: zero or one Newton step) and
  // complete the report.
  auto finish = [&]() {
    hopt.restore_best();
    rep.after = hopt.evaluate(best_p, &why);
    if (!std::isfinite(rep.after.total))
      throw SolverError("optimize: re-solving the best heights failed: " + why);
    rep.gradient_norm_after = hopt.gradient().norm();
    rep.deviation_after = hopt.deviation();
    std::tie(rep.top_mm, rep.bottom_mm) = hopt.heights_mm(best_p);
    rep.newton_iterations = hopt.newton_iterations() - newton0;
    rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  if (options.algorithm == OptimizationAlgorithm::NewtonCg) {
    double J = best_J;
    run_newton_cg(hopt, options, rep, best_p, J, g);
    best_J = J;
    return finish();
  }
  const int max_evaluations =
      options.max_evaluations > 0 ? options.max_evaluations : 5 * options.max_iterations;
  const double upper = 10 * p.maxCoeff();
  bool hit_max_iterations = false;
  struct Ctx {
    HeightOptimizer* h;
    nlopt::opt* o;
    const OptimizationOptions* options;
    OptimizationReport* rep;
    VectorXd* best_p;
    double* best_J;
    bool* hit_max;
    int evaluations = 1;
    int stage_iterations0 = 0;  // budgets apply per attraction stage
  } ctx{&hopt, nullptr, &options, &rep, &best_p, &best_J, &hit_max_iterations};
  auto objective = [](const std::vector<double>& xv, std::vector<double>& grad, void* data) -> double {
    auto& c = *static_cast<Ctx*>(data);
    const VectorXd x = Eigen::Map<const VectorXd>(xv.data(), static_cast<int>(xv.size()));
    ++c.evaluations;
    std::string reason;
    const ObjectiveTerms t = c.h->evaluate(x, &reason);
    if (!std::isfinite(t.total)) {
      // Rejected: +∞ makes NLopt's line search back off; never accepted as an iterate.
      ++c.rep->rejected_evaluations;
      c.rep->rejection_reasons.push_back(reason);
      spdlog::warn("optimize: evaluation {} rejected: {}", c.evaluations, reason);
      std::fill(grad.begin(), grad.end(), 0.0);
      return HUGE_VAL;
    }
    double gnorm = 0;
    if (!grad.empty()) {
      const VectorXd gp = c.h->gradient();
      std::copy(gp.data(), gp.data() + gp.size(), grad.begin());
      gnorm = gp.norm();
    }
    if (t.total < *c.best_J) {
      *c.best_J = t.total;
      *c.best_p = x;
      c.h->remember_best();
      ++c.rep->iterations;
      IterationRecord rec{c.rep->iterations, c.evaluations, t, gnorm, c.h->deviation().max_rel};
      c.rep->history.push_back(rec);
      if (c.options->on_iteration) c.options->on_iteration(rec);
      if (c.rep->iterations - c.stage_iterations0 >= c.options->max_iterations) {
        *c.hit_max = true;
        c.o->force_stop();
      }
    }
    return t.total;
  };
  // NLopt's L-BFGS ends with FAILURE when a line search cannot decrease J (a gradient that is
  // off where the equilibrium is soft, as on saddles). After progress, restart it from the best
  // point with a fresh memory, at most max_restarts times, within the same budgets.
  for (std::size_t stage = 0; stage <= options.attraction_schedule.size(); ++stage) {
    hit_max_iterations = false;
    ctx.stage_iterations0 = rep.iterations;
    const int stage_evaluations0 = ctx.evaluations;
    if (stage > 0) {
      // Next attraction weight (method-notes §3.6): the best equilibrium re-solved in the new scene.
      hopt.restore_best();
      hopt.set_simulation_attraction(options.attraction_schedule[stage - 1]);
      const ObjectiveTerms t = hopt.evaluate(best_p, &why);
      if (!std::isfinite(t.total)) throw SolverError("optimize: the next attraction stage failed: " + why);
      hopt.remember_best();
      best_J = t.total;
      spdlog::info("optimize: attraction {:g}: J {:.6e}, deviation max {:.4f} %",
                   hopt.simulation_attraction(), t.total, 100 * hopt.deviation().max_rel);
    }
    for (int run = 0;; ++run) {
      const int iterations_before = rep.iterations;
      const double best_before = best_J;
      nlopt::opt o(nlopt_algorithm(options.algorithm), static_cast<unsigned>(nv));
      o.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + nv));
      // No upper bound in the authors' problem; MMA/SLSQP need a finite box, so 10× the largest start.
      o.set_upper_bounds(std::vector<double>(nv, upper));
      o.set_ftol_rel(options.relative_objective_tolerance);
      o.set_xtol_rel(options.relative_parameter_tolerance);
      o.set_maxeval(std::max(1, max_evaluations - (ctx.evaluations - stage_evaluations0)));
      ctx.o = &o;
      o.set_min_objective(objective, &ctx);
      hopt.restore_best();
      std::vector<double> xv(best_p.data(), best_p.data() + nv);
      double fmin = 0;
      try {
        const nlopt::result r = o.optimize(xv, fmin);
        rep.status = nlopt_status(r);
        rep.success = r > 0;
      } catch (const nlopt::forced_stop&) {
        rep.status = hit_max_iterations ? "MAX_ITERATIONS" : "FORCED_STOP";
        rep.success = hit_max_iterations;  // our own stopping rule on accepted iterations
      } catch (const nlopt::roundoff_limited&) {
        rep.status = "ROUNDOFF_LIMITED";  // a failure code of NLopt, reported as such
        rep.success = false;
      } catch (const std::invalid_argument& e) {
        rep.status = std::string("INVALID_ARGS: ") + e.what();
      } catch (const std::bad_alloc&) {
        rep.status = "OUT_OF_MEMORY";
      } catch (const std::runtime_error& e) {
        rep.status = std::string("FAILURE: ") + e.what();
      }
      const bool line_search_failure =
          rep.status == "ROUNDOFF_LIMITED" || rep.status.rfind("FAILURE", 0) == 0;
      const bool progressed = rep.iterations > iterations_before && best_J < best_before;
      if (!line_search_failure || !progressed || run >= options.max_restarts ||
          ctx.evaluations - stage_evaluations0 >= max_evaluations)
        break;
      ++rep.restarts;
      spdlog::info("optimize: NLopt stopped with {} after {} iterations; restart {} from the best point",
                   rep.status, rep.iterations, rep.restarts);
    }
  }
  rep.evaluations = ctx.evaluations;

  return finish();
}

simulate::DeploymentReport release_validation(const HeightOptimizer& opt,
                                              const simulate::DeploymentOptions& deployment,
                                              simulate::Model* released) {
  simulate::Model m = opt.model();  // optimised rest lengths, at the optimised equilibrium
  simulate::DeploymentOptions o = deployment;
  o.mode = simulate::DeploymentMode::Direct;
  o.weights = {1.0};
  o.attraction = opt.simulation_attraction();
  o.attraction_rest_share = opt.options().simulation_rest_share;
  o.from_current_state = true;
  o.final_check = true;
  const simulate::DeploymentReport r = simulate::deploy(m, o);
  if (released) *released = std::move(m);
  return r;
}

core::Design design_with_heights(const core::Design& d, const std::vector<double>& top_mm,
                                 const std::vector<double>& bottom_mm) {
  core::Design out = d;
  core::set_heights(out, top_mm, bottom_mm);
  out.source.kind = "optimize";
  core::validate(out);
  return out;
}

PlateSummary summarize_plate_forces(const std::vector<simulate::PlateForce>& f) {
  PlateSummary s;
  s.min_compressive_force = f.empty() ? 0.0 : std::numeric_limits<double>::infinity();
  for (const auto& p : f) {
    if (p.separation_n > 0) ++s.tensile_count;
    s.min_compressive_force = std::min(s.min_compressive_force, p.compressive_n);
  }
  return s;
}

nlohmann::json deviation_to_json(const simulate::Deviation& d) {
  return {{"max_rel", d.max_rel}, {"mean_rel", d.mean_rel}, {"bbox_diagonal_mm", d.bbox_diagonal_mm}};
}

namespace {
nlohmann::json terms_to_json(const ObjectiveTerms& t) {
  return {{"total", t.total},
          {"energy", t.energy},
          {"fit", t.fit},
          {"force", t.force},
          {"tensile_plates", t.tensile_plates},
          {"elastic_energy_model_units", t.elastic_energy}};
}
}  // namespace

nlohmann::json optimization_report_to_json(const OptimizationReport& r) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& it : r.history)
    h.push_back({{"iteration", it.iteration},
                 {"evaluation", it.evaluations},
                 {"terms", terms_to_json(it.terms)},
                 {"gradient_norm", it.gradient_norm},
                 {"deviation_max_rel", it.deviation_max_rel}});
  return {{"status", r.status},
          {"success", r.success},
          {"iterations", r.iterations},
          {"evaluations", r.evaluations},
          {"rejected_evaluations", r.rejected_evaluations},
          {"restarts", r.restarts},
          {"hessian_vector_products", r.hessian_vector_products},
          {"rejection_reasons", r.rejection_reasons},
          {"newton_iterations", r.newton_iterations},
          {"optimization_time_s", r.wall_time_s},
          {"objective_before", terms_to_json(r.before)},
          {"objective_after", terms_to_json(r.after)},
          {"gradient_norm_before", r.gradient_norm_before},
          {"gradient_norm_after", r.gradient_norm_after},
          {"deviation_after", deviation_to_json(r.deviation_after)},
          {"top_heights_mm", r.top_mm},
          {"bottom_heights_mm", r.bottom_mm},
          {"history", h}};
}

}  // namespace umbrella::design
