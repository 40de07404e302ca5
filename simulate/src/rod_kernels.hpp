#pragma once
// Templated kernels of the rod model, usable with double (energy values in line searches) and
// with ad::D2<N> (gradients and Hessians). See model.hpp for the variable layout.
#include <Eigen/Core>
#include <cmath>

#include "rotation_ad.hpp"
#include "umbrella/simulate/model.hpp"

namespace umbrella::simulate::kernels {
using ad::V3;

/// Bending and twisting energy of the stencil at an interior rod vertex (method-notes §2.2):
/// edges e0, e1 meeting at the vertex, material angles θ0, θ1 relative to the reference
/// directors that were time-parallel transported from the last reset (ref tangent t, director u).
///   E_b = Σ_k [B1 (κb·d2_k)² + B2 (κb·d1_k)²] ℓ̄_k / L²,  κb = 2 e0×e1 / (|e0||e1| + e0·e1)
///   E_t = β τ² / L,  τ = signed angle from P_{t0→t1}(d1_0) to d1_1 about t1 (= θ1 − θ0 + m_ref)
/// with L = ℓ̄0 + ℓ̄1 (per-corner "Bergou 2008" variant; rest curvature and twist are zero
/// because the rods are straight in the fabrication state).
///
/// Evaluation (issue 3 "speed"). Per edge: the orthonormal reference frame (t, u, v = t × u),
/// u = P_{t_ref→t} u_ref. Material frame d1 = cos θ u + sin θ v, d2 = cos θ v − sin θ u. Writing
/// D_ab = a0·b1 for a, b ∈ {t, u, v} and σ = 1/(1 + D_tt), the whole stencil is a function of seven
/// such dot products and θ0, θ1 (the edge lengths cancel: κb is scale free):
///   κb·u0 = −2σ D_vt,  κb·v0 = 2σ D_ut,  κb·u1 = 2σ D_tv,  κb·v1 = −2σ D_tu;
///   P_{t0→t1} u0 = D_tt u0 − D_ut t0 − σ D_vt (t0 × t1)  (P is the rotation about t0 × t1), so
///   cos m_ref = D_tt D_uu − D_ut D_tu − σ D_vt D_tv,  sin m_ref = D_ut D_tv − D_tt D_uv − σ D_vt D_tu;
///   τ = θ1 − θ0 + m_ref since P commutes with rotations about the tangent (Bergou et al. 2008).
/// Derivatives are then taken per edge in its 3 variables and per stencil in at most 7.
template <typename S>
struct BendTwist {
  S bend, twist;
};

template <typename S>
inline V3<S> material_d1(const V3<S>& t, const S& theta, const Vec3& t_ref, const Vec3& u_ref) {
  using std::cos;
  using std::sin;
  const V3<S> u = ad::transport(V3<S>::constant(t_ref), t, V3<S>::constant(u_ref));
  return cos(theta) * u + sin(theta) * ad::cross(t, u);
}

/// ad::transport(a, b, v) for constant unit a and constant v.
template <typename S>
inline V3<S> transport_from(const Vec3& a, const V3<S>& b, const Vec3& v) {
  const V3<S> k = ad::cross(a, b);
  const S c = ad::dot(a, b);
  return ad::scale(c, v) + ad::cross(k, v) + (ad::dot(v, k) / (1.0 + c)) * k;
}

/// Reference frame of an edge e: tangent t, director u = P_{t_ref→t} u_ref and v = t × u.
template <typename S>
struct EdgeFrame {
  using Scalar = S;
  V3<S> t, u, v;
};

template <typename S>
inline EdgeFrame<S> edge_frame(const V3<S>& e, const Vec3& t_ref, const Vec3& u_ref) {
  EdgeFrame<S> f;
  f.t = (1.0 / ad::norm(e)) * e;
  f.u = transport_from(t_ref, f.t, u_ref);
  f.v = ad::cross(f.t, f.u);
  return f;
}

/// The seven frame dot products D_ab = a0·b1 a stencil depends on.
enum StencilDot { kTT, kUT, kVT, kTU, kTV, kUU, kUV, kNumDots };
/// Which frame vectors (0 = t, 1 = u, 2 = v) of edge 0 and edge 1 each dot product pairs.
constexpr int kDotA[kNumDots] = {0, 1, 2, 0, 0, 1, 1};
constexpr int kDotB[kNumDots] = {0, 0, 0, 1, 2, 1, 2};

/// Bending energy of edge k's half of the stencil from D_tt and the two dot products that give
/// κb·u_k = 2σ P, κb·v_k = 2σ Q (edge 0: P = −D_vt, Q = D_ut; edge 1: P = D_tv, Q = −D_tu).
template <typename S>
inline S bend_half(const S& dtt, const S& P, const S& Q, const S& theta, double weight,
                   const RodStiffness& k) {
  using std::cos;
  using std::sin;
  const S two_sigma = 2.0 / (1.0 + dtt);
  const S p = two_sigma * P, q = two_sigma * Q;
  const S c = cos(theta), s = sin(theta);
  const S a = c * q - s * p;  // κb·d2
  const S b = c * p + s * q;  // κb·d1
  return weight * (k.bend_stiff * (a * a) + k.bend_soft * (b * b));
}

/// Value, gradient and Hessian of bend_half in the variables (D_tt, X1, X2, θ), where the slot
/// variables X1, X2 enter as Q = sign_q·X1 and P = sign_p·X2 (the stencil passes ±D_ab). By hand
/// instead of forward-mode AD: two calls per bending stencil are the hottest loop of the Hessian
/// assembly (issue 3 "speed"). With r = 2σ = 2/(1 + D_tt), A = cQ − sP, B = cP + sQ (a = rA, b = rB)
/// the energy is w r² F, F = B_stiff A² + B_soft B²; r² has derivatives −r³ and 1.5 r⁴ in D_tt and
/// F's partials in (P, Q, θ) follow from A_P = −s, A_Q = c, A_θ = −B, B_P = c, B_Q = s, B_θ = A.
struct BendHalfDerivatives {
  double value;
  Eigen::Vector4d grad;
  Eigen::Matrix4d hess;
};

inline BendHalfDerivatives bend_half_derivatives(double dtt, double x1, double x2, double theta,
                                                 double sign_q, double sign_p, double weight,
                                                 const RodStiffness& k) {
  const double Q = sign_q * x1, P = sign_p * x2;
  const double c = std::cos(theta), s = std::sin(theta);
  const double r = 2.0 / (1.0 + dtt);
  const double R = r * r, dR = -r * R, ddR = 1.5 * R * R;
  const double b1 = k.bend_stiff, b2 = k.bend_soft, db = 2 * (b2 - b1);
  const double A = c * Q - s * P, B = c * P + s * Q;
  const double F = b1 * A * A + b2 * B * B;
  // Partials of F over (P, Q, θ).
  const double FP = -2 * b1 * A * s + 2 * b2 * B * c;
  const double FQ = 2 * b1 * A * c + 2 * b2 * B * s;
  const double Ft = db * A * B;
  const double FPP = 2 * b1 * s * s + 2 * b2 * c * c;
  const double FQQ = 2 * b1 * c * c + 2 * b2 * s * s;
  const double FPQ = db * c * s;
  const double FPt = db * (A * c - B * s);
  const double FQt = db * (A * s + B * c);
  const double Ftt = db * (A * A - B * B);
  // In the slot order (D_tt, X1 = Q slot, X2 = P slot, θ), with the slots' signs.
  const double sg[4] = {1.0, sign_q, sign_p, 1.0};
  const double Fx[4] = {0.0, FQ, FP, Ft};
  const double Fxy[4][4] = {{0, 0, 0, 0}, {0, FQQ, FPQ, FQt}, {0, FPQ, FPP, FPt}, {0, FQt, FPt, Ftt}};
  BendHalfDerivatives out;
  out.value = weight * R * F;
  out.grad[0] = weight * dR * F;
  out.hess(0, 0) = weight * ddR * F;
  for (int i = 1; i < 4; ++i) {
    out.grad[i] = weight * R * sg[i] * Fx[i];
    out.hess(0, i) = out.hess(i, 0) = weight * dR * sg[i] * Fx[i];
    for (int j = 1; j < 4; ++j) out.hess(i, j) = weight * R * sg[i] * sg[j] * Fxy[i][j];
  }
  return out;
}

/// Reference twist m_ref from the dot products (D_tt, D_ut, D_vt, D_tu, D_tv, D_uu, D_uv).
template <typename S>
inline S reference_twist(const S& tt, const S& ut, const S& vt, const S& tu, const S& tv, const S& uu,
                         const S& uv) {
  using std::atan2;
  const S svt = vt / (1.0 + tt);
  const S c = tt * uu - ut * tu - svt * tv;
  const S s = ut * tv - tt * uv - svt * tu;
  return atan2(s, c);
}

/// Value, gradient and Hessian of reference_twist in the seven dot products (StencilDot order), by
/// hand like bend_half_derivatives. With m = atan2(S, C), ρ = C² + S²:
///   ∇m = u / ρ,  ∇²m = (C ∇²S − S ∇²C) / ρ − (u wᵀ + w uᵀ) / ρ²,  u = C∇S − S∇C,  w = C∇C + S∇S,
/// and C, S are the polynomials of reference_twist with svt = D_vt / (1 + D_tt).
struct TwistDerivatives {
  double value;
  Eigen::Matrix<double, 7, 1> grad;
  Eigen::Matrix<double, 7, 7> hess;
};

inline TwistDerivatives reference_twist_derivatives(const double* d) {
  const double tt = d[kTT], ut = d[kUT], vt = d[kVT], tu = d[kTU], tv = d[kTV], uu = d[kUU], uv = d[kUV];
  const double sg = 1.0 / (1.0 + tt);
  const double svt = vt * sg;
  const double svt_t = -vt * sg * sg, svt_v = sg;                  // ∂svt/∂tt, ∂svt/∂vt
  const double svt_tt = 2 * vt * sg * sg * sg, svt_tv = -sg * sg;  // second partials
  const double C = tt * uu - ut * tu - svt * tv;
  const double S = ut * tv - tt * uv - svt * tu;
  using V7 = Eigen::Matrix<double, 7, 1>;
  using M7 = Eigen::Matrix<double, 7, 7>;
  V7 gC = V7::Zero(), gS = V7::Zero();
  gC[kTT] = uu - tv * svt_t;
  gC[kUT] = -tu;
  gC[kVT] = -tv * svt_v;
  gC[kTU] = -ut;
  gC[kTV] = -svt;
  gC[kUU] = tt;
  gS[kTT] = -uv - tu * svt_t;
  gS[kUT] = tv;
  gS[kVT] = -tu * svt_v;
  gS[kTU] = -svt;
  gS[kTV] = ut;
  gS[kUV] = -tt;
  M7 HC = M7::Zero(), HS = M7::Zero();
  auto sym = [](M7& H, int a, int b, double v) {
    H(a, b) += v;
    if (a != b) H(b, a) += v;
  };
  sym(HC, kTT, kTT, -tv * svt_tt);
  sym(HC, kTT, kVT, -tv * svt_tv);
  sym(HC, kTT, kTV, -svt_t);
  sym(HC, kTT, kUU, 1.0);
  sym(HC, kUT, kTU, -1.0);
  sym(HC, kVT, kTV, -svt_v);
  sym(HS, kTT, kTT, -tu * svt_tt);
  sym(HS, kTT, kVT, -tu * svt_tv);
  sym(HS, kTT, kTU, -svt_t);
  sym(HS, kTT, kUV, -1.0);
  sym(HS, kUT, kTV, 1.0);
  sym(HS, kVT, kTU, -svt_v);
  const double rho = C * C + S * S;
  const V7 u = C * gS - S * gC, w = C * gC + S * gS;
  TwistDerivatives out;
  out.value = std::atan2(S, C);
  out.grad = u / rho;
  out.hess = (C * HS - S * HC) / rho - (u * w.transpose() + w * u.transpose()) / (rho * rho);
  return out;
}

/// The whole stencil with plain doubles (energy values; Model::elastic_energy takes the
/// derivatives of the same functions).
inline BendTwist<double> bend_twist(const EdgeFrame<double>& f0, const EdgeFrame<double>& f1, double th0,
                                    double th1, double rest0, double rest1, const RodStiffness& k) {
  const V3<double>* a[3] = {&f0.t, &f0.u, &f0.v};
  const V3<double>* b[3] = {&f1.t, &f1.u, &f1.v};
  double d[kNumDots];
  for (int z = 0; z < kNumDots; ++z) d[z] = ad::dot(*a[kDotA[z]], *b[kDotB[z]]);
  const double L = rest0 + rest1;
  const double bend = bend_half(d[kTT], -d[kVT], d[kUT], th0, rest0 / (L * L), k) +
                      bend_half(d[kTT], d[kTV], -d[kTU], th1, rest1 / (L * L), k);
  const double tau = (th1 - th0) + reference_twist(d[kTT], d[kUT], d[kVT], d[kTU], d[kTV], d[kUU], d[kUV]);
  return {bend, (k.twist / L) * (tau * tau)};
}

inline BendTwist<double> bend_twist(const V3<double>& e0, const V3<double>& e1, double th0, double th1,
                                    const Vec3& t_ref0, const Vec3& u_ref0, const Vec3& t_ref1,
                                    const Vec3& u_ref1, double rest0, double rest1, const RodStiffness& k) {
  return bend_twist(edge_frame(e0, t_ref0, u_ref0), edge_frame(e1, t_ref1, u_ref1), th0, th1, rest0, rest1,
                    k);
}

/// The terminal-edge map Φ of a joint (method-notes §2.3): joint variables (q, ω, α, l) ->
/// the edge's two vertices x_a = q + p − e/2, x_b = q + p + e/2 and the material angle θ of the
/// edge relative to its reference director. World quantities: v = R(ω) F R_z(±α/2) v̂.
template <typename S>
struct TerminalOut {
  V3<S> xa, xb;
  S theta;
  V3<S> t, d1;
};

/// The terminal map from the joint's rotated vectors: `to_world(v̂)` = R(ω) F R_z(±α/2) v̂ for the
/// edge's local tangent, normal and offset (terminal_map below; terminal_derivatives takes a
/// cheaper `to_world` at ω = 0).
template <typename S, typename ToWorld>
inline TerminalOut<S> terminal_map_from(const ToWorld& to_world, const TerminalEdge& te, const Vec3& t_ref,
                                        const Vec3& u_ref, const V3<S>& q, const S& len) {
  TerminalOut<S> out;
  out.t = to_world(te.local_tangent);
  const V3<S> d2 = to_world(te.local_normal);
  const V3<S> p = to_world(te.local_offset);
  const V3<S> half_e = (0.5 * len) * out.t;
  out.xa = q + p - half_e;
  out.xb = q + p + half_e;
  out.d1 = ad::cross(d2, out.t);
  const V3<S> u = transport_from(t_ref, out.t, u_ref);
  out.theta = ad::signed_angle(u, out.d1, out.t);
  return out;
}

template <typename S>
inline TerminalOut<S> terminal_map(const Eigen::Matrix3d& F, const TerminalEdge& te, const Vec3& t_ref,
                                   const Vec3& u_ref, const V3<S>& q, const V3<S>& w, const S& alpha,
                                   const S& len) {
  using std::cos;
  using std::sin;
  const S phi = (0.5 * te.leaf_sign) * alpha;
  const S c = cos(phi), s = sin(phi);
  auto to_world = [&](const Vec3& v) {
    const S lx = c * v.x() - s * v.y();
    const S ly = s * v.x() + c * v.y();
    const S lz = S(v.z());
    const V3<S> f(F(0, 0) * lx + F(0, 1) * ly + F(0, 2) * lz, F(1, 0) * lx + F(1, 1) * ly + F(1, 2) * lz,
                  F(2, 0) * lx + F(2, 1) * ly + F(2, 2) * lz);
    return ad::rotate(w, f);
  };
  return terminal_map_from<S>(to_world, te, t_ref, u_ref, q, len);
}

}  // namespace umbrella::simulate::kernels
