#include "umbrella/simulate/newton.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <spdlog/spdlog.h>

#include "sparse_system.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {

void NewtonOptions::validate() const {
  UMBRELLA_REQUIRE(max_iterations >= 0, "newton: max_iterations must be >= 0");
  UMBRELLA_REQUIRE(gradient_tolerance > 0 && std::isfinite(gradient_tolerance),
                   "newton: gradient tolerance must be > 0");
  UMBRELLA_REQUIRE(energy_increase_limit > 1, "newton: the energy-increase limit must be > 1, got ",
                   energy_increase_limit);
  UMBRELLA_REQUIRE(beta > 0, "newton: beta must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(curvilinear_shift) && curvilinear_shift >= 0 && curvilinear_shift <= 1,
                   "newton: the curvilinear shift must lie in [0, 1], got ", curvilinear_shift);
  UMBRELLA_REQUIRE(curvilinear_refresh >= 1 && curvilinear_refresh <= 1000,
                   "newton: the curvilinear refresh must lie in [1, 1000], got ", curvilinear_refresh);
  UMBRELLA_REQUIRE(nonmonotone_window >= 1 && nonmonotone_window <= 100,
                   "newton: the non-monotone line-search window must lie in [1, 100], got ",
                   nonmonotone_window);
}

namespace {
using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;
using detail::max_abs_row_sum;
using detail::PermutedCholesky;
using detail::symmetric_product;
double seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

}  // namespace

struct NewtonWorkspace::Impl {
  const Problem* problem = nullptr;
  int dofs = -1;
  // LLᵀ factorisation of the Hessian, assembled in CHOLMOD's fill-reducing order (sparse_system.hpp).
  // CHOLMOD chooses simplicial or supernodal by its own flop/nonzero rule: the rod Hessians are so
  // sparse (flops/nnz(L) ≈ 20, below CHOLMOD's switch at 40) that a forced supernodal
  // factorisation is 5-8× slower than the simplicial one on this machine (bench_cost_growth).
  PermutedCholesky chol;
  int analyzed_version = -1;  // the assembler's pattern version the analysis belongs to
  // The last solve (NewtonWorkspace::last_solve_id): converged with `chol` holding the unshifted
  // Hessian at the returned iterate, with these fixed variables.
  long solve_id = 0;
  bool final_factor = false;
  std::vector<bool> final_fixed;
  detail::PermutedAssembler assembler;
  Triplets trip, metric_trip;          // kept between iterations and solves: their capacity is reused
  detail::FixedEntries fixed_entries;  // the fixed rows' entries of the assembled pattern
  // The low-pass filter H + κ s M of the curvilinear correction (same pattern as the Hessian).
  PermutedCholesky filter;
  int filter_analyzed_version = -1;
  bool filter_valid = false;
  int filter_age = 0;  // iterations since the filter was factorised
  SpMat filter_matrix;

  /// Refactorises the filter H + c M when it is older than `refresh` iterations (or belongs to
  /// another pattern); returns whether a positive definite filter is available.
  bool refresh_filter(const SpMat& H, const SpMat& M, double c, int refresh) {
    if (filter_analyzed_version != analyzed_version) {
      filter_matrix = H;
      filter.analyze(filter_matrix, assembler.pattern());
      filter_analyzed_version = analyzed_version;
      filter_valid = false;
    }
    if (filter_valid && ++filter_age < refresh) return true;
    const double* h = H.valuePtr();
    const double* mv = M.valuePtr();
    double* kv = filter_matrix.valuePtr();
    for (Eigen::Index i = 0; i < H.nonZeros(); ++i) kv[i] = h[i] + c * mv[i];
    filter_valid = filter.factorize(filter_matrix);
    filter_age = 0;
    return filter_valid;
  }
};

NewtonWorkspace::NewtonWorkspace() : impl_(std::make_unique<Impl>()) {}
NewtonWorkspace::~NewtonWorkspace() = default;
void NewtonWorkspace::reset() {
  impl_ = std::make_unique<Impl>();
}
long NewtonWorkspace::last_solve_id() const {
  return impl_->solve_id;
}
bool NewtonWorkspace::has_final_factor() const {
  return impl_->final_factor;
}
const std::vector<bool>& NewtonWorkspace::final_fixed() const {
  return impl_->final_fixed;
}
Eigen::VectorXd NewtonWorkspace::solve_with_final_factor(const Eigen::VectorXd& b) {
  UMBRELLA_REQUIRE_AS(SolverError, impl_->final_factor,
                      "newton: no factorisation of the last solve's final Hessian to solve with");
  const std::vector<bool>& fixed = impl_->final_fixed;
  Eigen::VectorXd rhs = b;
  for (Eigen::Index i = 0; i < rhs.size(); ++i)
    if (fixed[i]) rhs[i] = 0;
  Eigen::VectorXd x = impl_->chol.solve(rhs);
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (fixed[i]) x[i] = 0;
  return x;
}

namespace {
long next_solve_id() {
  static std::atomic<long> id{0};
  return ++id;
}
}  // namespace

namespace {
// Lowest eigenpair of H v = λ M v (fixed variables excluded) by inverse iteration with the
// factorisation `chol` holds (of H, or of the shifted H + τM, which has the same eigenvectors
// relative to M): converges to the eigenvector of the smallest eigenvalue. Returns the
// M-normalised vector and its Rayleigh quotient vᵀHv (= λ).
std::pair<Eigen::VectorXd, double> lowest_curvature_mode(PermutedCholesky& chol,
                                                         const detail::PermutedPattern& pat, const SpMat& H,
                                                         const SpMat& Mf, const std::vector<bool>& fixed,
                                                         int iterations = 20) {
  const Eigen::Index n = H.rows();
  Eigen::VectorXd v = Eigen::VectorXd::Random(n);
  for (Eigen::Index i = 0; i < n; ++i)
    if (fixed[i]) v[i] = 0;
  for (int k = 0; k < iterations; ++k) {
    v = chol.solve(symmetric_product(Mf, pat, v));
    for (Eigen::Index i = 0; i < n; ++i)
      if (fixed[i]) v[i] = 0;
    v /= std::sqrt(std::max(v.dot(symmetric_product(Mf, pat, v)), 1e-300));
  }
  return {v, v.dot(symmetric_product(H, pat, v))};
}

// The lowest mode as a report: eigenvalue, its share of the stiffest scale, the energy's rate of
// decrease along it and the joints it moves most.
MechanismReport mechanism_report(const Model& m, PermutedCholesky& chol, const detail::PermutedPattern& pat,
                                 const SpMat& H, const SpMat& Mf, const std::vector<bool>& fixed,
                                 const Eigen::VectorXd& g, double scale) {
  MechanismReport r;
  auto [v, lambda] = lowest_curvature_mode(chol, pat, H, Mf, fixed, 50);
  if (v.dot(g) > 0) v = -v;
  r.eigenvalue = lambda;
  r.relative_eigenvalue = scale > 0 ? std::abs(lambda) / scale : std::abs(lambda);
  r.slope = -g.dot(v);
  std::vector<std::pair<int, double>> motion;
  double largest = 0;
  for (std::size_t j = 0; j < m.joints().size(); ++j) {
    const double d = v.segment<3>(m.joint_position_dof(static_cast<int>(j))).norm();
    motion.emplace_back(static_cast<int>(j), d);
    largest = std::max(largest, d);
  }
  std::sort(motion.begin(), motion.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  for (std::size_t k = 0; k < std::min<std::size_t>(5, motion.size()); ++k)
    r.joints.emplace_back(motion[k].first, largest > 0 ? motion[k].second / largest : 0.0);
  r.mode = std::move(v);
  return r;
}

// The second-order correction of the curvilinear line search (NewtonOptions::curvilinear_shift):
// c = −(H + c_shift M)⁻¹ g(x0 + d) with the fixed rows zeroed; empty when the filter is not
// positive definite or the gradient at the full step is not finite. Leaves the model at x0.
Eigen::VectorXd curvilinear_correction(Problem& problem, NewtonWorkspace::Impl& ws, const SpMat& H,
                                       const SpMat& M, double c_shift, int refresh, const Eigen::VectorXd& x0,
                                       const Eigen::VectorXd& d, const std::vector<bool>& fixed) {
  if (!ws.refresh_filter(H, M, c_shift, refresh)) return {};
  Model& m = problem.model();
  m.set_x(x0 + d);
  Eigen::VectorXd g1 = Eigen::VectorXd::Zero(x0.size());
  problem.evaluate(&g1, nullptr);
  m.set_x(x0);
  for (Eigen::Index i = 0; i < g1.size(); ++i)
    if (fixed[i]) g1[i] = 0;
  if (!g1.allFinite()) return {};
  Eigen::VectorXd c = ws.filter.solve(-g1);
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (fixed[i]) c[i] = 0;
  if (!c.allFinite()) return {};
  return c;
}
}  // namespace

NewtonReport solve_equilibrium(Problem& problem, const NewtonOptions& opt, NewtonWorkspace* workspace) {
  opt.validate();
  std::optional<NewtonWorkspace> own;  // only when the caller passes none
  NewtonWorkspace& wsp = workspace ? *workspace : own.emplace();
  if (wsp.impl().problem != &problem || wsp.impl().dofs != problem.model().num_dofs()) {
    wsp.reset();
    wsp.impl().problem = &problem;
    wsp.impl().dofs = problem.model().num_dofs();
  }
  NewtonWorkspace::Impl* ws = &wsp.impl();
  ws->solve_id = next_solve_id();
  ws->final_factor = false;
  const auto t_start = Clock::now();
  Model& m = problem.model();
  const int n = m.num_dofs();
  NewtonReport rep;
  const double lower = m.terminal_length_lower_bound();
  std::vector<int> length_dofs;
  for (const auto& te : m.terminals()) length_dofs.push_back(te.length_dof);

  auto& chol = ws->chol;
  auto& assembler = ws->assembler;
  Triplets& trip = ws->trip;
  double tau_floor = opt.beta;
  SpMat M;
  {
    Triplets& mt = ws->metric_trip;
    mt.clear();
    // The metric at the solve's starting state (its rotational part depends on the frames).
    m.mass_metric(mt, opt.metric == HessianMetric::Full);
    M.resize(n, n);
    M.setFromTriplets(mt.begin(), mt.end());
  }
  const double normM = max_abs_row_sum(M);
  if (!assembler.contains(M)) assembler.invalidate();  // rebuilt (with M's pattern) at the first assembly
  SpMat M_in_pattern;                                  // this solve's M with the Hessian's pattern
  SpMat K;                                             // H + τ M, same pattern
  int pattern_version = -1;
  SpMat Mfixed;  // M_in_pattern with the fixed rows of the current fixed set (metric() below)
  bool mfixed_valid = false;

  ws->filter_valid = false;  // the filter belongs to the solve's own Hessians
  Eigen::VectorXd g(n);
  for (int it = 0;; ++it) {
    m.reset_parametrization();
    auto ta = Clock::now();
    trip.clear();
    // problem.evaluate(&g, &trip), keeping the rods' elastic energy for the line search's limit.
    g.setZero(n);
    double U = 0, E_el0 = -1;
    for (const auto& term : problem.terms()) {
      const double e = term->evaluate_lower(m, &g, &trip);  // the assembler keeps the lower triangle
      if (dynamic_cast<const RodElasticTerm*>(term.get())) E_el0 = e;
      U += e;
    }
    if (E_el0 < 0) E_el0 = problem.elastic_energy();  // limited even when the rods are not a term
    std::vector<bool> fixed = problem.fixed();
    for (int i = 0; i < n; ++i)
      if (fixed[i]) g[i] = 0;
    // Active bounds: at the bound with the gradient pushing further down.
    for (int d : length_dofs)
      if (m.x()[d] <= lower * (1 + 1e-12) && g[d] > 0) {
        fixed[d] = true;
        g[d] = 0;
      }
    const double gnorm = g.norm();
    rep.energy = U;
    rep.gradient_norm = gnorm;
    rep.energy_history.push_back(U);
    rep.gradient_history.push_back(gnorm);
    if (!std::isfinite(U) || !g.allFinite()) {
      rep.reason = "energy or gradient is not finite at the current iterate";
      break;
    }
    const double t_terms = seconds(ta);
    // H: lower triangle; its pattern includes the metric's, so H + τM shares it.
    SpMat& H = assembler.assemble(trip, M, it == 0);
    const double t_scatter = seconds(ta) - t_terms;
    if (pattern_version != assembler.version()) {
      pattern_version = assembler.version();
      M_in_pattern = assembler.in_pattern(M);
      K = H;
      mfixed_valid = false;
    }
    if (ws->fixed_entries.update(H, assembler.pattern(), assembler.version(), fixed)) mfixed_valid = false;
    ws->fixed_entries.apply(H);
    rep.time_assembly_s += seconds(ta);
    rep.iterations = it;
    if (opt.on_iteration) opt.on_iteration(it, U, gnorm);

    // Factorise, shifting by the metric until positive definite.
    auto tf = Clock::now();
    if (ws->analyzed_version != assembler.version()) {
      chol.analyze(H, assembler.pattern());
      ws->analyzed_version = assembler.version();
    }
    // ‖H‖/‖M‖, the metric's scale in the shift: a pass over every entry of H, taken only when a
    // shift, a mode estimate or the curvilinear correction needs it (most iterations factorise
    // the Hessian unshifted).
    double scale_value = -1;
    auto scale = [&]() {
      if (scale_value < 0) scale_value = normM > 0 ? max_abs_row_sum(H) / normM : 1.0;
      return scale_value;
    };
    double tau = 0;
    bool indefinite = false;
    // The metric with the fixed rows, built when first needed and kept while the fixed set and
    // the pattern stay (a release needs it every iteration, for its curvilinear correction).
    auto metric = [&]() -> const SpMat& {
      if (!mfixed_valid) {
        Mfixed = M_in_pattern;
        ws->fixed_entries.apply(Mfixed);
        mfixed_valid = true;
      }
      return Mfixed;
    };
    for (int tries = 0; tries < 80; ++tries) {
      if (tau > 0) {
        // K = H + τ·scale·M entry by entry (same pattern).
        const double c = tau * scale();
        const double* h = H.valuePtr();
        const double* mv = metric().valuePtr();
        double* kv = K.valuePtr();
        for (Eigen::Index i = 0; i < H.nonZeros(); ++i) kv[i] = h[i] + c * mv[i];
        chol.factorize(K);
      } else {
        chol.factorize(H);
      }
      ++rep.factorizations;
      if (chol.valid()) break;
      indefinite = true;
      tau = std::max(4 * tau, tau_floor);
    }
    rep.time_factorization_s += seconds(tf);
    if (!chol.valid()) {
      rep.reason = str_cat(
          "Hessian could not be made positive definite (finite: ", Eigen::VectorXd(H.coeffs()).allFinite(),
          ", shift ", tau, ", scale ", scale(), ")");
      break;
    }
    if (indefinite) {
      ++rep.indefinite_iterations;
      tau_floor = std::max(0.5 * tau, 1e-10);  // method-notes §2.8: β ← max(τ/2, β_min)
    }
    // Near a stationary point with a failed unshifted factorisation: estimate the most negative
    // curvature of H relative to M by inverse iteration on the shifted (positive definite)
    // matrix, which converges to the eigenvector of H's lowest eigenvalue relative to M. A
    // negative value is a saddle to escape from; a non-negative one means H is positive
    // semidefinite and singular to round-off (e.g. an unactuated umbrella's free mechanism), so
    // the point is a minimum and may converge.
    Eigen::VectorXd escape;
    bool saddle = indefinite;
    if (indefinite && gnorm < 100 * opt.gradient_tolerance) {
      const auto [v, curvature] = lowest_curvature_mode(chol, assembler.pattern(), H, metric(), fixed);
      spdlog::trace("newton {}: lowest curvature {:.3e} (relative to the metric scale: {:.3e})", it,
                    curvature, curvature / scale());
      saddle = curvature < 0;
      if (saddle) escape = v.dot(g) > 0 ? Eigen::VectorXd(-v) : v;
    }
    if (gnorm < opt.gradient_tolerance && !saddle) {
      rep.converged = true;
      ws->final_factor = !indefinite;  // chol holds H itself at this iterate
      if (ws->final_factor) ws->final_fixed = fixed;
      rep.reason =
          indefinite ? "gradient norm below tolerance (Hessian singular to round-off, no negative curvature)"
                     : "gradient norm below tolerance";
      break;
    }
    // A solve that has stalled for a whole window may be a mechanism rather than a slow valley:
    // then its lowest stiffness is zero and no number of iterations will converge it.
    if (opt.stall_window > 0 && it >= 2 * opt.stall_window && it % opt.stall_window == 0) {
      const auto& gh = rep.gradient_history;
      const double recent = *std::min_element(gh.end() - opt.stall_window, gh.end());
      const double before = *std::min_element(gh.begin(), gh.end() - opt.stall_window);
      if (recent > 0.1 * before) {
        MechanismReport mech = mechanism_report(m, chol, assembler.pattern(), H, metric(), fixed, g, scale());
        spdlog::debug(
            "newton {}: stalled (|g| {:.3e} after {:.3e}); lowest stiffness {:.3e} (relative {:.2e})", it,
            recent, before, mech.eigenvalue, mech.relative_eigenvalue);
        if (mech.relative_eigenvalue < opt.mechanism_threshold) {
          mech.detected = true;
          rep.reason =
              str_cat("mechanism: a zero-stiffness mode (eigenvalue ", mech.eigenvalue, ", relative ",
                      mech.relative_eigenvalue, "; energy decrease rate along it ", mech.slope,
                      "; largest motion at joint ", mech.joints.empty() ? -1 : mech.joints.front().first,
                      ") - the structure is not held in that direction");
          rep.mechanism = std::move(mech);
          break;
        }
      }
    }
    if (it >= opt.max_iterations) {
      rep.reason = "iteration limit reached";
      break;
    }
    Eigen::VectorXd dir = chol.solve(-g);
    for (int i = 0; i < n; ++i)
      if (fixed[i]) dir[i] = 0;
    if (escape.size() > 0 && opt.negative_curvature_escape) {
      dir += 1e-2 * m.min_rest_edge_length() / std::max(escape.lpNorm<Eigen::Infinity>(), 1e-300) * escape;
      ++rep.negative_curvature_steps;
    }

    // Energy-limited backtracking line search (Armijo), along the line or the corrected parabola.
    const auto tl = Clock::now();
    const Eigen::VectorXd x0 = m.x();
    const double limit = opt.energy_increase_limit * std::max(E_el0, 1e-300);
    Eigen::VectorXd xt(n);
    const Eigen::VectorXd correction =
        (opt.curvilinear_shift > 0 && !indefinite && escape.size() == 0)
            ? curvilinear_correction(problem, *ws, H, metric(), opt.curvilinear_shift * scale(),
                                     opt.curvilinear_refresh, x0, dir, fixed)
            : Eigen::VectorXd();
    auto place = [&](double step, bool curved) {
      xt = x0 + step * dir;
      if (curved && correction.size() > 0) xt += (step * step) * correction;
      for (int d : length_dofs) xt[d] = std::max(xt[d], lower);
      m.set_x(xt);
    };
    auto trial_energy = [&](double step, bool curved = true) {
      place(step, curved);
      // The rods' energy is evaluated once and serves both the limit and the total.
      const double E_el = problem.elastic_energy();
      if (E_el > limit && E_el0 > 0) return std::numeric_limits<double>::infinity();
      double Ut = 0;
      for (const auto& term : problem.terms())
        Ut += dynamic_cast<const RodElasticTerm*>(term.get()) ? E_el : term->evaluate(m, nullptr, nullptr);
      return Ut;
    };
    const double slope = g.dot(dir);
    // Armijo's reference energy: the current one, or (non-monotone) the largest of the last
    // `nonmonotone_window` iterates, which lets a full Newton step through a narrow valley
    // where the monotone rule would halve it (the full/half alternation of a deployment's
    // opening). The energy limit above still rejects steps that jump to another branch.
    const int window = std::min<int>(opt.nonmonotone_window, static_cast<int>(rep.energy_history.size()));
    const double U_ref = *std::max_element(rep.energy_history.end() - window, rep.energy_history.end());
    double step = 1.0;
    bool accepted = false;
    // Round-off regime: when the decrease a full step predicts (−g·d) is below the precision of
    // the energy, the energy cannot tell a good step from a bad one (the remaining gradient lies
    // in stiff directions, e.g. a plate's stretching). Accept the full Newton step there when it
    // reduces the gradient norm, the quantity the convergence test measures.
    const double predicted = -slope;
    const double energy_precision = 64 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(U));
    const bool below_precision = !indefinite && predicted >= 0 && predicted < energy_precision;
    if (below_precision && std::isfinite(trial_energy(1.0, false))) {
      Eigen::VectorXd g1 = Eigen::VectorXd::Zero(n);
      problem.evaluate(&g1, nullptr);
      for (int i = 0; i < n; ++i)
        if (fixed[i]) g1[i] = 0;
      accepted = g1.allFinite() && g1.norm() < gnorm;
      if (!accepted) m.set_x(x0);
    }
    // Backtracking. With a correction both paths are tried at every step length and the one with
    // the lower energy is taken when it satisfies Armijo: the parabola wins along curved valleys,
    // the line where the correction overshoots (thin beams: the stretch stiffness is 36x larger
    // at t = 0.5 mm, and the filtered correction can push the wrong way).
    auto armijo_ok = [&](double Ut, double t) {
      return std::isfinite(Ut) && Ut <= U_ref + opt.armijo * t * std::min(slope, 0.0);
    };
    for (int ls = 0; ls < opt.max_line_search_steps && !accepted; ++ls) {
      // The line first, then the parabola, which leaves the model on the parabola: the winner is
      // then placed without evaluating its energy again (the model's state is x alone).
      const double U_line = trial_energy(step, false);
      const double U_curve =
          correction.size() > 0 ? trial_energy(step) : std::numeric_limits<double>::infinity();
      const bool curve_wins = armijo_ok(U_curve, step) && !(U_line < U_curve);
      if (curve_wins) {
        ++rep.curvilinear_steps;
        accepted = true;
      } else if (armijo_ok(U_line, step)) {
        if (correction.size() > 0) place(step, false);  // back onto the line
        accepted = true;
      } else {
        step *= 0.5;
      }
    }
    if (!accepted) {
      // Fall back to a gradient step (scaled by the metric's diagonal).
      dir = -g;
      step = 1e-2 * m.min_rest_edge_length() / std::max(g.lpNorm<Eigen::Infinity>(), 1e-300);
      for (int ls = 0; ls < opt.max_line_search_steps; ++ls) {
        const double Ut = trial_energy(step, false);
        if (std::isfinite(Ut) && Ut < U) {
          accepted = true;
          break;
        }
        step *= 0.5;
      }
    }
    // Where an iteration's time goes: terms (values, gradients, Hessian triplets), triplets into
    // the matrix, factorisation + solve + line search, line search alone.
    spdlog::trace(
        "newton {}: U {:.6e} E_el {:.3e} |g| {:.3e} step {:.3e} shift {:.2e} accepted {} | ms: terms "
        "{:.2f} scatter {:.2f} factor+ {:.2f} line search {:.2f}",
        it, U, E_el0, gnorm, step, tau, accepted, 1e3 * t_terms, 1e3 * t_scatter, 1e3 * seconds(tf),
        1e3 * seconds(tl));
    if (!accepted) {
      m.set_x(x0);
      // Near the tolerance the energy decrease the Newton step predicts (−g·d) can fall below the
      // precision of the energy itself: no trial can then show a decrease, though the state is as
      // stationary as double precision allows. Call that converged (and say so) when the gradient
      // is within a small factor of the tolerance; otherwise it is a genuine failure.
      if (below_precision && gnorm < 100 * opt.gradient_tolerance) {
        rep.converged = true;
        rep.reason = str_cat("stationary to round-off (|g| = ", gnorm, ", predicted decrease ", predicted,
                             " below the energy's precision ", energy_precision, ")");
        break;
      }
      rep.reason = "line search failed to decrease the energy";
      break;
    }
  }
  m.reset_parametrization();
  rep.time_total_s = seconds(t_start);
  return rep;
}

}  // namespace umbrella::simulate
