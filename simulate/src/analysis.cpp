#include "umbrella/simulate/analysis.hpp"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Eigen/Cholesky>
#include <Eigen/CholmodSupport>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "scene_terms.hpp"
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

// The scene's actuators at its targets: the actuated umbrellas (all by default) at the scene's
// spacing factor (or their own), with the weight of the last round (staged: 1), as deploy()
// leaves them for its final state.
ActuatorSettings scene_actuators(const Model& m, const DeploymentOptions& scene) {
  const auto& d = m.design();
  const int nu = static_cast<int>(d.umbrellas.size());
  const double factor = scene.spacing_factor > 0 ? scene.spacing_factor : d.params.target_spacing_factor;
  const double weight =
      scene.mode == DeploymentMode::Staged || scene.weights.empty() ? 1.0 : scene.weights.back();
  std::vector<int> umbrellas = scene.actuated;
  if (umbrellas.empty())
    for (int u = 0; u < nu; ++u) umbrellas.push_back(u);
  ActuatorSettings act;
  for (int u : umbrellas) {
    UMBRELLA_REQUIRE(u >= 0 && u < nu, "actuated umbrella ", u, " does not exist (the design has ", nu,
                     " umbrellas)");
    double f = factor;
    for (const auto& [v, fv] : scene.umbrella_spacing_factors)
      if (v == u) f = fv;
    act.umbrellas.push_back(u);
    act.weights.push_back(weight);
    act.target_spacing.push_back(f * d.params.thickness / m.length_scale());
  }
  return act;
}

// Problem of the scene without attraction (stiffness is a property of the physical structure).
ActuatorTerm* add_physical_terms(Problem& p, Model& m, const DeploymentOptions& scene, ActuatorSettings act) {
  p.add(std::make_unique<RodElasticTerm>(m));
  ActuatorTerm* actuators = nullptr;
  if (!act.umbrellas.empty()) {
    auto a = std::make_unique<ActuatorTerm>(std::move(act));
    actuators = a.get();
    p.add(std::move(a));
  }
  if (scene.barrier) p.add(std::make_unique<AngleBarrierTerm>(m));
  if (scene.gravity) p.add(scene_gravity(m, scene));
  p.fix_rigid_angles();
  return actuators;
}

// Plate separation a·(q_t − q_b) of umbrella u at the current state, model units.
double measured_spacing(const Model& m, int u) {
  const auto& um = m.design().umbrellas[u];
  const Vec3 nt = m.joint_normal(um.top_joint), nb = m.joint_normal(um.bottom_joint);
  const Vec3 a = (nt - nb).normalized();
  return a.dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
}

SpMat assembled(int n, const Triplets& t) {
  SpMat A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

// Rows and columns of the free variables only.
SpMat restricted(const SpMat& A, const std::vector<int>& map, int n_free) {
  Triplets r;
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it)
      if (map[it.row()] >= 0 && map[it.col()] >= 0) r.emplace_back(map[it.row()], map[it.col()], it.value());
  return assembled(n_free, r);
}

struct ModeSolve {
  VectorXd eigenvalues;
  Eigen::MatrixXd vectors;
};

// The `nev` generalised eigenpairs of (H, M) nearest σ = −1e-6, i.e. the lowest ones.
ModeSolve lowest_modes(const SpMat& H, const SpMat& M, int nev) {
  const int n = static_cast<int>(H.rows());
  CholmodShiftInvert op(H, M);
  Spectra::SparseSymMatProd<double> Bop(M);
  const int ncv = std::min(std::max(2 * nev + 1, 20), n);
  Spectra::SymGEigsShiftSolver<CholmodShiftInvert, Spectra::SparseSymMatProd<double>,
                               Spectra::GEigsMode::ShiftInvert>
      solver(op, Bop, nev, ncv, -1e-6);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw SolverError("stiffness analysis: the eigen solver did not converge");
  return {solver.eigenvalues(), solver.eigenvectors()};
}
}  // namespace

Eigen::MatrixXd rigid_motion_basis(const Model& m) {
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m.num_dofs(), 6);
  Vec3 c = Vec3::Zero();
  const int nj = static_cast<int>(m.joints().size());
  for (int j = 0; j < nj; ++j) c += m.joint_position(j);
  c /= std::max(1, nj);
  auto moving_point = [&](int dof) {
    const Vec3 r = m.x().segment<3>(dof) - c;
    for (int k = 0; k < 3; ++k) {
      B(dof + k, k) = 1;
      B.block<3, 1>(dof, 3 + k) = Vec3::Unit(k).cross(r);
    }
  };
  for (int j = 0; j < nj; ++j) {
    moving_point(m.joint_position_dof(j));
    for (int k = 0; k < 3; ++k) B(m.joint_rotation_dof(j) + k, 3 + k) = 1;
  }
  const RodGeometry g = m.rod_geometry();
  for (std::size_t s = 0; s < m.segments().size(); ++s) {
    const SegmentState& st = m.segments()[s];
    const int n = st.edges;
    for (int v = 2; v <= n - 2; ++v) moving_point(st.dof + 3 * (v - 2));
    for (int e = 1; e <= n - 2; ++e) {
      const Vec3 t = (g.vertices[s][e + 1] - g.vertices[s][e]).normalized();
      B.block<1, 3>(st.dof + 3 * (n - 3) + e - 1, 3) = t.transpose();
    }
  }
  return B;
}

StiffnessModes stiffness_modes(Model& m, const DeploymentOptions& scene, int nonrigid) {
  UMBRELLA_REQUIRE(nonrigid >= 1 && nonrigid <= 200, "--modes must lie in [1, 200]");
  m.reset_parametrization();
  Problem p(m);
  add_physical_terms(p, m, scene, scene_actuators(m, scene));
  Triplets t;
  VectorXd g;
  p.evaluate(&g, &t);
  const int n = m.num_dofs();
  Triplets mt;
  m.mass_metric(mt, /*consistent=*/true);  // the full mass matrix, as the authors' analysis
  // Restrict to the free variables (rigid joints' α are not variables of the mechanism).
  std::vector<int> free_idx, map(n, -1);
  for (int i = 0; i < n; ++i)
    if (!p.fixed()[i]) {
      map[i] = static_cast<int>(free_idx.size());
      free_idx.push_back(i);
    }
  const int nf = static_cast<int>(free_idx.size());
  const SpMat H = restricted(assembled(n, t), map, nf), M = restricted(assembled(n, mt), map, nf);
  // Rigid motions leave every fixed α alone, so their restriction is exact; G is their Gram
  // matrix in the mass metric, for the M-orthogonal projection onto their span.
  const Eigen::MatrixXd R_full = rigid_motion_basis(m);
  Eigen::MatrixXd R(nf, 6);
  for (int k = 0; k < nf; ++k) R.row(k) = R_full.row(free_idx[k]);
  const Eigen::MatrixXd MR = M * R;
  const Eigen::LDLT<Eigen::MatrixXd> G(R.transpose() * MR);

  StiffnessModes out;
  // Six rigid motions plus the modes asked for; more when some of those are rigid-like too.
  for (int nev = std::min(nonrigid + 6, nf - 2);; nev = std::min(nev + 6, nf - 2)) {
    const ModeSolve sol = lowest_modes(H, M, nev);
    std::vector<int> order(sol.eigenvalues.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return sol.eigenvalues[a] < sol.eigenvalues[b]; });
    out = StiffnessModes{};
    for (int i : order) {
      if (out.nonrigid_modes == nonrigid) break;
      const VectorXd v = sol.vectors.col(i);
      const Eigen::VectorXd y = MR.transpose() * v;
      const double share = y.dot(G.solve(y)) / v.dot(M * v);
      const bool rigid = share > 0.5;
      out.eigenvalues.push_back(sol.eigenvalues[i]);
      out.rigid_share.push_back(share);
      out.rigid.push_back(rigid);
      if (rigid) {
        ++out.rigid_modes;
      } else if (out.nonrigid_modes++ == 0) {
        out.lowest_nontrivial = sol.eigenvalues[i];
      }
      VectorXd full = VectorXd::Zero(n);
      for (int k = 0; k < nf; ++k) full[free_idx[k]] = v[k];
      out.vectors.push_back(full);
    }
    if (out.nonrigid_modes == nonrigid || nev >= nf - 2) break;
  }
  UMBRELLA_REQUIRE_AS(SolverError, out.nonrigid_modes > 0,
                      "stiffness analysis: every computed mode is a rigid motion");
  return out;
}

double analysed_gradient_norm(Model& m, const DeploymentOptions& scene) {
  m.reset_parametrization();
  Problem p(m);
  add_physical_terms(p, m, scene, scene_actuators(m, scene));
  // The final check's pins (deploy(): the scene's joints, or the central one).
  if (scene.pinned_joints.empty()) p.pin_joint(central_joint(m));
  for (int j : scene.pinned_joints) {
    UMBRELLA_REQUIRE(j >= 0 && j < static_cast<int>(m.joints().size()), "pinned joint ", j,
                     " does not exist (", m.joints().size(), " joints)");
    p.pin_joint(j);
  }
  VectorXd g = VectorXd::Zero(m.num_dofs());
  p.evaluate(&g, nullptr);
  for (int i = 0; i < m.num_dofs(); ++i)
    if (p.fixed()[i]) g[i] = 0;
  // A terminal edge held at its length bound, pushed further down, is an active bound (as in
  // the Newton solver), not a force out of balance.
  for (const auto& te : m.terminals())
    if (m.x()[te.length_dof] <= m.terminal_length_lower_bound() * (1 + 1e-12) && g[te.length_dof] > 0)
      g[te.length_dof] = 0;
  return g.norm();
}

DeploymentPath deployment_path(Model& m, const DeploymentOptions& scene, int steps) {
  UMBRELLA_REQUIRE(steps >= 2 && steps <= 1000, "--path must lie in [2, 1000]");
  m.reset_parametrization();
  ActuatorSettings act = scene_actuators(m, scene);
  std::vector<double> deployed, rest;
  for (int u : act.umbrellas) {
    const auto& um = m.design().umbrellas[u];
    deployed.push_back(measured_spacing(m, u));
    rest.push_back((um.top_height + um.bottom_height) / m.length_scale());
  }
  act.target_spacing = deployed;
  Problem p(m);
  ActuatorTerm* act_term = add_physical_terms(p, m, scene, act);
  UMBRELLA_REQUIRE(act_term, "deployment path: the scene actuates no umbrella");
  p.pin_joint(central_joint(m));
  const Model deployed_state = m;
  NewtonOptions nopt = scene.newton;
  nopt.max_iterations = std::max(nopt.max_iterations, 100);
  DeploymentPath path;
  auto solve_at = [&](double lam) {
    for (std::size_t u = 0; u < deployed.size(); ++u)
      act_term->settings().target_spacing[u] = (1 - lam) * deployed[u] + lam * rest[u];
    const NewtonReport r = solve_equilibrium(p, nopt);
    return PathSample{lam, m.elastic_energy(), r.converged, m.state()};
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
