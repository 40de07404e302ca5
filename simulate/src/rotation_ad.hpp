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

/// R(ω) v for a rotation vector ω.
template <typename S>
inline V3<S> rotate(const V3<S>& w, const V3<S>& v) {
  S A, B;
  rodrigues_coefficients(dot(w, w), A, B);
  const V3<S> wv = cross(w, v);
  return v + A * wv + B * cross(w, wv);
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
