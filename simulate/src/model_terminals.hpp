// Private to simulate/: the terminal-edge map evaluated at x, where each full-coordinate rod
// variable lives in the reduced vector, and the accumulation of local derivatives into the
// reduced system. Shared by the model's geometry (model.cpp) and its energy (model_energy.cpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "rod_kernels.hpp"
#include "umbrella/simulate/model.hpp"

namespace umbrella::simulate::model_detail {
using ad::D2;
using ad::V3;

inline Vec3 to_vec(const V3<double>& v) {
  return {v.x, v.y, v.z};
}
template <int N>
Vec3 value_of(const V3<D2<N>>& v) {
  return {v.x.v, v.y.v, v.z.v};
}
template <int N>
Vec3 value_of(const V3<ad::D1<N>>& v) {
  return {v.x.v, v.y.v, v.z.v};
}

// Values of the terminal map at the current x (double evaluation).
inline kernels::TerminalOut<double> terminal_value(const Model& m, const TerminalEdge& te,
                                                   const VectorXd& x) {
  const auto& js = m.joints()[te.joint];
  const auto& seg = m.segments()[te.segment];
  const int e = te.at_start ? 0 : seg.edges - 1;
  const int d = js.dof;
  return kernels::terminal_map<double>(js.frame, te, seg.ref_tangent[e], seg.ref_director[e],
                                       V3<double>(x[d], x[d + 1], x[d + 2]),
                                       V3<double>(x[d + 3], x[d + 4], x[d + 5]), x[d + 6], x[te.length_dof]);
}

// Where a full-coordinate rod variable lives in the reduced vector x.
struct FullVar {
  int free_index = -1;  ///< >= 0: a free variable of x
  int terminal = -1;    ///< else: terminal edge id ...
  int component = 0;    ///< ... and its output (0..2 xa, 3..5 xb, 6 θ)
};

inline FullVar vertex_var(const SegmentState& st, int v, int k) {
  const int n = st.edges;
  if (v <= 1) return {-1, st.terminal[0], (v == 0 ? 0 : 3) + k};
  if (v >= n - 1) return {-1, st.terminal[1], (v == n - 1 ? 0 : 3) + k};
  return {st.dof + 3 * (v - 2) + k, -1, 0};
}
inline FullVar theta_var(const SegmentState& st, int e) {
  const int n = st.edges;
  if (e == 0) return {-1, st.terminal[0], 6};
  if (e == n - 1) return {-1, st.terminal[1], 6};
  return {st.dof + 3 * (n - 3) + (e - 1), -1, 0};
}
inline int terminal_var_index(const Model& m, const TerminalEdge& te, int i) {
  return i < 7 ? m.joints()[te.joint].dof + i : te.length_dof;
}

struct TerminalDerivs {
  Eigen::Matrix<double, 7, 1> value;
  Eigen::Matrix<double, 7, 8> jac;
  std::array<Eigen::Matrix<double, 8, 8>, 7> hess;
};

// TerminalDerivs::value and jac from the map's outputs in either arithmetic (ad::D1 or D2, whose
// .g is the (ω, α) gradient): q enters x_{a,b} with the identity, len along ∓½ t.
template <class S>
void terminal_value_and_jacobian(TerminalDerivs& r, const kernels::TerminalOut<S>& out) {
  r.jac.setZero();
  const S* comps[7] = {&out.xa.x, &out.xa.y, &out.xa.z, &out.xb.x, &out.xb.y, &out.xb.z, &out.theta};
  const S* tangent[3] = {&out.t.x, &out.t.y, &out.t.z};
  for (int c = 0; c < 7; ++c) {
    r.value[c] = comps[c]->v;
    r.jac.template block<1, 4>(c, 3) = comps[c]->g.transpose();
    if (c == 6) break;
    r.jac(c, c % 3) = 1.0;
    r.jac(c, 7) = (c < 3 ? -0.5 : 0.5) * tangent[c % 3]->v;
  }
}

// The terminal map is linear in q and bilinear in (len, t(ω, α)): x_{a,b} = q + p(ω, α) ∓ ½ len t(ω, α).
// Only (ω, α) need automatic differentiation; the q and len derivatives follow exactly from that
// structure (issue 3 "speed": 4 AD variables instead of 8).
//
// At ω = 0 (every Newton iteration's Hessian, after the parametrisation reset) the rotated vector
// R(ω) g(α), g = F R_z(φ) v̂, φ = ±α/2, is formed without AD before the rotation: g depends on α
// alone, so of its D2<4> entries only the value, ∂_α and ∂²_α are non-zero, and they are computed
// here by the same floating-point operations the D2 arithmetic performs on them (so the result is
// the same bit for bit); the rotation at ω = 0 is rotate_at_zero's closed form as before.
// `closed_form_at_zero` = false forces the generic AD path (tests compare the two).
// `r` is written in place (a TerminalDerivs is 4 kB: a returned copy cost a tenth of the call).
inline void terminal_derivatives_into(TerminalDerivs& r, const Model& m, const TerminalEdge& te,
                                      const VectorXd& x, bool closed_form_at_zero = true) {
  using S = D2<4>;
  const auto& js = m.joints()[te.joint];
  const auto& seg = m.segments()[te.segment];
  const int e = te.at_start ? 0 : seg.edges - 1;
  const int d = js.dof;
  const V3<S> q = V3<S>::constant(Vec3(x[d], x[d + 1], x[d + 2]));
  const S len(x[te.length_dof]);
  kernels::TerminalOut<S> out;
  if (closed_form_at_zero && x[d + 3] == 0.0 && x[d + 4] == 0.0 && x[d + 5] == 0.0) {
    // (value, ∂_α, ∂²_α) of c = cos φ and s = sin φ, φ = h α (ad::cos, ad::sin through ad::apply).
    const double h = 0.5 * te.leaf_sign;
    const double phi = h * x[d + 6];
    const double sv = std::sin(phi), cv = std::cos(phi);
    const double c[3] = {cv, -sv * h, (-cv * h) * h};
    const double s[3] = {sv, cv * h, (-sv * h) * h};
    const Eigen::Matrix3d& F = js.frame;
    auto to_world = [&](const Vec3& v) {
      V3<S> f;
      S* fc[3] = {&f.x, &f.y, &f.z};
      for (int i = 0; i < 3; ++i) {
        // lx = c vx − s vy, ly = s vx + c vy, lz = vz; f_i = F_i0 lx + F_i1 ly + F_i2 lz.
        const double lx[3] = {v.x() * c[0] - v.y() * s[0], v.x() * c[1] - v.y() * s[1],
                              v.x() * c[2] - v.y() * s[2]};
        const double ly[3] = {v.x() * s[0] + v.y() * c[0], v.x() * s[1] + v.y() * c[1],
                              v.x() * s[2] + v.y() * c[2]};
        fc[i]->v = F(i, 0) * lx[0] + F(i, 1) * ly[0] + F(i, 2) * v.z();
        fc[i]->g[3] = F(i, 0) * lx[1] + F(i, 1) * ly[1];
        fc[i]->h(3, 3) = F(i, 0) * lx[2] + F(i, 1) * ly[2];
      }
      return ad::rotate_at_zero(0, f);
    };
    out = kernels::terminal_map_from<S>(to_world, te, seg.ref_tangent[e], seg.ref_director[e], q, len);
  } else {
    const V3<S> w(S::variable(x[d + 3], 0), S::variable(x[d + 4], 1), S::variable(x[d + 5], 2));
    const S alpha = S::variable(x[d + 6], 3);
    out = kernels::terminal_map<S>(js.frame, te, seg.ref_tangent[e], seg.ref_director[e], q, w, alpha, len);
  }
  terminal_value_and_jacobian(r, out);
  // Second order: the (ω, α) block from AD, the len-(ω, α) coupling ∓½ ∂t.
  const S* comps[7] = {&out.xa.x, &out.xa.y, &out.xa.z, &out.xb.x, &out.xb.y, &out.xb.z, &out.theta};
  const S* tangent[3] = {&out.t.x, &out.t.y, &out.t.z};
  for (int c = 0; c < 7; ++c) {
    r.hess[c].setZero();
    r.hess[c].block<4, 4>(3, 3) = comps[c]->h;
    if (c == 6) break;
    const double sign = c < 3 ? -0.5 : 0.5;
    r.hess[c].block<4, 1>(3, 7) = sign * tangent[c % 3]->g;
    r.hess[c].block<1, 4>(7, 3) = sign * tangent[c % 3]->g.transpose();
  }
}
inline TerminalDerivs terminal_derivatives(const Model& m, const TerminalEdge& te, const VectorXd& x,
                                           bool closed_form_at_zero = true) {
  TerminalDerivs r;
  terminal_derivatives_into(r, m, te, x, closed_form_at_zero);
  return r;
}

// The value and Jacobian of the terminal map only (TerminalDerivs::hess left unset), in
// first-order arithmetic: the same entries as terminal_derivatives' value and jac, bit for bit
// (ad::D1), for gradient-only evaluations. Away from ω = 0 (a trial point) the rotation goes
// through Rodrigues' series, whose second-order arithmetic was most of such an evaluation's cost.
inline TerminalDerivs terminal_gradient(const Model& m, const TerminalEdge& te, const VectorXd& x) {
  using S = ad::D1<4>;
  const auto& js = m.joints()[te.joint];
  const auto& seg = m.segments()[te.segment];
  const int e = te.at_start ? 0 : seg.edges - 1;
  const int d = js.dof;
  const V3<S> q = V3<S>::constant(Vec3(x[d], x[d + 1], x[d + 2]));
  const V3<S> w(S::variable(x[d + 3], 0), S::variable(x[d + 4], 1), S::variable(x[d + 5], 2));
  const S alpha = S::variable(x[d + 6], 3);
  const S len(x[te.length_dof]);
  const auto out =
      kernels::terminal_map<S>(js.frame, te, seg.ref_tangent[e], seg.ref_director[e], q, w, alpha, len);
  TerminalDerivs r;
  terminal_value_and_jacobian(r, out);
  return r;
}

// Accumulates a local full-coordinate gradient/Hessian into the reduced system.
class ReducedAccumulator {
 public:
  /// `jac`: each terminal edge's map Jacobian (TerminalDerivs::jac; the Hessians are not needed,
  /// and 0.45 kB per edge instead of 4 kB keeps the buffer out of fresh pages).
  ReducedAccumulator(const Model& m, const std::vector<Eigen::Matrix<double, 7, 8>>* jac, VectorXd* g,
                     Triplets* H, std::vector<Eigen::Matrix<double, 7, 1>>* terminal_grad)
      : m_(m), jac_(jac), g_(g), H_(H), tg_(terminal_grad) {}

  template <int K>
  void add(const std::array<FullVar, K>& vars, const Eigen::Matrix<double, K, 1>& grad,
           const Eigen::Matrix<double, K, K>* hess) {
    for (int a = 0; a < K; ++a) {
      if (vars[a].free_index >= 0) {
        if (g_) (*g_)[vars[a].free_index] += grad[a];
      } else {
        (*tg_)[vars[a].terminal][vars[a].component] += grad[a];
      }
    }
    if (!hess || !H_) return;
    // Local reduced index set and Jacobian J (K × r) of the full variables.
    int idx[32];
    int r = 0;
    auto slot = [&](int gi) {
      for (int i = 0; i < r; ++i)
        if (idx[i] == gi) return i;
      idx[r] = gi;
      return r++;
    };
    Eigen::Matrix<double, K, Eigen::Dynamic> J = Eigen::Matrix<double, K, Eigen::Dynamic>::Zero(K, 32);
    bool identity = true;
    for (int a = 0; a < K; ++a) {
      if (vars[a].free_index >= 0) {
        J(a, slot(vars[a].free_index)) = 1.0;
      } else {
        identity = false;
        const TerminalEdge& te = m_.terminals()[vars[a].terminal];
        const auto& jac = (*jac_)[vars[a].terminal];
        for (int i = 0; i < 8; ++i) J(a, slot(terminal_var_index(m_, te, i))) += jac(vars[a].component, i);
      }
    }
    if (identity) {
      for (int a = 0; a < K; ++a)
        for (int b = 0; b < K; ++b) H_->emplace_back(vars[a].free_index, vars[b].free_index, (*hess)(a, b));
      return;
    }
    const Eigen::MatrixXd Jr = J.leftCols(r);
    const Eigen::MatrixXd Hr = Jr.transpose() * (*hess) * Jr;
    for (int a = 0; a < r; ++a)
      for (int b = 0; b < r; ++b) H_->emplace_back(idx[a], idx[b], Hr(a, b));
  }

 private:
  const Model& m_;
  const std::vector<Eigen::Matrix<double, 7, 8>>* jac_;
  VectorXd* g_;
  Triplets* H_;
  std::vector<Eigen::Matrix<double, 7, 1>>* tg_;
};

inline double stretch_energy(double len, double rest, double ks) {
  const double s = len / rest - 1.0;
  return 0.5 * ks * s * s * rest;
}

}  // namespace umbrella::simulate::model_detail
