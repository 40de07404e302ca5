#include "umbrella/simulate/newton.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <spdlog/spdlog.h>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate {

void NewtonOptions::validate() const {
  UMBRELLA_REQUIRE(max_iterations >= 0, "newton: max_iterations must be >= 0");
  UMBRELLA_REQUIRE(gradient_tolerance > 0 && std::isfinite(gradient_tolerance),
                   "newton: gradient tolerance must be > 0");
  UMBRELLA_REQUIRE(energy_increase_limit > 1, "newton: the energy-increase limit must be > 1, got ",
                   energy_increase_limit);
  UMBRELLA_REQUIRE(beta > 0, "newton: beta must be > 0");
  UMBRELLA_REQUIRE(nonmonotone_window >= 1 && nonmonotone_window <= 100,
                   "newton: the non-monotone line-search window must lie in [1, 100], got ",
                   nonmonotone_window);
}

namespace {
using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;
double seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

// Rows/columns of fixed (and active-bound) variables become identity rows so that the pattern,
// and CHOLMOD's symbolic analysis, stay the same every iteration.
void apply_fixed(SpMat& H, const std::vector<bool>& fixed) {
  for (int k = 0; k < H.outerSize(); ++k)
    for (SpMat::InnerIterator it(H, k); it; ++it)
      if (fixed[it.row()] || fixed[it.col()]) it.valueRef() = (it.row() == it.col()) ? 1.0 : 0.0;
}

// Assembles triplets into a fixed sparsity pattern without sorting: the slot of every triplet is
// found once (binary search in its column) and reused while the triplet sequence keeps its
// structure, which it does because every term emits a structurally fixed list. Only the lower
// triangle is stored (all CHOLMOD reads of a symmetric matrix; it halves the scatter and CHOLMOD's
// permuted transpose). The matrix is kept between iterations, so an assembly is one pass of
// zeroing and one of scattering.
class PatternAssembler {
 public:
  /// `full_check`: compare every triplet's position with the pattern's (the first assembly of a
  /// solve, which may follow another problem's); otherwise a spot check.
  SpMat& assemble(const Triplets& t, const SpMat& extra_pattern, bool full_check = false) {
    if (!matches(t, full_check ? 1 : 97)) {
      rebuild(t, extra_pattern);
      ++version_;
    }
    double* v = H_.valuePtr();
    std::fill(v, v + H_.nonZeros(), 0.0);
    const std::size_t n = lower_.size();
    const int* slot = slot_.data();
    const int* src = lower_.data();
    for (std::size_t k = 0; k < n; ++k) v[slot[k]] += t[src[k]].value();
    return H_;
  }
  /// Incremented whenever the pattern is rebuilt.
  int version() const { return version_; }
  /// Whether the lower triangle of A's pattern lies inside the assembled pattern.
  bool contains(const SpMat& A) const {
    if (H_.rows() != A.rows()) return false;
    for (int k = 0; k < A.outerSize(); ++k)
      for (SpMat::InnerIterator it(A, k); it; ++it)
        if (it.row() >= it.col() && slot_of(static_cast<int>(it.row()), static_cast<int>(it.col())) < 0)
          return false;
    return true;
  }
  /// The next assemble rebuilds the pattern.
  void invalidate() { rows_.clear(); }
  /// A matrix with the assembled pattern holding the lower triangle of A (contains(A) must hold).
  SpMat in_pattern(const SpMat& A) const {
    SpMat R = H_;
    std::fill(R.valuePtr(), R.valuePtr() + R.nonZeros(), 0.0);
    for (int k = 0; k < A.outerSize(); ++k)
      for (SpMat::InnerIterator it(A, k); it; ++it) {
        if (it.row() < it.col()) continue;
        const std::ptrdiff_t s = slot_of(static_cast<int>(it.row()), static_cast<int>(it.col()));
        UMBRELLA_REQUIRE(s >= 0, "newton: a metric entry lies outside the Hessian's pattern");
        R.valuePtr()[s] += it.value();
      }
    return R;
  }
  /// Storage index of entry (row, col), row >= col, in the assembled pattern, or −1.
  std::ptrdiff_t slot_of(int row, int col) const {
    const int* inner = H_.innerIndexPtr();
    const int* b = inner + H_.outerIndexPtr()[col];
    const int* e = inner + H_.outerIndexPtr()[col + 1];
    const int* p = std::lower_bound(b, e, row);
    return p != e && *p == row ? p - inner : -1;
  }

 private:
  bool matches(const Triplets& t, std::size_t stride) const {
    if (t.size() != rows_.size()) return false;
    for (std::size_t k = 0; k < t.size(); k += stride)  // sizes already agree
      if (t[k].row() != rows_[k] || t[k].col() != cols_[k]) return false;
    return true;
  }
  void rebuild(const Triplets& t, const SpMat& extra) {
    const int n = static_cast<int>(extra.rows());
    Triplets ones;
    ones.reserve(t.size() / 2 + extra.nonZeros());
    for (const auto& x : t)
      if (x.row() >= x.col()) ones.emplace_back(x.row(), x.col(), 1.0);
    for (int k = 0; k < extra.outerSize(); ++k)
      for (SpMat::InnerIterator it(extra, k); it; ++it)
        if (it.row() >= it.col()) ones.emplace_back(it.row(), it.col(), 1.0);
    H_.resize(n, n);
    H_.setFromTriplets(ones.begin(), ones.end());
    H_.makeCompressed();
    rows_.resize(t.size());
    cols_.resize(t.size());
    lower_.clear();
    slot_.clear();
    const int* outer = H_.outerIndexPtr();
    const int* inner = H_.innerIndexPtr();
    for (std::size_t k = 0; k < t.size(); ++k) {
      rows_[k] = t[k].row();
      cols_[k] = t[k].col();
      if (rows_[k] < cols_[k]) continue;
      const int* b = inner + outer[cols_[k]];
      const int* e = inner + outer[cols_[k] + 1];
      lower_.push_back(static_cast<int>(k));
      slot_.push_back(static_cast<int>(std::lower_bound(b, e, rows_[k]) - inner));
    }
  }
  SpMat H_;
  std::vector<int> rows_, cols_, lower_, slot_;
  int version_ = 0;
};

// A cheap stand-in for ‖A‖₂ used only to scale the metric shift: the largest row sum of |A|, for
// a symmetric A stored whole or (lower_only) as its lower triangle.
double max_abs_row_sum(const SpMat& A, bool lower_only) {
  Eigen::VectorXd rs = Eigen::VectorXd::Zero(A.rows());
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) {
      rs[it.row()] += std::abs(it.value());
      if (lower_only && it.row() != it.col()) rs[it.col()] += std::abs(it.value());
    }
  return rs.maxCoeff();
}
}  // namespace

struct NewtonWorkspace::Impl {
  const Problem* problem = nullptr;
  int dofs = -1;
  // LLᵀ factorisation (it fails exactly when the matrix is not positive definite, which drives
  // the Hessian modification). CHOLMOD chooses simplicial or supernodal by its own flop/nonzero
  // rule: the rod Hessians are so sparse (flops/nnz(L) ≈ 20, below CHOLMOD's switch at 40) that a
  // forced supernodal factorisation is 5-8× slower than the simplicial one on this machine
  // (bench_cost_growth).
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> chol;
  int analyzed_version = -1;  // the assembler's pattern version the analysis belongs to
  PatternAssembler assembler;
  Triplets trip, metric_trip;  // kept between iterations and solves: their capacity is reused

  Impl() {
    chol.setMode(Eigen::CholmodAuto);
    chol.cholmod().final_asis = 0;  // return LLᵀ, so that an indefinite matrix fails ...
    chol.cholmod().final_ll = 1;    // ... instead of yielding an LDLᵀ with negative pivots
    chol.cholmod().print = 0;       // CHOLMOD would print "not positive definite" for every modified try
  }
};

NewtonWorkspace::NewtonWorkspace() : impl_(std::make_unique<Impl>()) {}
NewtonWorkspace::~NewtonWorkspace() = default;
void NewtonWorkspace::reset() {
  impl_ = std::make_unique<Impl>();
}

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
  const double normM = max_abs_row_sum(M, false);
  if (!assembler.contains(M)) assembler.invalidate();  // rebuilt (with M's pattern) at the first assembly
  SpMat M_in_pattern;                                  // this solve's M with the Hessian's pattern
  SpMat K;                                             // H + τ M, same pattern
  int pattern_version = -1;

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
    }
    apply_fixed(H, fixed);
    rep.time_assembly_s += seconds(ta);
    rep.iterations = it;
    if (opt.on_iteration) opt.on_iteration(it, U, gnorm);

    // Factorise, shifting by the metric until positive definite.
    auto tf = Clock::now();
    if (ws->analyzed_version != assembler.version()) {
      chol.analyzePattern(H);
      ws->analyzed_version = assembler.version();
    }
    const double normH = max_abs_row_sum(H, true);
    const double scale = normM > 0 ? normH / normM : 1.0;
    double tau = 0;
    bool indefinite = false;
    SpMat Mfixed;  // the metric with the fixed rows, when needed
    auto metric = [&]() -> const SpMat& {
      if (Mfixed.nonZeros() == 0) {
        Mfixed = M_in_pattern;
        apply_fixed(Mfixed, fixed);
      }
      return Mfixed;
    };
    for (int tries = 0; tries < 80; ++tries) {
      if (tau > 0) {
        // K = H + τ·scale·M entry by entry (same pattern).
        const double c = tau * scale;
        const double* h = H.valuePtr();
        const double* mv = metric().valuePtr();
        double* kv = K.valuePtr();
        for (Eigen::Index i = 0; i < H.nonZeros(); ++i) kv[i] = h[i] + c * mv[i];
        chol.factorize(K);
      } else {
        chol.factorize(H);
      }
      ++rep.factorizations;
      if (chol.info() == Eigen::Success) break;
      indefinite = true;
      tau = std::max(4 * tau, tau_floor);
    }
    rep.time_factorization_s += seconds(tf);
    if (chol.info() != Eigen::Success) {
      rep.reason = str_cat("Hessian could not be made positive definite (finite: ",
                           Eigen::VectorXd(H.coeffs()).allFinite(), ", shift ", tau, ", scale ", scale, ")");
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
      const SpMat& Mf = metric();
      Eigen::VectorXd v = Eigen::VectorXd::Random(n);
      for (int i = 0; i < n; ++i)
        if (fixed[i]) v[i] = 0;
      for (int k = 0; k < 20; ++k) {
        v = chol.solve(Eigen::VectorXd(Mf.selfadjointView<Eigen::Lower>() * v));
        for (int i = 0; i < n; ++i)
          if (fixed[i]) v[i] = 0;
        v /= std::sqrt(std::max(v.dot(Mf.selfadjointView<Eigen::Lower>() * v), 1e-300));
      }
      const double curvature = v.dot(H.selfadjointView<Eigen::Lower>() * v);
      spdlog::trace("newton {}: lowest curvature {:.3e} (relative to the metric scale: {:.3e})", it,
                    curvature, curvature / scale);
      saddle = curvature < 0;
      if (saddle) escape = v.dot(g) > 0 ? Eigen::VectorXd(-v) : v;
    }
    if (gnorm < opt.gradient_tolerance && !saddle) {
      rep.converged = true;
      rep.reason =
          indefinite ? "gradient norm below tolerance (Hessian singular to round-off, no negative curvature)"
                     : "gradient norm below tolerance";
      break;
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

    // Energy-limited backtracking line search (Armijo).
    const auto tl = Clock::now();
    const Eigen::VectorXd x0 = m.x();
    const double limit = opt.energy_increase_limit * std::max(E_el0, 1e-300);
    Eigen::VectorXd xt(n);
    auto trial_energy = [&](double step) {
      xt = x0 + step * dir;
      for (int d : length_dofs) xt[d] = std::max(xt[d], lower);
      m.set_x(xt);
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
    if (below_precision && std::isfinite(trial_energy(1.0))) {
      Eigen::VectorXd g1 = Eigen::VectorXd::Zero(n);
      problem.evaluate(&g1, nullptr);
      for (int i = 0; i < n; ++i)
        if (fixed[i]) g1[i] = 0;
      accepted = g1.allFinite() && g1.norm() < gnorm;
      if (!accepted) m.set_x(x0);
    }
    for (int ls = 0; ls < opt.max_line_search_steps && !accepted; ++ls) {
      const double Ut = trial_energy(step);
      if (std::isfinite(Ut) && Ut <= U_ref + opt.armijo * step * std::min(slope, 0.0)) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      // Fall back to a gradient step (scaled by the metric's diagonal).
      dir = -g;
      step = 1e-2 * m.min_rest_edge_length() / std::max(g.lpNorm<Eigen::Infinity>(), 1e-300);
      for (int ls = 0; ls < opt.max_line_search_steps; ++ls) {
        const double Ut = trial_energy(step);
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
