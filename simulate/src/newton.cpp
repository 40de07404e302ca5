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
  // The low-pass filter H + κ s M of the curvilinear correction (same pattern as the Hessian).
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> filter;
  int filter_analyzed_version = -1;
  bool filter_valid = false;
  int filter_age = 0;  // iterations since the filter was factorised
  SpMat filter_matrix;

  Impl() {
    chol.setMode(Eigen::CholmodAuto);
    chol.cholmod().final_asis = 0;  // return LLᵀ, so that an indefinite matrix fails ...
    chol.cholmod().final_ll = 1;    // ... instead of yielding an LDLᵀ with negative pivots
    chol.cholmod().print = 0;       // CHOLMOD would print "not positive definite" for every modified try
    filter.setMode(Eigen::CholmodAuto);
    filter.cholmod().final_asis = 0;
    filter.cholmod().final_ll = 1;
    filter.cholmod().print = 0;
  }
  /// Refactorises the filter H + c M when it is older than `refresh` iterations (or belongs to
  /// another pattern); returns whether a positive definite filter is available.
  bool refresh_filter(const SpMat& H, const SpMat& M, double c, int refresh) {
    if (filter_analyzed_version != analyzed_version) {
      filter_matrix = H;
      filter.analyzePattern(filter_matrix);
      filter_analyzed_version = analyzed_version;
      filter_valid = false;
    }
    if (filter_valid && ++filter_age < refresh) return true;
    const double* h = H.valuePtr();
    const double* mv = M.valuePtr();
    double* kv = filter_matrix.valuePtr();
    for (Eigen::Index i = 0; i < H.nonZeros(); ++i) kv[i] = h[i] + c * mv[i];
    filter.factorize(filter_matrix);
    filter_valid = filter.info() == Eigen::Success;
    filter_age = 0;
    return filter_valid;
  }
};

NewtonWorkspace::NewtonWorkspace() : impl_(std::make_unique<Impl>()) {}
NewtonWorkspace::~NewtonWorkspace() = default;
void NewtonWorkspace::reset() {
  impl_ = std::make_unique<Impl>();
}

namespace {
// Lowest eigenpair of H v = λ M v (fixed variables excluded) by inverse iteration with the
// factorisation `chol` holds (of H, or of the shifted H + τM, which has the same eigenvectors
// relative to M): converges to the eigenvector of the smallest eigenvalue. Returns the
// M-normalised vector and its Rayleigh quotient vᵀHv (= λ).
std::pair<Eigen::VectorXd, double> lowest_curvature_mode(
    const Eigen::CholmodDecomposition<SpMat, Eigen::Lower>& chol, const SpMat& H, const SpMat& Mf,
    const std::vector<bool>& fixed, int iterations = 20) {
  const Eigen::Index n = H.rows();
  Eigen::VectorXd v = Eigen::VectorXd::Random(n);
  for (Eigen::Index i = 0; i < n; ++i)
    if (fixed[i]) v[i] = 0;
  for (int k = 0; k < iterations; ++k) {
    v = chol.solve(Eigen::VectorXd(Mf.selfadjointView<Eigen::Lower>() * v));
    for (Eigen::Index i = 0; i < n; ++i)
      if (fixed[i]) v[i] = 0;
    v /= std::sqrt(std::max(v.dot(Mf.selfadjointView<Eigen::Lower>() * v), 1e-300));
  }
  return {v, v.dot(H.selfadjointView<Eigen::Lower>() * v)};
}

// The lowest mode as a report: eigenvalue, its share of the stiffest scale, the energy's rate of
// decrease along it and the joints it moves most.
MechanismReport mechanism_report(const Model& m, const Eigen::CholmodDecomposition<SpMat, Eigen::Lower>& chol,
                                 const SpMat& H, const SpMat& Mf, const std::vector<bool>& fixed,
                                 const Eigen::VectorXd& g, double scale) {
  MechanismReport r;
  auto [v, lambda] = lowest_curvature_mode(chol, H, Mf, fixed, 50);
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
      const auto [v, curvature] = lowest_curvature_mode(chol, H, metric(), fixed);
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
    // A solve that has stalled for a whole window may be a mechanism rather than a slow valley:
    // then its lowest stiffness is zero and no number of iterations will converge it.
    if (opt.stall_window > 0 && it >= 2 * opt.stall_window && it % opt.stall_window == 0) {
      const auto& gh = rep.gradient_history;
      const double recent = *std::min_element(gh.end() - opt.stall_window, gh.end());
      const double before = *std::min_element(gh.begin(), gh.end() - opt.stall_window);
      if (recent > 0.1 * before) {
        MechanismReport mech = mechanism_report(m, chol, H, metric(), fixed, g, scale);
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
            ? curvilinear_correction(problem, *ws, H, metric(), opt.curvilinear_shift * scale,
                                     opt.curvilinear_refresh, x0, dir, fixed)
            : Eigen::VectorXd();
    auto trial_energy = [&](double step, bool curved = true) {
      xt = x0 + step * dir;
      if (curved && correction.size() > 0) xt += (step * step) * correction;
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
    if (below_precision && std::isfinite(trial_energy(1.0, false))) {
      Eigen::VectorXd g1 = Eigen::VectorXd::Zero(n);
      problem.evaluate(&g1, nullptr);
      for (int i = 0; i < n; ++i)
        if (fixed[i]) g1[i] = 0;
      accepted = g1.allFinite() && g1.norm() < gnorm;
      if (!accepted) m.set_x(x0);
    }
    const bool straight_accepted = accepted;
    for (int ls = 0; ls < opt.max_line_search_steps && !accepted; ++ls) {
      const double Ut = trial_energy(step);
      if (std::isfinite(Ut) && Ut <= U_ref + opt.armijo * step * std::min(slope, 0.0)) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (accepted && !straight_accepted && correction.size() > 0) ++rep.curvilinear_steps;
    if (!accepted && correction.size() > 0) {
      // The parabola failed where the line might not (a correction that overshoots): retry the
      // authors' straight line before the gradient fallback.
      step = 1.0;
      for (int ls = 0; ls < opt.max_line_search_steps && !accepted; ++ls) {
        const double Ut = trial_energy(step, false);
        accepted = std::isfinite(Ut) && Ut <= U_ref + opt.armijo * step * std::min(slope, 0.0);
        if (!accepted) step *= 0.5;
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
