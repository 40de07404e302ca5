// The hand-derived derivatives of the bending and twisting stencil (rod_kernels.hpp, used by the
// Hessian assembly) against forward-mode AD of the templated kernels they replace, at random
// inputs (the relative error is at round-off level: both are exact derivatives of one function),
// and against central differences of the plain-double kernels with a step sweep.
#include <gtest/gtest.h>

#include <random>

#include "autodiff.hpp"
#include "rod_kernels.hpp"
#include "rotation_ad.hpp"

namespace umbrella::simulate::kernels {
namespace {
using ad::D2;

double rel(double a, double b, double scale) {
  return std::abs(a - b) / std::max(scale, 1e-300);
}

RodStiffness stiffness() {
  RodStiffness k;
  k.bend_stiff = 3.7;
  k.bend_soft = 0.9;
  k.twist = 1.3;
  k.stretch = 10;
  return k;
}

TEST(RodKernels, BendHalfDerivativesMatchAD) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  const RodStiffness k = stiffness();
  for (int trial = 0; trial < 200; ++trial) {
    const double dtt = 0.5 + 0.5 * std::abs(U(rng)), x1 = U(rng), x2 = U(rng), th = 4 * U(rng);
    for (double sq : {1.0, -1.0})
      for (double sp : {1.0, -1.0}) {
        const BendHalfDerivatives h = bend_half_derivatives(dtt, x1, x2, th, sq, sp, 0.7, k);
        using S = D2<4>;
        const S a = bend_half(S::variable(dtt, 0), sp * S::variable(x2, 2), sq * S::variable(x1, 1),
                              S::variable(th, 3), 0.7, k);
        const double gs = a.g.cwiseAbs().maxCoeff() + 1e-12, hs = a.h.cwiseAbs().maxCoeff() + 1e-12;
        EXPECT_LT(rel(h.value, a.v, std::abs(a.v) + 1e-12), 1e-12);
        for (int i = 0; i < 4; ++i) {
          EXPECT_LT(rel(h.grad[i], a.g[i], gs), 1e-12) << "trial " << trial << " i " << i;
          for (int j = 0; j < 4; ++j) EXPECT_LT(rel(h.hess(i, j), a.h(i, j), hs), 1e-12) << i << "," << j;
        }
      }
  }
}

// Dot products of two random orthonormal frames (near each other, as in a rod).
void random_dots(std::mt19937& rng, double* d) {
  std::normal_distribution<double> N(0, 1);
  auto frame = [&](const Eigen::Vector3d& t0, double spread) {
    Eigen::Vector3d t = (t0 + spread * Eigen::Vector3d(N(rng), N(rng), N(rng))).normalized();
    Eigen::Vector3d u = Eigen::Vector3d(N(rng), N(rng), N(rng)).cross(t).normalized();
    return std::array<Eigen::Vector3d, 3>{t, u, t.cross(u)};
  };
  const auto f0 = frame(Eigen::Vector3d::UnitX(), 0.1), f1 = frame(f0[0], 0.3);
  for (int z = 0; z < kNumDots; ++z) d[z] = f0[kDotA[z]].dot(f1[kDotB[z]]);
}

TEST(RodKernels, TwistDerivativesMatchAD) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    double d[kNumDots];
    random_dots(rng, d);
    const TwistDerivatives h = reference_twist_derivatives(d);
    using S = D2<7>;
    S v[kNumDots];
    for (int z = 0; z < kNumDots; ++z) v[z] = S::variable(d[z], z);
    const S a = reference_twist(v[kTT], v[kUT], v[kVT], v[kTU], v[kTV], v[kUU], v[kUV]);
    const double gs = a.g.cwiseAbs().maxCoeff() + 1e-12, hs = a.h.cwiseAbs().maxCoeff() + 1e-12;
    EXPECT_LT(std::abs(h.value - a.v), 1e-14);
    EXPECT_LT((h.grad - a.g).cwiseAbs().maxCoeff() / gs, 1e-11) << "trial " << trial;
    EXPECT_LT((h.hess - a.h).cwiseAbs().maxCoeff() / hs, 1e-11) << "trial " << trial;
  }
}

// Independent of AD: central differences of the hand gradient give the hand Hessian, and of the
// value give the gradient, over a sweep of steps (the best step's error is small, and the error
// falls then rises as the step shrinks: truncation, then round-off).
TEST(RodKernels, TwistAndBendDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(13);
  double d[kNumDots];
  random_dots(rng, d);
  const TwistDerivatives h = reference_twist_derivatives(d);
  double best_g = 1, best_h = 1;
  for (double step = 1e-2; step > 1e-9; step /= 10) {
    double eg = 0, eh = 0;
    for (int i = 0; i < kNumDots; ++i) {
      double p[kNumDots], m[kNumDots];
      std::copy(d, d + kNumDots, p);
      std::copy(d, d + kNumDots, m);
      p[i] += step;
      m[i] -= step;
      const TwistDerivatives hp = reference_twist_derivatives(p), hm = reference_twist_derivatives(m);
      eg = std::max(eg, std::abs((hp.value - hm.value) / (2 * step) - h.grad[i]));
      eh = std::max(eh, ((hp.grad - hm.grad) / (2 * step) - h.hess.col(i)).cwiseAbs().maxCoeff());
    }
    best_g = std::min(best_g, eg / h.grad.cwiseAbs().maxCoeff());
    best_h = std::min(best_h, eh / h.hess.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(best_g, 1e-8);
  EXPECT_LT(best_h, 1e-7);

  const RodStiffness k = stiffness();
  const double x[4] = {0.8, 0.2, -0.3, 0.7};
  const BendHalfDerivatives b = bend_half_derivatives(x[0], x[1], x[2], x[3], -1.0, 1.0, 0.5, k);
  double best_bh = 1;
  for (double step = 1e-2; step > 1e-9; step /= 10) {
    double eh = 0;
    for (int i = 0; i < 4; ++i) {
      double p[4] = {x[0], x[1], x[2], x[3]}, m[4] = {x[0], x[1], x[2], x[3]};
      p[i] += step;
      m[i] -= step;
      const auto bp = bend_half_derivatives(p[0], p[1], p[2], p[3], -1.0, 1.0, 0.5, k);
      const auto bm = bend_half_derivatives(m[0], m[1], m[2], m[3], -1.0, 1.0, 0.5, k);
      eh = std::max(eh, ((bp.grad - bm.grad) / (2 * step) - b.hess.col(i)).cwiseAbs().maxCoeff());
    }
    best_bh = std::min(best_bh, eh / b.hess.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(best_bh, 1e-7);
}

}  // namespace
}  // namespace umbrella::simulate::kernels

namespace umbrella::simulate::ad {
namespace {
// The closed form of R(ω)v at ω = 0 equals the Rodrigues series in D2 arithmetic, for a v that
// depends on other variables (as a joint's leaf vectors depend on its opening angle) and on ω.
TEST(RotationAD, ClosedFormAtZeroMatchesRodrigues) {
  using S = D2<6>;
  std::mt19937 rng(21);
  std::normal_distribution<double> N(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const int i0 = trial % 4;  // ω at variables i0..i0+2
    V3<S> w(S::variable(0.0, i0), S::variable(0.0, i0 + 1), S::variable(0.0, i0 + 2));
    const int other = (i0 + 3) % 6;
    const S alpha = S::variable(N(rng), other);
    const S wx = S::variable(0.0, i0);
    V3<S> v(cos(alpha) * N(rng) + 0.3 * wx, sin(alpha) * N(rng), alpha * alpha * N(rng) + wx * alpha);
    ASSERT_EQ(zero_rotation_variables(w), i0);
    const V3<S> a = rotate(w, v), b = rotate_rodrigues(w, v);
    for (const auto& [p, q] : {std::pair{a.x, b.x}, std::pair{a.y, b.y}, std::pair{a.z, b.z}}) {
      EXPECT_NEAR(p.v, q.v, 1e-14);
      EXPECT_LT((p.g - q.g).cwiseAbs().maxCoeff(), 1e-13) << "trial " << trial;
      EXPECT_LT((p.h - q.h).cwiseAbs().maxCoeff(), 1e-13) << "trial " << trial;
    }
  }
  // Not at zero, or not plain variables: the Rodrigues path.
  V3<S> w(S::variable(1e-3, 0), S::variable(0.0, 1), S::variable(0.0, 2));
  EXPECT_EQ(zero_rotation_variables(w), -1);
  V3<S> w2(S::variable(0.0, 0), S::variable(0.0, 2), S::variable(0.0, 1));
  EXPECT_EQ(zero_rotation_variables(w2), -1);
}
}  // namespace
}  // namespace umbrella::simulate::ad
