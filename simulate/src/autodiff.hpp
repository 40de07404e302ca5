#pragma once
// Forward-mode automatic differentiation to second order with a compile-time number of
// variables N: a value, its gradient and its (symmetric) Hessian. Used for the small stencils of
// the rod, joint-map and actuator energies, whose Hessians would otherwise need long hand
// derivations (method-notes §2.2–§2.4). Cost per operation is O(N²), so stencils are written in
// as few variables as possible (e.g. edge vectors rather than vertices).
#include <Eigen/Core>
#include <cmath>

namespace umbrella::simulate::ad {

template <int N>
struct D2 {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  struct NoInit {};
  double v = 0;
  Vec g;
  Mat h;

  D2() : g(Vec::Zero()), h(Mat::Zero()) {}
  D2(double x) : v(x), g(Vec::Zero()), h(Mat::Zero()) {}  // NOLINT: constants convert implicitly
  /// Uninitialised derivatives, for results that overwrite every entry.
  explicit D2(NoInit) {}
  static D2 variable(double x, int i) {
    D2 r(x);
    r.g[i] = 1.0;
    return r;
  }
};

// The operations below write every entry of the result once, in plain loops over the
// (column-major) Hessian that the compiler vectorises; no temporaries for outer products. This is
// the inner loop of every Hessian assembly (issue 3 "speed").

// Chain rule for a scalar function f with f', f'' at a.v.
template <int N>
inline D2<N> apply(const D2<N>& a, double f, double df, double ddf) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = f;
  r.g = df * a.g;
  for (int j = 0; j < N; ++j) {
    const double gj = ddf * a.g[j];
    for (int i = 0; i < N; ++i) r.h(i, j) = df * a.h(i, j) + gj * a.g[i];
  }
  return r;
}

template <int N>
inline D2<N> operator+(const D2<N>& a, const D2<N>& b) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = a.v + b.v;
  r.g = a.g + b.g;
  r.h = a.h + b.h;
  return r;
}
template <int N>
inline D2<N> operator-(const D2<N>& a, const D2<N>& b) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = a.v - b.v;
  r.g = a.g - b.g;
  r.h = a.h - b.h;
  return r;
}
template <int N>
inline D2<N> operator-(const D2<N>& a) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = -a.v;
  r.g = -a.g;
  r.h = -a.h;
  return r;
}
template <int N>
inline D2<N> operator*(const D2<N>& a, const D2<N>& b) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = a.v * b.v;
  r.g = a.v * b.g + b.v * a.g;
  for (int j = 0; j < N; ++j) {
    const double agj = a.g[j], bgj = b.g[j];
    for (int i = 0; i < N; ++i) r.h(i, j) = a.v * b.h(i, j) + b.v * a.h(i, j) + a.g[i] * bgj + b.g[i] * agj;
  }
  return r;
}
template <int N>
inline D2<N> operator*(double s, const D2<N>& a) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = s * a.v;
  r.g = s * a.g;
  r.h = s * a.h;
  return r;
}
template <int N>
inline D2<N> operator*(const D2<N>& a, double s) {
  return s * a;
}
template <int N>
inline D2<N> operator+(const D2<N>& a, double s) {
  D2<N> r = a;
  r.v += s;
  return r;
}
template <int N>
inline D2<N> operator+(double s, const D2<N>& a) {
  return a + s;
}
template <int N>
inline D2<N> operator-(const D2<N>& a, double s) {
  D2<N> r = a;
  r.v -= s;
  return r;
}
template <int N>
inline D2<N> operator-(double s, const D2<N>& a) {
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = s - a.v;
  r.g = -a.g;
  r.h = -a.h;
  return r;
}
template <int N>
inline D2<N> inv(const D2<N>& a) {
  const double i = 1.0 / a.v;
  return apply(a, i, -i * i, 2 * i * i * i);
}
template <int N>
inline D2<N> operator/(const D2<N>& a, const D2<N>& b) {
  return a * inv(b);
}
template <int N>
inline D2<N> operator/(const D2<N>& a, double s) {
  return (1.0 / s) * a;
}
template <int N>
inline D2<N> operator/(double s, const D2<N>& a) {
  const double i = 1.0 / a.v;
  return apply(a, s * i, -s * i * i, 2 * s * i * i * i);
}
template <int N>
inline D2<N>& operator+=(D2<N>& a, const D2<N>& b) {
  a.v += b.v;
  a.g += b.g;
  a.h += b.h;
  return a;
}
template <int N>
inline D2<N> sqrt(const D2<N>& a) {
  const double s = std::sqrt(a.v);
  return apply(a, s, 0.5 / s, -0.25 / (s * a.v));
}
template <int N>
inline D2<N> sin(const D2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return apply(a, s, c, -s);
}
template <int N>
inline D2<N> cos(const D2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return apply(a, c, -s, -c);
}
template <int N>
inline D2<N> log(const D2<N>& a) {
  return apply(a, std::log(a.v), 1.0 / a.v, -1.0 / (a.v * a.v));
}
/// atan2(y, x) with exact first and second derivatives.
template <int N>
inline D2<N> atan2(const D2<N>& y, const D2<N>& x) {
  const double r2 = x.v * x.v + y.v * y.v;
  D2<N> r{typename D2<N>::NoInit{}};
  r.v = std::atan2(y.v, x.v);
  // dθ = (x dy − y dx) / r²
  const double ax = -y.v / r2, ay = x.v / r2;
  r.g = ax * x.g + ay * y.g;
  // Second derivatives of atan2 w.r.t. (x, y).
  const double r4 = r2 * r2;
  const double hxx = 2 * x.v * y.v / r4, hyy = -2 * x.v * y.v / r4, hxy = (y.v * y.v - x.v * x.v) / r4;
  for (int j = 0; j < N; ++j) {
    const double xj = x.g[j], yj = y.g[j];
    const double cx = hxx * xj + hxy * yj, cy = hxy * xj + hyy * yj;
    for (int i = 0; i < N; ++i) r.h(i, j) = ax * x.h(i, j) + ay * y.h(i, j) + x.g[i] * cx + y.g[i] * cy;
  }
  return r;
}

// ---- First order only -----------------------------------------------------------------------
// D1<N>: a value and its gradient, for evaluations that need no Hessian (the gradient at a trial
// point of the curvilinear line search). Every gradient is formed by the same expression as D2's
// first-order part, so a D1 gradient equals the D2 one bit for bit, at O(N) per operation.
template <int N>
struct D1 {
  using Vec = Eigen::Matrix<double, N, 1>;
  struct NoInit {};
  double v = 0;
  Vec g;

  D1() : g(Vec::Zero()) {}
  D1(double x) : v(x), g(Vec::Zero()) {}  // NOLINT: constants convert implicitly
  explicit D1(NoInit) {}
  static D1 variable(double x, int i) {
    D1 r(x);
    r.g[i] = 1.0;
    return r;
  }
};

template <int N>
inline D1<N> apply(const D1<N>& a, double f, double df) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = f;
  r.g = df * a.g;
  return r;
}
/// The chain rule's second-order signature (f'' unused), for code generic over D1 and D2.
template <int N>
inline D1<N> apply(const D1<N>& a, double f, double df, double /*ddf*/) {
  return apply(a, f, df);
}
template <int N>
inline D1<N> operator+(const D1<N>& a, const D1<N>& b) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = a.v + b.v;
  r.g = a.g + b.g;
  return r;
}
template <int N>
inline D1<N> operator-(const D1<N>& a, const D1<N>& b) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = a.v - b.v;
  r.g = a.g - b.g;
  return r;
}
template <int N>
inline D1<N> operator-(const D1<N>& a) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = -a.v;
  r.g = -a.g;
  return r;
}
template <int N>
inline D1<N> operator*(const D1<N>& a, const D1<N>& b) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = a.v * b.v;
  r.g = a.v * b.g + b.v * a.g;
  return r;
}
template <int N>
inline D1<N> operator*(double s, const D1<N>& a) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = s * a.v;
  r.g = s * a.g;
  return r;
}
template <int N>
inline D1<N> operator*(const D1<N>& a, double s) {
  return s * a;
}
template <int N>
inline D1<N> operator+(const D1<N>& a, double s) {
  D1<N> r = a;
  r.v += s;
  return r;
}
template <int N>
inline D1<N> operator+(double s, const D1<N>& a) {
  return a + s;
}
template <int N>
inline D1<N> operator-(const D1<N>& a, double s) {
  D1<N> r = a;
  r.v -= s;
  return r;
}
template <int N>
inline D1<N> operator-(double s, const D1<N>& a) {
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = s - a.v;
  r.g = -a.g;
  return r;
}
template <int N>
inline D1<N> inv(const D1<N>& a) {
  const double i = 1.0 / a.v;
  return apply(a, i, -i * i);
}
template <int N>
inline D1<N> operator/(const D1<N>& a, const D1<N>& b) {
  return a * inv(b);
}
template <int N>
inline D1<N> operator/(const D1<N>& a, double s) {
  return (1.0 / s) * a;
}
template <int N>
inline D1<N> operator/(double s, const D1<N>& a) {
  const double i = 1.0 / a.v;
  return apply(a, s * i, -s * i * i);
}
template <int N>
inline D1<N>& operator+=(D1<N>& a, const D1<N>& b) {
  a.v += b.v;
  a.g += b.g;
  return a;
}
template <int N>
inline D1<N> sqrt(const D1<N>& a) {
  const double s = std::sqrt(a.v);
  return apply(a, s, 0.5 / s);
}
template <int N>
inline D1<N> sin(const D1<N>& a) {
  return apply(a, std::sin(a.v), std::cos(a.v));
}
template <int N>
inline D1<N> cos(const D1<N>& a) {
  return apply(a, std::cos(a.v), -std::sin(a.v));
}
template <int N>
inline D1<N> atan2(const D1<N>& y, const D1<N>& x) {
  const double r2 = x.v * x.v + y.v * y.v;
  D1<N> r{typename D1<N>::NoInit{}};
  r.v = std::atan2(y.v, x.v);
  const double ax = -y.v / r2, ay = x.v / r2;
  r.g = ax * x.g + ay * y.g;
  return r;
}
template <int N>
inline double value(const D1<N>& x) {
  return x.v;
}

// Scalar overloads so that templated energy code compiles for double as well.
inline double inv(double a) {
  return 1.0 / a;
}

inline double value(double x) {
  return x;
}
template <int N>
inline double value(const D2<N>& x) {
  return x.v;
}

/// Small 3-vector of scalars (double or D2) with the operations the stencils need.
template <typename S>
struct V3 {
  S x, y, z;
  V3() : x(0.0), y(0.0), z(0.0) {}
  V3(S a, S b, S c) : x(a), y(b), z(c) {}
  template <typename Derived>
  static V3 constant(const Eigen::MatrixBase<Derived>& v) {
    return V3(S(v[0]), S(v[1]), S(v[2]));
  }
  S operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
template <typename S>
inline V3<S> operator+(const V3<S>& a, const V3<S>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <typename S>
inline V3<S> operator-(const V3<S>& a, const V3<S>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <typename S>
inline V3<S> operator-(const V3<S>& a) {
  return {-a.x, -a.y, -a.z};
}
template <typename S, typename T>
inline V3<S> operator*(const T& s, const V3<S>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <typename S>
inline S dot(const V3<S>& a, const V3<S>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <typename S>
inline V3<S> cross(const V3<S>& a, const V3<S>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <typename S>
inline S norm(const V3<S>& a) {
  using std::sqrt;
  return sqrt(dot(a, a));
}

// Mixed constant/variable products: a constant vector costs a scale per component instead of
// the full product rule (the reference frames of the rods are constants of every stencil).
template <typename S>
inline S dot(const Eigen::Vector3d& a, const V3<S>& b) {
  return a.x() * b.x + a.y() * b.y + a.z() * b.z;
}
template <typename S>
inline V3<S> cross(const Eigen::Vector3d& a, const V3<S>& b) {
  return {a.y() * b.z - a.z() * b.y, a.z() * b.x - a.x() * b.z, a.x() * b.y - a.y() * b.x};
}
template <typename S>
inline V3<S> cross(const V3<S>& a, const Eigen::Vector3d& b) {
  return {b.z() * a.y - b.y() * a.z, b.x() * a.z - b.z() * a.x, b.y() * a.x - b.x() * a.y};
}
template <typename S>
inline V3<S> scale(const S& s, const Eigen::Vector3d& a) {
  return {a.x() * s, a.y() * s, a.z() * s};
}

}  // namespace umbrella::simulate::ad
