#pragma once
// Rotations written for both double and AD scalars. R(ω) is the exponential map (Rodrigues):
//   R(ω)v = v + A(s) ω×v + B(s) ω×(ω×v),  s = |ω|², A = sin θ/θ, B = (1 − cos θ)/θ².
// Near ω = 0 (where every Newton iteration evaluates derivatives, after the parametrisation
// reset of method-notes §2.3) A and B are evaluated by their Taylor series in s, which keeps
// the AD derivatives exact and free of the 0/0 of θ = |ω|.
#include "autodiff.hpp"

namespace umbrella::simulate::ad {

template <typename S>
inline void rodrigues_coefficients(const S& s, S& A, S& B) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (value(s) < 1e-4) {
    A = 1.0 - s * (1.0 / 6.0 - s * (1.0 / 120.0 - s * (1.0 / 5040.0)));
    B = 0.5 - s * (1.0 / 24.0 - s * (1.0 / 720.0 - s * (1.0 / 40320.0)));
  } else {
    const S th = sqrt(s);
    A = sin(th) / th;
    B = (1.0 - cos(th)) / s;
  }
}

/// R(ω) v for a rotation vector ω (Rodrigues, any scalar type).
template <typename S>
inline V3<S> rotate_rodrigues(const V3<S>& w, const V3<S>& v) {
  S A, B;
  rodrigues_coefficients(dot(w, w), A, B);
  const V3<S> wv = cross(w, v);
  return v + A * wv + B * cross(w, wv);
}

template <typename S>
inline V3<S> rotate(const V3<S>& w, const V3<S>& v) {
  return rotate_rodrigues(w, v);
}

/// i0 when w is exactly the AD variables (i0, i0 + 1, i0 + 2) at the value 0, else −1.
template <int N>
inline int zero_rotation_variables(const V3<D2<N>>& w) {
  const D2<N>* c[3] = {&w.x, &w.y, &w.z};
  int i0 = -1;
  for (int k = 0; k < N && i0 < 0; ++k)
    if (c[0]->g[k] == 1.0) i0 = k;
  if (i0 < 0 || i0 + 2 >= N) return -1;
  for (int a = 0; a < 3; ++a) {
    if (c[a]->v != 0.0 || !c[a]->h.isZero(0.0)) return -1;
    for (int k = 0; k < N; ++k)
      if (c[a]->g[k] != (k == i0 + a ? 1.0 : 0.0)) return -1;
  }
  return i0;
}

/// R(ω) v and its derivatives at ω = 0 where ω are the variables i0..i0+2: to second order
/// R(ω)v = v + ω×v + ½ ω×(ω×v), so with e_a the unit vectors
///   ∂_k = v_k + [k = i0+a] e_a×v,
///   ∂_k∂_l = v_kl + [k = i0+a] e_a×v_l + [l = i0+b] e_b×v_k + [both] ½(e_a×(e_b×v) + e_b×(e_a×v)).
/// Every Newton iteration evaluates the joints' rotations at ω = 0 (the parametrisation reset,
/// method-notes §2.3): this closed form replaces the Rodrigues series in D2 arithmetic there.
template <int N>
inline V3<D2<N>> rotate_at_zero(int i0, const V3<D2<N>>& v) {
  using Vec = Eigen::Vector3d;
  auto ecross = [](int a, const Vec& u) { return Vec(Vec::Unit(a).cross(u)); };
  V3<D2<N>> r = v;
  D2<N>* rc[3] = {&r.x, &r.y, &r.z};
  const Vec v0(v.x.v, v.y.v, v.z.v);
  for (int a = 0; a < 3; ++a) {
    const Vec c = ecross(a, v0);
    for (int i = 0; i < 3; ++i) rc[i]->g[i0 + a] += c[i];
  }
  for (int l = 0; l < N; ++l) {
    const Vec vl(v.x.g[l], v.y.g[l], v.z.g[l]);
    if (vl.isZero(0.0)) continue;
    for (int a = 0; a < 3; ++a) {
      const Vec c = ecross(a, vl);
      for (int i = 0; i < 3; ++i) {
        rc[i]->h(i0 + a, l) += c[i];
        rc[i]->h(l, i0 + a) += c[i];
      }
    }
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const Vec c = 0.5 * (ecross(a, ecross(b, v0)) + ecross(b, ecross(a, v0)));
      for (int i = 0; i < 3; ++i) rc[i]->h(i0 + a, i0 + b) += c[i];
    }
  return r;
}

/// R(ω) v in D2 arithmetic: the closed form at ω = 0 when ω are plain variables there, else
/// Rodrigues.
template <int N>
inline V3<D2<N>> rotate(const V3<D2<N>>& w, const V3<D2<N>>& v) {
  const int i0 = zero_rotation_variables(w);
  return i0 >= 0 ? rotate_at_zero(i0, v) : rotate_rodrigues(w, v);
}

/// Parallel transport of v from unit a to unit b (rotation about a×b taking a to b).
template <typename S>
inline V3<S> transport(const V3<S>& a, const V3<S>& b, const V3<S>& v) {
  const V3<S> k = cross(a, b);
  const S c = dot(a, b);
  return c * v + cross(k, v) + (dot(k, v) / (1.0 + c)) * k;
}

/// Signed angle from u to w about the unit axis t (u, w ⟂ t).
template <typename S>
inline S signed_angle(const V3<S>& u, const V3<S>& w, const V3<S>& t) {
  using std::atan2;
  return atan2(dot(cross(u, w), t), dot(u, w));
}

}  // namespace umbrella::simulate::ad
