// Bound-constrained trust-region Newton-CG on the height problem (OptimizationAlgorithm::NewtonCg).
#include "newton_cg.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "umbrella/core/error.hpp"

namespace umbrella::design {

using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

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

double projected_gradient_norm(const VectorXd& g, const VectorXd& p, const VectorXd& lower) {
  double s = 0;
  for (int i = 0; i < g.size(); ++i)
    if (!(p[i] <= lower[i] * (1 + 1e-12) && g[i] > 0)) s += g[i] * g[i];
  return std::sqrt(s);
}

// Bound-constrained trust-region Newton-CG (the authors' Knitro "active-set + CG" in spirit):
// the variables at their lower bound with the gradient pushing outwards are held; Steihaug CG
// on the others with exact Hessian-vector products (hessian_vector_product); the step is
// projected onto the bounds, and accepted when J decreases by at least 10 % of the model's
// prediction; the radius grows after good steps and shrinks after poor or rejected ones.
void run_newton_cg(HeightOptimizer& hopt, const OptimizationOptions& options, OptimizationReport& rep,
                   VectorXd& p, double& J, VectorXd& g, ConvergenceMonitor& monitor) {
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
    const ObjectiveTerms t = hopt.evaluate(p + d, &why);  // logs a rejection itself
    const double actual = std::isfinite(t.total) ? J - t.total : -HUGE_VAL;
    if (!std::isfinite(t.total)) {
      ++rep.rejected_evaluations;
      rep.rejection_reasons.push_back(why);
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
      IterationRecord rec{
          rep.iterations,          evaluations, t, g.norm(), projected_gradient_norm(g, p, lower),
          hopt.deviation().max_rel};
      rep.history.push_back(rec);
      if (options.on_iteration) options.on_iteration(rec);
      rep.stop_reason = monitor.add(J, rec.deviation_max_rel, rec.projected_gradient_norm);
      if (!rep.stop_reason.empty()) {
        rep.status = "CONVERGED";
        break;
      }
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

}  // namespace umbrella::design
