#include "umbrella/simulate/newton.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate {

void NewtonOptions::validate() const {
  UMBRELLA_REQUIRE(max_iterations >= 0, "newton: max_iterations must be >= 0");
  UMBRELLA_REQUIRE(gradient_tolerance > 0 && std::isfinite(gradient_tolerance),
                   "newton: gradient tolerance must be > 0");
  UMBRELLA_REQUIRE(energy_increase_limit > 1, "newton: the energy-increase limit must be > 1, got ",
                   energy_increase_limit);
  UMBRELLA_REQUIRE(beta > 0, "newton: beta must be > 0");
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
// structure, which it does because every term emits a structurally fixed list.
class PatternAssembler {
 public:
  void assemble(const Triplets& t, const SpMat& extra_pattern, SpMat& H) {
    if (!matches(t)) rebuild(t, extra_pattern);
    H = pattern_;
    double* v = H.valuePtr();
    std::fill(v, v + H.nonZeros(), 0.0);
    for (std::size_t k = 0; k < t.size(); ++k) v[slot_[k]] += t[k].value();
  }

 private:
  bool matches(const Triplets& t) const {
    if (t.size() != rows_.size()) return false;
    for (std::size_t k = 0; k < t.size(); k += 97)  // spot check; sizes already agree
      if (t[k].row() != rows_[k] || t[k].col() != cols_[k]) return false;
    return true;
  }
  void rebuild(const Triplets& t, const SpMat& extra) {
    const int n = static_cast<int>(extra.rows());
    Triplets ones;
    ones.reserve(t.size() + extra.nonZeros());
    for (const auto& x : t) ones.emplace_back(x.row(), x.col(), 1.0);
    for (int k = 0; k < extra.outerSize(); ++k)
      for (SpMat::InnerIterator it(extra, k); it; ++it) ones.emplace_back(it.row(), it.col(), 1.0);
    pattern_.resize(n, n);
    pattern_.setFromTriplets(ones.begin(), ones.end());
    pattern_.makeCompressed();
    rows_.resize(t.size());
    cols_.resize(t.size());
    slot_.resize(t.size());
    const int* outer = pattern_.outerIndexPtr();
    const int* inner = pattern_.innerIndexPtr();
    for (std::size_t k = 0; k < t.size(); ++k) {
      rows_[k] = t[k].row();
      cols_[k] = t[k].col();
      const int* b = inner + outer[cols_[k]];
      const int* e = inner + outer[cols_[k] + 1];
      slot_[k] = static_cast<int>(std::lower_bound(b, e, rows_[k]) - inner);
    }
  }
  SpMat pattern_;
  std::vector<int> rows_, cols_, slot_;
};

double max_abs_diag_norm(const SpMat& A) {
  // A cheap stand-in for ‖A‖₂ used only to scale the metric shift: the largest row sum.
  Eigen::VectorXd rs = Eigen::VectorXd::Zero(A.rows());
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) rs[it.row()] += std::abs(it.value());
  return rs.maxCoeff();
}
}  // namespace

NewtonReport solve_equilibrium(Problem& problem, const NewtonOptions& opt) {
  opt.validate();
  const auto t_start = Clock::now();
  Model& m = problem.model();
  const int n = m.num_dofs();
  NewtonReport rep;
  const double lower = m.terminal_length_lower_bound();
  std::vector<int> length_dofs;
  for (const auto& te : m.terminals()) length_dofs.push_back(te.length_dof);

  Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> chol;
  chol.cholmod().print = 0;  // CHOLMOD would print "not positive definite" for every modified try
  bool analyzed = false;
  double tau_floor = opt.beta;
  SpMat M;
  {
    Triplets mt;
    m.mass_metric(mt);
    M.resize(n, n);
    M.setFromTriplets(mt.begin(), mt.end());
  }
  const double normM = max_abs_diag_norm(M);
  PatternAssembler assembler;

  Eigen::VectorXd g(n);
  for (int it = 0;; ++it) {
    m.reset_parametrization();
    auto ta = Clock::now();
    Triplets trip;
    const double U = problem.evaluate(&g, &trip);
    std::vector<bool> fixed = problem.fixed();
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
    SpMat H;
    assembler.assemble(trip, M, H);  // H's pattern includes the metric's: H + τM shares it
    apply_fixed(H, fixed);
    rep.time_assembly_s += seconds(ta);
    rep.iterations = it;
    if (opt.on_iteration) opt.on_iteration(it, U, gnorm);

    // Factorise, shifting by the metric until positive definite.
    auto tf = Clock::now();
    if (!analyzed) {
      chol.analyzePattern(H);
      analyzed = true;
    }
    const double normH = max_abs_diag_norm(H);
    const double scale = normM > 0 ? normH / normM : 1.0;
    double tau = 0;
    bool indefinite = false;
    SpMat Mfixed = M;
    apply_fixed(Mfixed, fixed);
    for (int tries = 0; tries < 80; ++tries) {
      SpMat K = tau > 0 ? SpMat(H + (tau * scale) * Mfixed) : H;
      chol.factorize(K);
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
    if (gnorm < opt.gradient_tolerance && !indefinite) {
      rep.converged = true;
      rep.reason = "gradient norm below tolerance";
      break;
    }
    if (it >= opt.max_iterations) {
      rep.reason = "iteration limit reached";
      break;
    }
    Eigen::VectorXd dir = chol.solve(-g);
    for (int i = 0; i < n; ++i)
      if (fixed[i]) dir[i] = 0;
    if (indefinite && opt.negative_curvature_escape && gnorm < 100 * opt.gradient_tolerance) {
      // Near a saddle: push along a negative-curvature direction. Inverse iteration on the
      // shifted (positive definite) matrix converges to the eigenvector of the most negative
      // eigenvalue of H relative to M.
      Eigen::VectorXd v = Eigen::VectorXd::Random(n);
      for (int i = 0; i < n; ++i)
        if (fixed[i]) v[i] = 0;
      for (int k = 0; k < 20; ++k) {
        v = chol.solve(Eigen::VectorXd(Mfixed * v));
        for (int i = 0; i < n; ++i)
          if (fixed[i]) v[i] = 0;
        v /= std::sqrt(std::max(v.dot(Mfixed * v), 1e-300));
      }
      const double curvature = v.dot(H * v);
      if (curvature < 0) {
        if (v.dot(g) > 0) v = -v;
        dir += 1e-2 * m.min_rest_edge_length() / std::max(v.lpNorm<Eigen::Infinity>(), 1e-300) * v;
        ++rep.negative_curvature_steps;
      }
    }

    // Energy-limited backtracking line search (Armijo).
    const Eigen::VectorXd x0 = m.x();
    const double E_el0 = problem.elastic_energy();
    const double limit = opt.energy_increase_limit * std::max(E_el0, 1e-300);
    auto trial_energy = [&](double step) {
      Eigen::VectorXd xt = x0 + step * dir;
      for (int d : length_dofs) xt[d] = std::max(xt[d], lower);
      m.set_x(xt);
      if (problem.elastic_energy() > limit && E_el0 > 0) return std::numeric_limits<double>::infinity();
      return problem.energy();
    };
    const double slope = g.dot(dir);
    double step = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < opt.max_line_search_steps; ++ls) {
      const double Ut = trial_energy(step);
      if (std::isfinite(Ut) && Ut <= U + opt.armijo * step * std::min(slope, 0.0)) {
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
    if (!accepted) {
      m.set_x(x0);
      rep.reason = "line search failed to decrease the energy";
      break;
    }
  }
  m.reset_parametrization();
  rep.time_total_s = seconds(t_start);
  return rep;
}

}  // namespace umbrella::simulate
