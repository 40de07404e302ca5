#include "umbrella/simulate/analysis.hpp"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Eigen/CholmodSupport>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
using SpMat = Eigen::SparseMatrix<double>;

std::vector<PlateForce> plate_forces(const Model& model) {
  Model m = model;
  m.reset_parametrization();
  VectorXd g = VectorXd::Zero(m.num_dofs());
  m.elastic_energy(&g, nullptr);
  const double D = m.length_scale();
  // Model energy = N·mm / D³ and lengths = mm / D: forces scale by D², torques by D³.
  const double fN = D * D, tN = D * D * D;
  std::vector<PlateForce> out;
  const auto& ums = m.design().umbrellas;
  for (std::size_t u = 0; u < ums.size(); ++u)
    for (int top = 1; top >= 0; --top) {
      const int j = top ? ums[u].top_joint : ums[u].bottom_joint;
      const Vec3 f = -g.segment<3>(m.joint_position_dof(j));
      const Vec3 tau = -g.segment<3>(m.joint_rotation_dof(j));
      const Vec3 n = m.joint_normal(j);
      PlateForce p;
      p.umbrella = static_cast<int>(u);
      p.top = top;
      p.separation_n = fN * n.dot(f);
      p.compressive_n = -p.separation_n;
      p.tangential_n = fN * (f - n.dot(f) * n).norm();
      p.torque_nmm = tN * tau.norm();
      out.push_back(p);
    }
  return out;
}

namespace {
// Shift-invert operator y = (H − σM)⁻¹ x with CHOLMOD, for Spectra.
class CholmodShiftInvert {
 public:
  using Scalar = double;
  CholmodShiftInvert(const SpMat& H, const SpMat& M) : H_(H), M_(M) {}
  Eigen::Index rows() const { return H_.rows(); }
  Eigen::Index cols() const { return H_.cols(); }
  void set_shift(double sigma) {
    const SpMat K = H_ - sigma * M_;
    // CHOLMOD picks simplicial or supernodal (as in the Newton solver); LLᵀ so that a shift that
    // leaves K indefinite fails instead of returning negative pivots.
    chol_.setMode(Eigen::CholmodAuto);
    chol_.cholmod().final_asis = 0;
    chol_.cholmod().final_ll = 1;
    chol_.cholmod().print = 0;
    chol_.compute(K);
    if (chol_.info() != Eigen::Success)
      throw SolverError(
          "stiffness analysis: H − σM is not positive definite (the state is not a stable equilibrium)");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const VectorXd> x(x_in, rows());
    Eigen::Map<VectorXd> y(y_out, rows());
    y = chol_.solve(x);
  }

 private:
  const SpMat& H_;
  const SpMat& M_;
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> chol_;
};

// Problem of the scene without attraction (stiffness is a property of the physical structure).
void add_physical_terms(Problem& p, Model& m, const DeploymentOptions& scene,
                        const std::vector<double>& spacing) {
  p.add(std::make_unique<RodElasticTerm>(m));
  ActuatorSettings act;
  const auto& ums = m.design().umbrellas;
  for (std::size_t u = 0; u < ums.size(); ++u) {
    act.umbrellas.push_back(static_cast<int>(u));
    act.weights.push_back(scene.weights.empty() ? 1.0 : scene.weights.back());
    act.target_spacing.push_back(spacing[u]);
  }
  p.add(std::make_unique<ActuatorTerm>(act));
  if (scene.barrier) p.add(std::make_unique<AngleBarrierTerm>(m));
  if (scene.gravity) p.add(std::make_unique<GravityTerm>(m));
  p.fix_rigid_angles();
}

std::vector<double> target_spacing(const Model& m, const DeploymentOptions& scene) {
  const auto& d = m.design();
  const double factor = scene.spacing_factor > 0 ? scene.spacing_factor : d.params.target_spacing_factor;
  return std::vector<double>(d.umbrellas.size(), factor * d.params.thickness / m.length_scale());
}

// Deployed plate separation a·(q_t − q_b) of every umbrella, model units.
std::vector<double> measured_spacing(const Model& m) {
  std::vector<double> s;
  for (const auto& u : m.design().umbrellas) {
    const Vec3 nt = m.joint_normal(u.top_joint), nb = m.joint_normal(u.bottom_joint);
    const Vec3 a = (nt - nb).normalized();
    s.push_back(a.dot(m.joint_position(u.top_joint) - m.joint_position(u.bottom_joint)));
  }
  return s;
}
}  // namespace

StiffnessModes stiffness_modes(Model& m, const DeploymentOptions& scene, int count) {
  UMBRELLA_REQUIRE(count >= 1 && count <= 200, "--modes must lie in [1, 200]");
  m.reset_parametrization();
  Problem p(m);
  add_physical_terms(p, m, scene, target_spacing(m, scene));
  Triplets t;
  VectorXd g;
  p.evaluate(&g, &t);
  const int n = m.num_dofs();
  SpMat Hfull(n, n);
  Hfull.setFromTriplets(t.begin(), t.end());
  Triplets mt;
  m.mass_metric(mt, /*consistent=*/true);  // the full mass matrix, as the authors' analysis
  SpMat Mfull(n, n);
  Mfull.setFromTriplets(mt.begin(), mt.end());
  // Restrict to the free variables (rigid joints' α are not variables of the mechanism).
  std::vector<int> free_idx;
  for (int i = 0; i < n; ++i)
    if (!p.fixed()[i]) free_idx.push_back(i);
  std::vector<int> map(n, -1);
  for (std::size_t k = 0; k < free_idx.size(); ++k) map[free_idx[k]] = static_cast<int>(k);
  auto restrict = [&](const SpMat& A) {
    Triplets r;
    for (int k = 0; k < A.outerSize(); ++k)
      for (SpMat::InnerIterator it(A, k); it; ++it)
        if (map[it.row()] >= 0 && map[it.col()] >= 0)
          r.emplace_back(map[it.row()], map[it.col()], it.value());
    SpMat B(free_idx.size(), free_idx.size());
    B.setFromTriplets(r.begin(), r.end());
    return B;
  };
  const SpMat H = restrict(Hfull), M = restrict(Mfull);
  CholmodShiftInvert op(H, M);
  Spectra::SparseSymMatProd<double> Bop(M);
  const int nev = std::min<int>(count, static_cast<int>(free_idx.size()) - 2);
  const int ncv = std::min<int>(std::max(2 * nev + 1, 20), static_cast<int>(free_idx.size()));
  Spectra::SymGEigsShiftSolver<CholmodShiftInvert, Spectra::SparseSymMatProd<double>,
                               Spectra::GEigsMode::ShiftInvert>
      solver(op, Bop, nev, ncv, -1e-6);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw SolverError("stiffness analysis: the eigen solver did not converge");
  StiffnessModes out;
  const VectorXd ev = solver.eigenvalues();
  const Eigen::MatrixXd V = solver.eigenvectors();
  std::vector<int> order(ev.size());
  for (int i = 0; i < ev.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ev[a] < ev[b]; });
  for (int i : order) {
    out.eigenvalues.push_back(ev[i]);
    VectorXd full = VectorXd::Zero(n);
    for (std::size_t k = 0; k < free_idx.size(); ++k) full[free_idx[k]] = V(k, i);
    out.vectors.push_back(full);
  }
  out.rigid_modes = std::min<int>(6, static_cast<int>(out.eigenvalues.size()) - 1);
  out.lowest_nontrivial = out.eigenvalues[out.rigid_modes];
  return out;
}

DeploymentPath deployment_path(Model& m, const DeploymentOptions& scene, int steps) {
  UMBRELLA_REQUIRE(steps >= 2 && steps <= 1000, "--path must lie in [2, 1000]");
  m.reset_parametrization();
  const std::vector<double> deployed = measured_spacing(m);
  std::vector<double> rest;
  for (const auto& u : m.design().umbrellas)
    rest.push_back((u.top_height + u.bottom_height) / m.length_scale());
  Problem p(m);
  add_physical_terms(p, m, scene, deployed);
  p.pin_joint(central_joint(m));
  auto* act = p.find<ActuatorTerm>();
  const Model deployed_state = m;
  NewtonOptions nopt = scene.newton;
  nopt.max_iterations = std::max(nopt.max_iterations, 100);
  DeploymentPath path;
  auto solve_at = [&](double lam) {
    for (std::size_t u = 0; u < deployed.size(); ++u)
      act->settings().target_spacing[u] = (1 - lam) * deployed[u] + lam * rest[u];
    const NewtonReport r = solve_equilibrium(p, nopt);
    return PathSample{lam, m.elastic_energy(), r.converged};
  };
  // From deployed towards rest (warm starts follow the path), then the extrapolation beyond.
  std::vector<PathSample> towards_rest;
  for (int k = 0; k <= steps; ++k) towards_rest.push_back(solve_at(static_cast<double>(k) / steps));
  m = deployed_state;
  std::vector<PathSample> beyond;
  for (double lam : {-0.025, -0.05, -0.075}) beyond.push_back(solve_at(lam));
  m = deployed_state;
  for (auto it = towards_rest.rbegin(); it != towards_rest.rend(); ++it) path.samples.push_back(*it);
  for (const auto& s : beyond) path.samples.push_back(s);
  // Bistability: an interior maximum on the rest → deployed part of the path.
  const int last = steps;  // index of λ = 0 in samples
  int arg = 0;
  for (int i = 0; i <= last; ++i)
    if (path.samples[i].elastic_energy > path.samples[arg].elastic_energy) arg = i;
  path.has_interior_barrier =
      arg > 0 && arg < last &&
      path.samples[arg].elastic_energy > path.samples[last].elastic_energy * (1 + 1e-9);
  return path;
}

std::string deployment_path_svg(const DeploymentPath& p) {
  const double W = 640, Hh = 400, ml = 70, mr = 20, mt = 30, mb = 50;
  double emax = 0, lmin = 0, lmax = 1;
  for (const auto& s : p.samples) {
    emax = std::max(emax, s.elastic_energy);
    lmin = std::min(lmin, s.lambda);
    lmax = std::max(lmax, s.lambda);
  }
  if (emax <= 0) emax = 1;
  // x axis: deployment fraction 1 − λ (0 = rest, 1 = deployed).
  auto X = [&](double lam) {
    return ml + (1 - lam - (1 - lmax)) / ((1 - lmin) - (1 - lmax)) * (W - ml - mr);
  };
  auto Y = [&](double e) { return Hh - mb - e / emax * (Hh - mt - mb); };
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << Hh
     << "\" viewBox=\"0 0 " << W << ' ' << Hh
     << "\">\n<!-- units: energy in N*mm; x: deployment fraction (0 = rest, 1 = deployed) -->\n";
  os << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  os << "<line x1=\"" << ml << "\" y1=\"" << Hh - mb << "\" x2=\"" << W - mr << "\" y2=\"" << Hh - mb
     << "\" stroke=\"black\"/>\n";
  os << "<line x1=\"" << ml << "\" y1=\"" << mt << "\" x2=\"" << ml << "\" y2=\"" << Hh - mb
     << "\" stroke=\"black\"/>\n";
  os << "<polyline fill=\"none\" stroke=\"#c0306a\" stroke-width=\"2\" points=\"";
  for (const auto& s : p.samples) os << X(s.lambda) << ',' << Y(s.elastic_energy) << ' ';
  os << "\"/>\n";
  for (const auto& s : p.samples)
    os << "<circle cx=\"" << X(s.lambda) << "\" cy=\"" << Y(s.elastic_energy) << "\" r=\"3\" fill=\""
       << (s.converged ? "#c0306a" : "gray") << "\"/>\n";
  os << "<text x=\"" << W / 2 << "\" y=\"" << Hh - 12
     << "\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"13\">"
     << "deployment fraction (rest = 0, deployed = 1)</text>\n";
  os << "<text x=\"15\" y=\"" << Hh / 2 << "\" transform=\"rotate(-90 15 " << Hh / 2
     << ")\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"13\">elastic energy (max " << emax
     << ")</text>\n</svg>\n";
  return os.str();
}

}  // namespace umbrella::simulate
