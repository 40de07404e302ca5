#pragma once
// Templated kernels of the rod model, usable with double (energy values in line searches) and
// with ad::D2<N> (gradients and Hessians). See model.hpp for the variable layout.
#include <Eigen/Core>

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

template <typename S>
inline BendTwist<S> bend_twist(const V3<S>& e0, const V3<S>& e1, const S& th0, const S& th1,
                               const Vec3& t_ref0, const Vec3& u_ref0, const Vec3& t_ref1, const Vec3& u_ref1,
                               double rest0, double rest1, const RodStiffness& k) {
  const S l0 = ad::norm(e0), l1 = ad::norm(e1);
  const V3<S> t0 = (1.0 / l0) * e0, t1 = (1.0 / l1) * e1;
  const V3<S> d1_0 = material_d1(t0, th0, t_ref0, u_ref0);
  const V3<S> d1_1 = material_d1(t1, th1, t_ref1, u_ref1);
  const V3<S> d2_0 = ad::cross(t0, d1_0), d2_1 = ad::cross(t1, d1_1);
  const V3<S> kb = (2.0 / (l0 * l1 + ad::dot(e0, e1))) * ad::cross(e0, e1);
  const double L = rest0 + rest1;
  const S a0 = ad::dot(kb, d2_0), b0 = ad::dot(kb, d1_0);
  const S a1 = ad::dot(kb, d2_1), b1 = ad::dot(kb, d1_1);
  const S bend = (rest0 / (L * L)) * (k.bend_stiff * (a0 * a0) + k.bend_soft * (b0 * b0)) +
                 (rest1 / (L * L)) * (k.bend_stiff * (a1 * a1) + k.bend_soft * (b1 * b1));
  const V3<S> transported = ad::transport(t0, t1, d1_0);
  const S tau = ad::signed_angle(transported, d1_1, t1);
  const S twist = (k.twist / L) * (tau * tau);
  return {bend, twist};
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
  TerminalOut<S> out;
  out.t = to_world(te.local_tangent);
  const V3<S> d2 = to_world(te.local_normal);
  const V3<S> p = to_world(te.local_offset);
  const V3<S> half_e = (0.5 * len) * out.t;
  out.xa = q + p - half_e;
  out.xb = q + p + half_e;
  out.d1 = ad::cross(d2, out.t);
  const V3<S> u = ad::transport(V3<S>::constant(t_ref), out.t, V3<S>::constant(u_ref));
  out.theta = ad::signed_angle(u, out.d1, out.t);
  return out;
}

}  // namespace umbrella::simulate::kernels
