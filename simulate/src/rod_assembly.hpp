// Private to simulate/: the segment-wise rod assembly of Model::elastic_energy (model_energy.cpp) —
// the banded full-coordinate Hessian of one segment, its triplet plan, the bending/twisting
// stencil's hand-written derivatives and the segment-parallel loop.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <thread>
#include <type_traits>
#include <vector>

#include "model_terminals.hpp"
#include "umbrella/core/error.hpp"
#ifdef _OPENMP
#include <omp.h>
#endif

namespace umbrella::simulate::model_detail {

// ---- Rod assembly (issue 3 "speed") ---------------------------------------------------------
// Full coordinates of one segment with n edges, interleaved per vertex ("unit" v): x_v at 4v..4v+2
// and θ_v at 4v+3 (there is no θ_n). Every stencil couples units at most two apart, so a segment's
// full-coordinate Hessian is a symmetric band of 4×4 blocks between units v and v + d, d = 0..2.
// All stencils add into the band with identity maps; the terminal-edge chain rule is applied once
// per segment end instead of once per stencil, and each segment writes a fixed number of
// triplets at a fixed offset (no per-thread lists, no merging, the same order every call).
constexpr int full_x(int v, int k) {
  return 4 * v + k;
}
constexpr int full_theta(int e) {
  return 4 * e + 3;
}

class Band {
 public:
  void reset(int n) {
    n_ = n;
    b_.assign(static_cast<std::size_t>(n + 1) * 48, 0.0);
  }
  int full_size() const { return 4 * n_ + 3; }
  /// Entry (fa, fb) for unit(fa) <= unit(fb) <= unit(fa) + 2.
  double& at(int fa, int fb) { return b_[index(fa, fb)]; }
  /// Either order; zero outside the band.
  double get(int fa, int fb) const {
    if (fa / 4 > fb / 4) std::swap(fa, fb);
    return fb / 4 - fa / 4 > 2 ? 0.0 : b_[index(fa, fb)];
  }
  template <int K>
  void add(const std::array<int, K>& f, const Eigen::Matrix<double, K, K>& H) {
    for (int b = 0; b < K; ++b)
      for (int a = 0; a < K; ++a)
        if (f[a] / 4 <= f[b] / 4) at(f[a], f[b]) += H(a, b);
  }
  /// Adds a stencil's K × K block through a precomputed table (entries < 0 are skipped): entry
  /// (a, b) goes to data()[shift + table[a + K b]].
  template <int K>
  void add(const std::array<int, K * K>& table, std::size_t shift, const Eigen::Matrix<double, K, K>& H) {
    double* d = b_.data() + shift;
    for (int j = 0; j < K * K; ++j)
      if (table[j] >= 0) d[table[j]] += H.data()[j];
  }
  const double* data() const { return b_.data(); }
  /// Storage index of entry (fa, fb) in either order; −1 outside the band.
  static int index_any(int fa, int fb) {
    if (fa / 4 > fb / 4) std::swap(fa, fb);
    return fb / 4 - fa / 4 > 2 ? -1 : static_cast<int>(index(fa, fb));
  }
  static std::size_t index(int fa, int fb) {
    return static_cast<std::size_t>(((fa / 4) * 3 + (fb / 4 - fa / 4)) * 16 + (fa % 4) * 4 + fb % 4);
  }

 private:
  int n_ = 0;
  std::vector<double> b_;
};

inline std::array<int, 11> bend_coords(int i) {
  std::array<int, 11> f{};
  for (int k = 0; k < 3; ++k) {
    f[k] = full_x(i - 1, k);
    f[3 + k] = full_x(i, k);
    f[6 + k] = full_x(i + 1, k);
  }
  f[9] = full_theta(i - 1);
  f[10] = full_theta(i);
  return f;
}
inline std::array<int, 6> stretch_coords(int e) {
  return {full_x(e, 0), full_x(e, 1), full_x(e, 2), full_x(e + 1, 0), full_x(e + 1, 1), full_x(e + 1, 2)};
}

// Where a full coordinate lives: >= 0 a free variable (offset from the segment's first dof), or
// −1 − c for output c of the segment's start terminal, −8 − c for its end terminal.
inline int classify(int n, int f) {
  const int v = f / 4, k = f % 4;
  if (k == 3) {
    if (v == 0) return -1 - 6;
    if (v == n - 1) return -8 - 6;
    return 3 * (n - 3) + v - 1;
  }
  if (v <= 1) return -1 - ((v == 0 ? 0 : 3) + k);
  if (v >= n - 1) return -8 - ((v == n - 1 ? 0 : 3) + k);
  return 3 * (v - 2) + k;
}

// The triplets one segment emits, a function of n only: free-free band entries (both orders)
// and, per end, the 8 × 8 joint block and the joint × nearby-free blocks.
struct SegmentPlan {
  int n = 0;
  std::vector<std::pair<int, int>> free_pairs;  ///< full coordinates, emission order
  std::array<std::array<int, 7>, 2> outputs{};  ///< full coordinates of each end's map outputs
  std::array<std::vector<int>, 2> near;         ///< free full coordinates coupled with an end
  int count = 0;
  // Precomputed indices (band storage, offsets of free variables from the segment's first dof).
  struct Entry {
    int band, row, col;
  };
  std::vector<Entry> free_entries;                   ///< per free pair
  std::vector<Entry> free_entries_lower;             ///< those with row >= col
  std::vector<std::pair<int, int>> free_grad;        ///< (full coordinate, dof offset)
  std::array<std::array<int, 49>, 2> output_band{};  ///< band index of (O[a], O[b]), a + 7b
  std::array<std::vector<int>, 2> near_band;         ///< band index of (O[a], near[j]), a + 7j
  std::array<std::vector<int>, 2> near_offset;       ///< dof offset of near[j]
  std::array<int, 121> bend_table{};                 ///< bend stencil i = 1
  std::array<int, 36> stretch_table{};               ///< stretch of edge 0
};

inline SegmentPlan make_plan(int n) {
  SegmentPlan p;
  p.n = n;
  Band mask;
  mask.reset(n);
  for (int i = 1; i <= n - 1; ++i) mask.add<11>(bend_coords(i), Eigen::Matrix<double, 11, 11>::Ones());
  for (int e = 1; e <= n - 2; ++e) mask.add<6>(stretch_coords(e), Eigen::Matrix<double, 6, 6>::Ones());
  const int F = mask.full_size();
  for (int fa = 0; fa < F; ++fa) {
    const int ca = classify(n, fa);
    if (ca >= 0) continue;
    p.outputs[ca >= -7 ? 0 : 1][ca >= -7 ? -1 - ca : -8 - ca] = fa;
  }
  for (int fa = 0; fa < F; ++fa)
    for (int fb = fa / 4 * 4; fb < F && fb / 4 <= fa / 4 + 2; ++fb) {
      if (mask.get(fa, fb) == 0.0) continue;
      const int ca = classify(n, fa), cb = classify(n, fb);
      if (ca >= 0 && cb >= 0) {
        p.free_pairs.emplace_back(fa, fb);
        if (fa / 4 != fb / 4) p.free_pairs.emplace_back(fb, fa);
      }
    }
  for (int end = 0; end < 2; ++end) {
    for (int f = 0; f < F; ++f) {
      if (classify(n, f) < 0) continue;
      bool coupled = false;
      for (int o : p.outputs[end]) coupled = coupled || mask.get(o, f) != 0.0;
      if (coupled) p.near[end].push_back(f);
    }
  }
  p.count = static_cast<int>(p.free_pairs.size());
  for (int end = 0; end < 2; ++end) p.count += 64 + 2 * 8 * static_cast<int>(p.near[end].size());
  for (const auto& [fa, fb] : p.free_pairs)
    p.free_entries.push_back({Band::index_any(fa, fb), classify(n, fa), classify(n, fb)});
  for (const auto& en : p.free_entries)
    if (en.row >= en.col) p.free_entries_lower.push_back(en);
  for (int f = 0; f < F; ++f)
    if (classify(n, f) >= 0) p.free_grad.emplace_back(f, classify(n, f));
  for (int end = 0; end < 2; ++end) {
    const auto& O = p.outputs[end];
    for (int b = 0; b < 7; ++b)
      for (int a = 0; a < 7; ++a) p.output_band[end][a + 7 * b] = Band::index_any(O[a], O[b]);
    for (int f : p.near[end]) {
      for (int a = 0; a < 7; ++a) p.near_band[end].push_back(Band::index_any(O[a], f));
      p.near_offset[end].push_back(classify(n, f));
    }
  }
  // Stencil tables relative to their first unit: bend stencil i adds at 48 (i − 1) + table, the
  // stretch of edge e at 48 e + table.
  const auto fb1 = bend_coords(1);
  for (int b = 0; b < 11; ++b)
    for (int a = 0; a < 11; ++a)
      p.bend_table[a + 11 * b] =
          fb1[a] / 4 <= fb1[b] / 4 ? static_cast<int>(Band::index(fb1[a], fb1[b])) : -1;
  const auto fs0 = stretch_coords(0);
  for (int b = 0; b < 6; ++b)
    for (int a = 0; a < 6; ++a)
      p.stretch_table[a + 6 * b] =
          fs0[a] / 4 <= fs0[b] / 4 ? static_cast<int>(Band::index(fs0[a], fs0[b])) : -1;
  return p;
}

// Value, gradient and Hessian of one bending/twisting stencil over y = (e0, e1, θ0, θ1) from the
// two edges' frames (each a function of its own edge, with derivatives in 3 variables). The energy
// Φ(D, θ) is a function of the seven frame dot products D_z = a_z(e0)·b_z(e1) (rod_kernels.hpp);
// its derivatives come from two 4-variable and one 7-variable AD evaluation, and the chain rule
//   ∇²E = Jᵀ ∇²Φ J + Σ_z Φ_z ∇²D_z,  ∇²D_z = [Σ_c b_c ∇²a_c, J_aᵀ J_b; J_bᵀ J_a, Σ_c a_c ∇²b_c]
// is applied by hand.
// F: the frames' scalar, D2<3>, or D1<3> for the gradient alone (hess must then be null).
template <typename F>
inline double stencil_derivatives(const kernels::EdgeFrame<F>& f0, const kernels::EdgeFrame<F>& f1,
                                  double th0, double th1, double rest0, double rest1, const RodStiffness& k,
                                  Eigen::Matrix<double, 8, 1>& grad, Eigen::Matrix<double, 8, 8>* hess) {
  using kernels::kDotA;
  using kernels::kDotB;
  using kernels::kNumDots;
  using M3 = Eigen::Matrix3d;
  const V3<F>* fa[3] = {&f0.t, &f0.u, &f0.v};
  const V3<F>* fb[3] = {&f1.t, &f1.u, &f1.v};
  // Values and Jacobians (row c = component c) of the six frame vectors.
  Vec3 av[3], bv[3];
  M3 Ja[3], Jb[3];
  for (int i = 0; i < 3; ++i) {
    av[i] = value_of(*fa[i]);
    bv[i] = value_of(*fb[i]);
    Ja[i] << fa[i]->x.g.transpose(), fa[i]->y.g.transpose(), fa[i]->z.g.transpose();
    Jb[i] << fb[i]->x.g.transpose(), fb[i]->y.g.transpose(), fb[i]->z.g.transpose();
  }
  double d[kNumDots];
  for (int z = 0; z < kNumDots; ++z) d[z] = av[kDotA[z]].dot(bv[kDotB[z]]);

  // Φ over φ = (D_tt, D_ut, D_vt, D_tu, D_tv, D_uu, D_uv, θ0, θ1).
  const double L = rest0 + rest1;
  // Edge 0: Q = D_ut, P = −D_vt; edge 1: Q = −D_tu, P = D_tv (rod_kernels.hpp), in the slot order
  // (D_tt, D_ut | D_tu, D_vt | D_tv, θ) of map0 / map1 below.
  const kernels::BendHalfDerivatives b0 = kernels::bend_half_derivatives(
      d[kernels::kTT], d[kernels::kUT], d[kernels::kVT], th0, 1.0, -1.0, rest0 / (L * L), k);
  const kernels::BendHalfDerivatives b1 = kernels::bend_half_derivatives(
      d[kernels::kTT], d[kernels::kTU], d[kernels::kTV], th1, -1.0, 1.0, rest1 / (L * L), k);
  const kernels::TwistDerivatives m = kernels::reference_twist_derivatives(d);
  const double kt = k.twist / L;
  const double tau = (th1 - th0) + m.value;
  constexpr int P = kNumDots + 2;
  Eigen::Matrix<double, P, 1> pg = Eigen::Matrix<double, P, 1>::Zero();
  Eigen::Matrix<double, P, P> ph = Eigen::Matrix<double, P, P>::Zero();
  const int map0[4] = {kernels::kTT, kernels::kUT, kernels::kVT, kNumDots};
  const int map1[4] = {kernels::kTT, kernels::kTU, kernels::kTV, kNumDots + 1};
  for (int a = 0; a < 4; ++a) {
    pg[map0[a]] += b0.grad[a];
    pg[map1[a]] += b1.grad[a];
    for (int c = 0; c < 4; ++c) {
      ph(map0[a], map0[c]) += b0.hess(a, c);
      ph(map1[a], map1[c]) += b1.hess(a, c);
    }
  }
  // Twist κτ²: ∇ = 2κτ∇τ, ∇² = 2κ(∇τ∇τᵀ + τ∇²m), ∇τ = (∇m, −1, +1).
  Eigen::Matrix<double, P, 1> dtau;
  dtau << m.grad, -1.0, 1.0;
  pg += (2 * kt * tau) * dtau;
  ph += (2 * kt) * (dtau * dtau.transpose());
  ph.topLeftCorner<kNumDots, kNumDots>() += (2 * kt * tau) * m.hess;

  // Chain rule to y. With Jz = ∂D/∂(e0, e1) (7 × 6; θ enters Φ directly):
  //   ∇_e E = Jzᵀ Φ_D,  ∇²_ee E = Jzᵀ Φ_DD Jz + Σ_z Φ_z ∇²D_z,  ∇²_eθ E = Jzᵀ Φ_Dθ,  ∇²_θθ E = Φ_θθ,
  // and the coefficient vectors c_a = Σ_{z: a_z = a} Φ_z b_z (c_b likewise) give Σ_z Φ_z ∇²D_z.
  Vec3 ca[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()}, cb[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  Eigen::Matrix<double, kNumDots, 6> Jz;
  for (int z = 0; z < kNumDots; ++z) {
    const int ia = kDotA[z], ib = kDotB[z];
    ca[ia] += pg[z] * bv[ib];
    cb[ib] += pg[z] * av[ia];
    Jz.block<1, 3>(z, 0) = (Ja[ia].transpose() * bv[ib]).transpose();
    Jz.block<1, 3>(z, 3) = (Jb[ib].transpose() * av[ia]).transpose();
  }
  grad.head<6>() = Jz.transpose() * pg.head<kNumDots>();
  grad.tail<2>() = pg.tail<2>();
  const double energy = b0.value + b1.value + kt * tau * tau;
  if constexpr (!std::is_same_v<F, D2<3>>) {
    UMBRELLA_REQUIRE(!hess, "rod stencil: a Hessian needs second-order frames");
    return energy;
  } else {
    if (!hess) return energy;
    Eigen::Matrix<double, 8, 8>& H = *hess;
    const Eigen::Matrix<double, 6, kNumDots> JtH =
        Jz.transpose().lazyProduct(ph.topLeftCorner<kNumDots, kNumDots>());
    H.topLeftCorner<6, 6>().noalias() = JtH.lazyProduct(Jz);
    H.block<6, 2>(0, 6).noalias() = Jz.transpose().lazyProduct(ph.block<kNumDots, 2>(0, kNumDots));
    H.block<2, 6>(6, 0) = H.block<6, 2>(0, 6).transpose();
    H.bottomRightCorner<2, 2>() = ph.bottomRightCorner<2, 2>();
    M3 h00 = M3::Zero(), h11 = M3::Zero(), h01 = M3::Zero();
    for (int i = 0; i < 3; ++i) {
      h00 += ca[i].x() * fa[i]->x.h + ca[i].y() * fa[i]->y.h + ca[i].z() * fa[i]->z.h;
      h11 += cb[i].x() * fb[i]->x.h + cb[i].y() * fb[i]->y.h + cb[i].z() * fb[i]->z.h;
    }
    // Σ_z Φ_z J_aᵀ J_b = Σ_a J_aᵀ (Σ_{z: a_z = a} Φ_z J_b).
    for (int ia = 0; ia < 3; ++ia) {
      M3 acc = M3::Zero();
      for (int z = 0; z < kNumDots; ++z)
        if (kDotA[z] == ia) acc += pg[z] * Jb[kDotB[z]];
      h01.noalias() += Ja[ia].transpose() * acc;
    }
    H.block<3, 3>(0, 0) += h00;
    H.block<3, 3>(3, 3) += h11;
    H.block<3, 3>(0, 3) += h01;
    H.block<3, 3>(3, 0) += h01.transpose();
    return energy;
  }
}

// Maps a stencil's derivatives over (e0, e1, θ0, θ1), e0 = x_i − x_{i−1}, e1 = x_{i+1} − x_i, to its
// full variables [x_{i−1}, x_i, x_{i+1}, θ_{i−1}, θ_i].
inline void edges_to_vertices(const Eigen::Matrix<double, 8, 1>& g8, const Eigen::Matrix<double, 8, 8>* H8,
                              Eigen::Matrix<double, 11, 1>& g11, Eigen::Matrix<double, 11, 11>* H11) {
  // x_{i−1}: −e0; x_i: e0 − e1; x_{i+1}: e1; θ: identity.
  auto expand = [](const auto& col8, auto&& col11) {
    for (int c = 0; c < 3; ++c) {
      col11[c] = -col8[c];
      col11[3 + c] = col8[c] - col8[3 + c];
      col11[6 + c] = col8[3 + c];
    }
    col11[9] = col8[6];
    col11[10] = col8[7];
  };
  expand(g8, g11);
  if (!H8) return;
  Eigen::Matrix<double, 8, 11> T;  // H8 Aᵀ... by rows: T.col(j) from H8 rows
  for (int r = 0; r < 8; ++r) {
    Eigen::Matrix<double, 11, 1> row;
    expand(H8->row(r), row);
    T.row(r) = row.transpose();
  }
  for (int j = 0; j < 11; ++j) {
    Eigen::Matrix<double, 11, 1> col;
    expand(T.col(j), col);
    H11->col(j) = col;
  }
}

// Runs body(begin, end) over chunks of the segments [0, n) on up to max_threads() threads, the
// caller's included, taking chunks from a shared counter (a busy core does not hold the others
// up). The helper threads live for one call and never spin-wait: OpenMP's idle workers spin
// between parallel regions and take the core the serial parts (factorisation, line search) run on
// whenever another process is busy — twice slower than one thread on a shared 2-core machine.
// OMP_NUM_THREADS sets the thread count as before.
inline int max_threads() {
#ifdef _OPENMP
  return std::max(1, omp_get_max_threads());
#else
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
#endif
}

template <typename Body>
inline void parallel_segments(int n, const Body& body) {
  constexpr int kChunk = 8;
  const int threads = std::min(max_threads(), (n + 4 * kChunk - 1) / (4 * kChunk));
  if (threads <= 1) {
    body(0, n);
    return;
  }
  std::atomic<int> next{0};
  auto work = [&] {
    for (int b = next.fetch_add(kChunk); b < n; b = next.fetch_add(kChunk)) body(b, std::min(n, b + kChunk));
  };
  std::vector<std::thread> helpers;
  helpers.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) helpers.emplace_back(work);
  work();
  for (auto& h : helpers) h.join();
}

struct SegmentScratch {
  Band band;
  std::vector<double> gf;
  std::vector<Vec3> V;
  std::vector<double> th;
  std::vector<kernels::EdgeFrame<D2<3>>> frames;
  std::vector<kernels::EdgeFrame<ad::D1<3>>> frames_first_order;  // gradient-only evaluations
};

}  // namespace umbrella::simulate::model_detail
