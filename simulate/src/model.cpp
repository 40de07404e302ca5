#include "umbrella/simulate/model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "rod_kernels.hpp"
#ifdef _OPENMP
#include <omp.h>
#endif
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
using ad::D2;
using ad::V3;

void ModelOptions::validate() const {
  UMBRELLA_REQUIRE(edges_per_segment >= 5 && edges_per_segment <= 200,
                   "edges per segment (--subdivisions) must lie in [5, 200], got ", edges_per_segment);
  UMBRELLA_REQUIRE(std::isfinite(plate_stiffness_ratio) && plate_stiffness_ratio <= 1e8,
                   "plate stiffness ratio must be finite and <= 1e8, got ", plate_stiffness_ratio);
}

RodStiffness rectangle_stiffness(double E, double nu, double w, double t) {
  RodStiffness k;
  k.area = w * t;
  k.stretch = E * w * t;
  k.bend_stiff = E * t * w * w * w / 12.0;
  k.bend_soft = E * w * t * t * t / 12.0;
  // Saint-Venant torsion constant of a rectangle (a >= b); method-notes §2.2.
  const double a = std::max(w, t), b = std::min(w, t);
  const double J = a * b * b * b * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - std::pow(b / a, 4) / 12.0));
  const double G = E / (2.0 * (1.0 + nu));
  k.twist = G * J;
  k.inertia1 = w * t * t * t / 12.0;
  k.inertia2 = t * w * w * w / 12.0;
  return k;
}

namespace {
Eigen::Matrix3d rotation_z(double phi) {
  return Eigen::AngleAxisd(phi, Vec3::UnitZ()).toRotationMatrix();
}
Vec3 rotate_vec(const Vec3& w, const Vec3& v) {
  const V3<double> r = ad::rotate(V3<double>::constant(w), V3<double>::constant(v));
  return {r.x, r.y, r.z};
}
Vec3 to_vec(const V3<double>& v) {
  return {v.x, v.y, v.z};
}
template <int N>
Vec3 value_of(const V3<D2<N>>& v) {
  return {v.x.v, v.y.v, v.z.v};
}
}  // namespace

Model::Model(const core::Design& design, const ModelOptions& options) : design_(design), options_(options) {
  options_.validate();
  core::validate(design_);
  length_scale_ = design_.rest_bbox_diagonal();
  UMBRELLA_REQUIRE(length_scale_ > 0, "design has zero extent");
  const double D = length_scale_;
  const int n = options_.edges_per_segment;
  const auto& joints = design_.joints;
  const auto& segs = design_.segments;

  // Arm material for the stiffness-ratio override.
  double arm_E = 0;
  for (const auto& s : segs)
    if (s.kind == core::SegmentKind::Arm) arm_E = design_.materials[s.material].young_modulus;

  segments_.resize(segs.size());
  int cursor = 0;
  for (std::size_t s = 0; s < segs.size(); ++s) {
    auto& st = segments_[s];
    st.edges = n;
    st.dof = cursor;
    cursor += 3 * (n - 3) + (n - 2);
    st.is_arm = segs[s].kind == core::SegmentKind::Arm;
    const auto& mat = design_.materials[segs[s].material];
    double E = mat.young_modulus;
    if (!st.is_arm && options_.plate_stiffness_ratio > 0 && arm_E > 0)
      E = arm_E * options_.plate_stiffness_ratio;
    st.stiffness = rectangle_stiffness(E, mat.poisson_ratio, segs[s].width / D, segs[s].thickness / D);
  }
  joints_.resize(joints.size());
  for (std::size_t j = 0; j < joints.size(); ++j) {
    auto& js = joints_[j];
    js.frame = joints[j].frame.matrix();
    js.hinge = !joints[j].rigid();
    js.dof = cursor;
    cursor += 7 + joints[j].valence();
  }
  num_dofs_ = cursor;
  x_ = VectorXd::Zero(num_dofs_);

  // Terminal edges, in the order of the joints' length variables.
  for (std::size_t j = 0; j < joints.size(); ++j) {
    int k = 0;
    for (int leaf = 0; leaf < 2; ++leaf)
      for (const auto& a : leaf == 0 ? joints[j].leaf_a : joints[j].leaf_b) {
        TerminalEdge te;
        te.joint = static_cast<int>(j);
        te.segment = a.segment;
        te.at_start = segs[a.segment].joints[0] == static_cast<int>(j);
        te.leaf_sign = leaf == 0 ? -1.0 : 1.0;
        te.local_offset = a.offset / D;  // made local below
        te.length_dof = joints_[j].dof + 7 + k++;
        const int id = static_cast<int>(terminals_.size());
        joints_[j].terminals.push_back(id);
        segments_[a.segment].terminal[te.at_start ? 0 : 1] = id;
        terminals_.push_back(te);
      }
  }

  min_rest_edge_ = 1e300;
  for (std::size_t s = 0; s < segs.size(); ++s) {
    auto& st = segments_[s];
    UMBRELLA_REQUIRE(st.terminal[0] >= 0 && st.terminal[1] >= 0, "segment ", s, " is not bound at both ends");
    const TerminalEdge& t0 = terminals_[st.terminal[0]];
    const TerminalEdge& t1 = terminals_[st.terminal[1]];
    const Vec3 p0 = joints[segs[s].joints[0]].position / D + t0.local_offset;
    const Vec3 p1 = joints[segs[s].joints[1]].position / D + t1.local_offset;
    const double L = (p1 - p0).norm();
    UMBRELLA_REQUIRE(L > 1e-9, "segment ", s, " has zero rest length");
    const Vec3 tangent = (p1 - p0) / L;
    const Vec3 d2 = segs[s].normal;
    UMBRELLA_REQUIRE(std::abs(d2.dot(tangent)) < 1e-6, "segment ", s,
                     ": normal is not perpendicular to its tangent (dot = ", d2.dot(tangent), ")");
    const Vec3 d1 = d2.cross(tangent).normalized();
    st.rest_edge_length = L / (n - 1);
    min_rest_edge_ = std::min(min_rest_edge_, st.rest_edge_length);
    st.ref_tangent.assign(n, tangent);
    st.ref_director.assign(n, d1);
    // Vertices at parameters (i − ½)/(n − 1): terminal edges centred on p0 and p1 (§1.6).
    for (int v = 2; v <= n - 2; ++v)
      x_.segment<3>(st.dof + 3 * (v - 2)) = p0 + ((v - 0.5) / (n - 1)) * (p1 - p0);
    for (int e = 0; e < 2; ++e) {
      TerminalEdge& te = terminals_[st.terminal[e]];
      const auto& jt = joints[te.joint];
      const Eigen::Matrix3d to_local =
          rotation_z(-0.5 * te.leaf_sign * jt.alpha) * joints_[te.joint].frame.transpose();
      te.local_tangent = to_local * tangent;
      te.local_normal = to_local * d2;
      te.local_offset = to_local * te.local_offset;
      te.rest_length = st.rest_edge_length;
      x_[te.length_dof] = st.rest_edge_length;
    }
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    x_.segment<3>(joints_[j].dof) = joints[j].position / D;
    x_[joints_[j].dof + 6] = joints[j].alpha;
  }
}

Vec3 Model::joint_normal(int j) const {
  return rotate_vec(x_.segment<3>(joints_[j].dof + 3), joints_[j].frame.col(2));
}

ModelState Model::state() const {
  ModelState s;
  s.x = x_;
  for (const auto& j : joints_) s.joint_frames.push_back(j.frame);
  for (const auto& st : segments_) {
    s.ref_tangents.push_back(st.ref_tangent);
    s.ref_directors.push_back(st.ref_director);
  }
  return s;
}

void Model::set_state(const ModelState& s) {
  UMBRELLA_REQUIRE(s.x.size() == num_dofs_, "state has ", s.x.size(), " variables, the model ", num_dofs_,
                   " (different edges per segment?)");
  UMBRELLA_REQUIRE(s.joint_frames.size() == joints_.size() && s.ref_tangents.size() == segments_.size() &&
                       s.ref_directors.size() == segments_.size(),
                   "state does not match the design (joint or segment count)");
  UMBRELLA_REQUIRE(s.x.allFinite(), "state holds non-finite values");
  for (std::size_t i = 0; i < segments_.size(); ++i)
    UMBRELLA_REQUIRE(static_cast<int>(s.ref_tangents[i].size()) == segments_[i].edges &&
                         static_cast<int>(s.ref_directors[i].size()) == segments_[i].edges,
                     "state: segment ", i, " has the wrong number of edges");
  x_ = s.x;
  for (std::size_t j = 0; j < joints_.size(); ++j) joints_[j].frame = s.joint_frames[j];
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    segments_[i].ref_tangent = s.ref_tangents[i];
    segments_[i].ref_director = s.ref_directors[i];
  }
}

void Model::apply_rigid_motion(const Eigen::Matrix3d& R, const Vec3& t) {
  reset_parametrization();
  for (auto& js : joints_) {
    x_.segment<3>(js.dof) = R * x_.segment<3>(js.dof) + t;
    js.frame = R * js.frame;
  }
  for (auto& st : segments_) {
    for (int v = 0; v < st.edges - 3; ++v)
      x_.segment<3>(st.dof + 3 * v) = R * x_.segment<3>(st.dof + 3 * v) + t;
    for (auto& r : st.ref_tangent) r = R * r;
    for (auto& r : st.ref_director) r = R * r;
  }
}

void Model::set_hinge_angles(double alpha) {
  for (std::size_t j = 0; j < joints_.size(); ++j)
    if (joints_[j].hinge) x_[joints_[j].dof + 6] = alpha;
}

namespace {
// Values of the terminal map at the current x (double evaluation).
kernels::TerminalOut<double> terminal_value(const Model& m, const TerminalEdge& te, const VectorXd& x) {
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

FullVar vertex_var(const SegmentState& st, int v, int k) {
  const int n = st.edges;
  if (v <= 1) return {-1, st.terminal[0], (v == 0 ? 0 : 3) + k};
  if (v >= n - 1) return {-1, st.terminal[1], (v == n - 1 ? 0 : 3) + k};
  return {st.dof + 3 * (v - 2) + k, -1, 0};
}
FullVar theta_var(const SegmentState& st, int e) {
  const int n = st.edges;
  if (e == 0) return {-1, st.terminal[0], 6};
  if (e == n - 1) return {-1, st.terminal[1], 6};
  return {st.dof + 3 * (n - 3) + (e - 1), -1, 0};
}
int terminal_var_index(const Model& m, const TerminalEdge& te, int i) {
  return i < 7 ? m.joints()[te.joint].dof + i : te.length_dof;
}

struct TerminalDerivs {
  Eigen::Matrix<double, 7, 1> value;
  Eigen::Matrix<double, 7, 8> jac;
  std::array<Eigen::Matrix<double, 8, 8>, 7> hess;
};

// The terminal map is linear in q and bilinear in (len, t(ω, α)): x_{a,b} = q + p(ω, α) ∓ ½ len t(ω, α).
// Only (ω, α) need automatic differentiation; the q and len derivatives follow exactly from that
// structure (issue 3 "speed": 4 AD variables instead of 8).
TerminalDerivs terminal_derivatives(const Model& m, const TerminalEdge& te, const VectorXd& x) {
  using S = D2<4>;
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
  r.jac.setZero();
  const S* comps[7] = {&out.xa.x, &out.xa.y, &out.xa.z, &out.xb.x, &out.xb.y, &out.xb.z, &out.theta};
  const S* tangent[3] = {&out.t.x, &out.t.y, &out.t.z};
  for (int c = 0; c < 7; ++c) {
    const S& v = *comps[c];
    r.value[c] = v.v;
    r.jac.block<1, 4>(c, 3) = v.g.transpose();
    r.hess[c].setZero();
    r.hess[c].block<4, 4>(3, 3) = v.h;
    if (c == 6) break;
    const double sign = c < 3 ? -0.5 : 0.5;
    const S& t = *tangent[c % 3];
    r.jac(c, c % 3) = 1.0;
    r.jac(c, 7) = sign * t.v;
    r.hess[c].block<4, 1>(3, 7) = sign * t.g;
    r.hess[c].block<1, 4>(7, 3) = sign * t.g.transpose();
  }
  return r;
}

// Accumulates a local full-coordinate gradient/Hessian into the reduced system.
class ReducedAccumulator {
 public:
  ReducedAccumulator(const Model& m, const std::vector<TerminalDerivs>* td, VectorXd* g, Triplets* H,
                     std::vector<Eigen::Matrix<double, 7, 1>>* terminal_grad)
      : m_(m), td_(td), g_(g), H_(H), tg_(terminal_grad) {}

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
        const auto& jac = (*td_)[vars[a].terminal].jac;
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
  const std::vector<TerminalDerivs>* td_;
  VectorXd* g_;
  Triplets* H_;
  std::vector<Eigen::Matrix<double, 7, 1>>* tg_;
};

double stretch_energy(double len, double rest, double ks) {
  const double s = len / rest - 1.0;
  return 0.5 * ks * s * s * rest;
}

}  // namespace

RodGeometry Model::rod_geometry() const {
  RodGeometry g;
  std::vector<kernels::TerminalOut<double>> tv;
  tv.reserve(terminals_.size());
  for (const auto& te : terminals_) tv.push_back(terminal_value(*this, te, x_));
  g.vertices.resize(segments_.size());
  g.d1.resize(segments_.size());
  g.d2.resize(segments_.size());
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    auto& V = g.vertices[s];
    V.resize(n + 1);
    const auto& a = tv[st.terminal[0]];
    const auto& b = tv[st.terminal[1]];
    V[0] = to_vec(a.xa);
    V[1] = to_vec(a.xb);
    V[n - 1] = to_vec(b.xa);
    V[n] = to_vec(b.xb);
    for (int v = 2; v <= n - 2; ++v) V[v] = x_.segment<3>(st.dof + 3 * (v - 2));
    g.d1[s].resize(n);
    g.d2[s].resize(n);
    for (int e = 0; e < n; ++e) {
      const Vec3 t = (V[e + 1] - V[e]).normalized();
      Vec3 d1;
      if (e == 0)
        d1 = to_vec(a.d1);
      else if (e == n - 1)
        d1 = to_vec(b.d1);
      else
        d1 = to_vec(kernels::material_d1(V3<double>::constant(t), x_[st.dof + 3 * (n - 3) + e - 1],
                                         st.ref_tangent[e], st.ref_director[e]));
      g.d1[s][e] = d1;
      g.d2[s][e] = t.cross(d1);
    }
  }
  return g;
}

void Model::reset_parametrization() {
  const RodGeometry g = rod_geometry();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    auto& st = segments_[s];
    const int n = st.edges;
    for (int e = 0; e < n; ++e) {
      const Vec3 t = (g.vertices[s][e + 1] - g.vertices[s][e]).normalized();
      // An interior edge that has neither turned nor twisted keeps its frame bit for bit: the
      // transport from t to itself multiplies the director by t·t = 1 ± 1 ulp, and repeated
      // resets of an unchanged state (every solve starts with one) would otherwise move the
      // energy in its last bits, so that re-solving an equilibrium could "improve" it.
      const bool interior = e >= 1 && e <= n - 2;
      if (interior && x_[st.dof + 3 * (n - 3) + e - 1] == 0.0 && t == st.ref_tangent[e]) continue;
      st.ref_tangent[e] = t;
      st.ref_director[e] = g.d1[s][e];
    }
    for (int e = 1; e <= n - 2; ++e) x_[st.dof + 3 * (n - 3) + e - 1] = 0.0;
  }
  for (auto& js : joints_) {
    const Vec3 w = x_.segment<3>(js.dof + 3);
    if (w.squaredNorm() == 0.0) continue;
    for (int c = 0; c < 3; ++c) js.frame.col(c) = rotate_vec(w, js.frame.col(c));
    // Re-orthonormalise to stop round-off drift over thousands of resets.
    Eigen::Vector3d b = js.frame.col(0).normalized();
    Eigen::Vector3d nn = (js.frame.col(2) - js.frame.col(2).dot(b) * b).normalized();
    js.frame.col(0) = b;
    js.frame.col(1) = nn.cross(b);
    js.frame.col(2) = nn;
    x_.segment<3>(js.dof + 3).setZero();
  }
}

namespace {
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

std::array<int, 11> bend_coords(int i) {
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
std::array<int, 6> stretch_coords(int e) {
  return {full_x(e, 0), full_x(e, 1), full_x(e, 2), full_x(e + 1, 0), full_x(e + 1, 1), full_x(e + 1, 2)};
}

// Where a full coordinate lives: >= 0 a free variable (offset from the segment's first dof), or
// −1 − c for output c of the segment's start terminal, −8 − c for its end terminal.
int classify(int n, int f) {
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

SegmentPlan make_plan(int n) {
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
double stencil_derivatives(const kernels::EdgeFrame<D2<3>>& f0, const kernels::EdgeFrame<D2<3>>& f1,
                           double th0, double th1, double rest0, double rest1, const RodStiffness& k,
                           Eigen::Matrix<double, 8, 1>& grad, Eigen::Matrix<double, 8, 8>* hess) {
  using kernels::kDotA;
  using kernels::kDotB;
  using kernels::kNumDots;
  using M3 = Eigen::Matrix3d;
  const V3<D2<3>>* fa[3] = {&f0.t, &f0.u, &f0.v};
  const V3<D2<3>>* fb[3] = {&f1.t, &f1.u, &f1.v};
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

// Maps a stencil's derivatives over (e0, e1, θ0, θ1), e0 = x_i − x_{i−1}, e1 = x_{i+1} − x_i, to its
// full variables [x_{i−1}, x_i, x_{i+1}, θ_{i−1}, θ_i].
void edges_to_vertices(const Eigen::Matrix<double, 8, 1>& g8, const Eigen::Matrix<double, 8, 8>* H8,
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
int max_threads() {
#ifdef _OPENMP
  return std::max(1, omp_get_max_threads());
#else
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
#endif
}

template <typename Body>
void parallel_segments(int n, const Body& body) {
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
};
}  // namespace

double Model::elastic_energy(VectorXd* gradient, Triplets* hessian, bool lower_only) const {
  const bool derivs = gradient || hessian;
  // Triplets segment s writes in the lower-triangle mode, counted with the same tests the writing
  // loop applies (so the fixed per-segment ranges always match what is written).
  auto lower_triplet_count = [this](int s, const SegmentPlan& plan) {
    const SegmentState& st = segments_[s];
    int count = static_cast<int>(plan.free_entries_lower.size());
    for (int end = 0; end < 2; ++end) {
      const TerminalEdge& te = terminals_[st.terminal[end]];
      int gi[8];
      for (int a = 0; a < 8; ++a) gi[a] = terminal_var_index(*this, te, a);
      for (int b = 0; b < 8; ++b)
        for (int a = 0; a < 8; ++a) count += gi[a] >= gi[b];
      for (int off : plan.near_offset[end])
        for (int a = 0; a < 8; ++a) count += (gi[a] > st.dof + off) + (st.dof + off > gi[a]);
    }
    return count;
  };
  const int num_segments = static_cast<int>(segments_.size());
  std::vector<SegmentPlan> plans;  // one per distinct edge count (normally one)
  std::vector<int> plan_of(segments_.size(), 0);
  std::vector<std::size_t> offset(segments_.size() + 1, 0);
  if (derivs) {
    for (int s = 0; s < num_segments; ++s) {
      const int n = segments_[s].edges;
      int k = 0;
      while (k < static_cast<int>(plans.size()) && plans[k].n != n) ++k;
      if (k == static_cast<int>(plans.size())) plans.push_back(make_plan(n));
      plan_of[s] = k;
      const int count = lower_only ? lower_triplet_count(s, plans[k]) : plans[k].count;
      offset[s + 1] = offset[s] + (hessian ? static_cast<std::size_t>(count) : 0);
    }
  }
  const std::size_t base = hessian ? hessian->size() : 0;
  if (hessian) hessian->resize(base + offset.back());
  Eigen::Triplet<double>* trip = hessian ? hessian->data() + base : nullptr;
  // Joint-variable gradient of every terminal edge (its joint is shared with other segments, so
  // these are summed serially after the parallel loop).
  std::vector<Eigen::Matrix<double, 8, 1>> tgrad(gradient ? terminals_.size() : 0);

  // Segments are independent: each writes only its own free variables, its own terminal edges'
  // gradients, its own triplet range and its own energy, so they are processed in parallel (also
  // for energy values: the line search evaluates them several times per Newton iteration). The
  // energies are summed in segment order afterwards, so every result is independent of the
  // schedule and the thread count.
  std::vector<double> segment_energy(segments_.size(), 0.0);
  auto process = [&](int s, SegmentScratch& sc) {
    double& energy = segment_energy[s];
    {
      const auto& st = segments_[s];
      const int n = st.edges;
      const auto& k = st.stiffness;
      const double rest = st.rest_edge_length;
      auto& V = sc.V;
      auto& th = sc.th;
      V.assign(n + 1, Vec3::Zero());
      th.assign(n, 0.0);
      TerminalDerivs td[2];
      kernels::TerminalOut<double> tv[2];
      for (int e = 0; e < 2; ++e) {
        const TerminalEdge& te = terminals_[st.terminal[e]];
        if (derivs) {
          td[e] = terminal_derivatives(*this, te, x_);
          const auto& val = td[e].value;
          tv[e].xa = V3<double>(val[0], val[1], val[2]);
          tv[e].xb = V3<double>(val[3], val[4], val[5]);
          tv[e].theta = val[6];
        } else {
          tv[e] = terminal_value(*this, te, x_);
        }
      }
      V[0] = to_vec(tv[0].xa);
      V[1] = to_vec(tv[0].xb);
      V[n - 1] = to_vec(tv[1].xa);
      V[n] = to_vec(tv[1].xb);
      th[0] = tv[0].theta;
      th[n - 1] = tv[1].theta;
      for (int v = 2; v <= n - 2; ++v) V[v] = x_.segment<3>(st.dof + 3 * (v - 2));
      for (int e = 1; e <= n - 2; ++e) th[e] = x_[st.dof + 3 * (n - 3) + e - 1];

      if (!derivs) {
        for (int e = 0; e < n; ++e) {
          const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                                  : (V[e + 1] - V[e]).norm();
          energy += stretch_energy(l, rest, k.stretch);
        }
        for (int i = 1; i <= n - 1; ++i) {
          const auto bt = kernels::bend_twist(V3<double>::constant(Vec3(V[i] - V[i - 1])),
                                              V3<double>::constant(Vec3(V[i + 1] - V[i])), th[i - 1], th[i],
                                              st.ref_tangent[i - 1], st.ref_director[i - 1],
                                              st.ref_tangent[i], st.ref_director[i], rest, rest, k);
          energy += bt.bend + bt.twist;
        }
        return;
      }

      // Derivatives in full coordinates: gradient gf, Hessian in the band.
      const SegmentPlan& plan = plans[plan_of[s]];
      auto& gf = sc.gf;
      gf.assign(4 * n + 3, 0.0);
      if (hessian) sc.band.reset(n);
      double len_grad[2] = {0, 0}, len_hess[2] = {0, 0};
      for (int e = 0; e < n; ++e) {
        if (e == 0 || e == n - 1) {
          // Terminal edges stretch through their length variable l (exactly |e|).
          const int end = e == 0 ? 0 : 1;
          const double l = x_[terminals_[st.terminal[end]].length_dof];
          energy += stretch_energy(l, rest, k.stretch);
          len_grad[end] = k.stretch * (l / rest - 1.0);
          len_hess[end] = k.stretch / rest;
          continue;
        }
        const Vec3 ev = V[e + 1] - V[e];
        const double l = ev.norm();
        energy += stretch_energy(l, rest, k.stretch);
        const Vec3 t = ev / l;
        const Vec3 ge = k.stretch * (l / rest - 1.0) * t;
        const auto f = stretch_coords(e);
        for (int c = 0; c < 3; ++c) {
          gf[f[c]] -= ge[c];
          gf[f[3 + c]] += ge[c];
        }
        if (hessian) {
          const Eigen::Matrix3d He =
              (k.stretch / rest) * t * t.transpose() +
              (k.stretch * (l / rest - 1.0) / l) * (Eigen::Matrix3d::Identity() - t * t.transpose());
          Eigen::Matrix<double, 6, 6> H6;
          H6 << He, -He, -He, He;
          sc.band.add<6>(plan.stretch_table, 48 * static_cast<std::size_t>(e), H6);
        }
      }
      // Bending and twisting: per-edge frames with derivatives in the edge's 3 variables, then
      // per stencil the dot-product form of rod_kernels.hpp.
      auto& frames = sc.frames;
      frames.resize(n);
      for (int e = 0; e < n; ++e) {
        using S3 = D2<3>;
        const Vec3 ev = V[e + 1] - V[e];
        const V3<S3> E(S3::variable(ev.x(), 0), S3::variable(ev.y(), 1), S3::variable(ev.z(), 2));
        frames[e] = kernels::edge_frame(E, st.ref_tangent[e], st.ref_director[e]);
      }
      for (int i = 1; i <= n - 1; ++i) {
        Eigen::Matrix<double, 8, 1> g8;
        Eigen::Matrix<double, 8, 8> H8;
        energy += stencil_derivatives(frames[i - 1], frames[i], th[i - 1], th[i], rest, rest, k, g8,
                                      hessian ? &H8 : nullptr);
        Eigen::Matrix<double, 11, 1> g11;
        Eigen::Matrix<double, 11, 11> H11;
        edges_to_vertices(g8, hessian ? &H8 : nullptr, g11, hessian ? &H11 : nullptr);
        const auto f = bend_coords(i);
        for (int a = 0; a < 11; ++a) gf[f[a]] += g11[a];
        if (hessian) sc.band.add<11>(plan.bend_table, 48 * static_cast<std::size_t>(i - 1), H11);
      }

      // Free variables: gradient straight into the global vector (each belongs to one segment).
      if (gradient)
        for (const auto& [f, off] : plan.free_grad) (*gradient)[st.dof + off] += gf[f];
      // Terminal ends: chain rule through the terminal-edge maps, first and second order.
      Eigen::Triplet<double>* out = hessian ? trip + offset[s] : nullptr;
      const double* band = sc.band.data();
      if (hessian)
        for (const auto& en : lower_only ? plan.free_entries_lower : plan.free_entries)
          *out++ = Eigen::Triplet<double>(st.dof + en.row, st.dof + en.col, band[en.band]);
      for (int end = 0; end < 2; ++end) {
        const TerminalEdge& te = terminals_[st.terminal[end]];
        const TerminalDerivs& T = td[end];
        const auto& O = plan.outputs[end];
        Eigen::Matrix<double, 7, 1> go;
        for (int c = 0; c < 7; ++c) go[c] = gf[O[c]];
        if (gradient) {
          tgrad[st.terminal[end]] = T.jac.transpose() * go;
          tgrad[st.terminal[end]][7] += len_grad[end];
        }
        if (!hessian) continue;
        Eigen::Matrix<double, 7, 7> Hoo;
        for (int j = 0; j < 49; ++j) Hoo.data()[j] = band[plan.output_band[end][j]];
        const Eigen::Matrix<double, 8, 7> JtH = T.jac.transpose().lazyProduct(Hoo);
        Eigen::Matrix<double, 8, 8> Rtt = JtH.lazyProduct(T.jac);
        for (int c = 0; c < 7; ++c) Rtt += go[c] * T.hess[c];
        Rtt(7, 7) += len_hess[end];
        int gi[8];
        for (int a = 0; a < 8; ++a) gi[a] = terminal_var_index(*this, te, a);
        for (int b = 0; b < 8; ++b)
          for (int a = 0; a < 8; ++a)
            if (!lower_only || gi[a] >= gi[b]) *out++ = Eigen::Triplet<double>(gi[a], gi[b], Rtt(a, b));
        const auto& nb = plan.near_band[end];
        for (std::size_t j = 0; j < plan.near_offset[end].size(); ++j) {
          Eigen::Matrix<double, 7, 1> hon;
          for (int a = 0; a < 7; ++a) hon[a] = nb[7 * j + a] >= 0 ? band[nb[7 * j + a]] : 0.0;
          const Eigen::Matrix<double, 8, 1> r = T.jac.transpose() * hon;
          const int gv = st.dof + plan.near_offset[end][j];
          for (int a = 0; a < 8; ++a) {
            if (!lower_only || gi[a] > gv) *out++ = Eigen::Triplet<double>(gi[a], gv, r[a]);
            if (!lower_only || gv > gi[a]) *out++ = Eigen::Triplet<double>(gv, gi[a], r[a]);
          }
        }
      }
    }
  };
  parallel_segments(num_segments, [&](int begin, int end) {
    SegmentScratch sc;
    for (int s = begin; s < end; ++s) process(s, sc);
  });
  if (gradient)
    for (std::size_t t = 0; t < terminals_.size(); ++t)
      for (int i = 0; i < 8; ++i) (*gradient)[terminal_var_index(*this, terminals_[t], i)] += tgrad[t][i];
  double energy = 0;
  for (double e : segment_energy) energy += e;
  return energy;
}

std::array<double, 3> Model::elastic_energy_split() const {
  std::array<double, 3> out{0, 0, 0};
  const RodGeometry g = rod_geometry();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const auto& V = g.vertices[s];
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      out[0] += stretch_energy(l, st.rest_edge_length, st.stiffness.stretch);
    }
    for (int i = 1; i <= n - 1; ++i) {
      auto theta = [&](int e) -> double {
        if (e == 0 || e == n - 1) {
          const auto tv = terminal_value(*this, terminals_[st.terminal[e == 0 ? 0 : 1]], x_);
          return tv.theta;
        }
        return x_[st.dof + 3 * (n - 3) + e - 1];
      };
      const auto bt = kernels::bend_twist(
          V3<double>::constant(Vec3(V[i] - V[i - 1])), V3<double>::constant(Vec3(V[i + 1] - V[i])),
          theta(i - 1), theta(i), st.ref_tangent[i - 1], st.ref_director[i - 1], st.ref_tangent[i],
          st.ref_director[i], st.rest_edge_length, st.rest_edge_length, st.stiffness);
      out[1] += bt.bend;
      out[2] += bt.twist;
    }
  }
  return out;
}

void Model::mass_metric(Triplets& out, bool consistent) const {
  std::vector<TerminalDerivs> td;
  td.reserve(terminals_.size());
  for (const auto& te : terminals_) td.push_back(terminal_derivatives(*this, te, x_));
  std::vector<Eigen::Matrix<double, 7, 1>> unused(terminals_.size(), Eigen::Matrix<double, 7, 1>::Zero());
  ReducedAccumulator acc(*this, &td, nullptr, &out, &unused);
  const RodGeometry geo = consistent ? rod_geometry() : RodGeometry{};
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const double le = st.rest_edge_length;
    const double mv = st.stiffness.area * le;
    const double Ith = le * (st.stiffness.inertia1 + st.stiffness.inertia2);
    if (!consistent) {
      for (int v = 0; v <= n; ++v) {
        const double m = (v == 0 || v == n) ? 0.5 * mv : mv;  // ½ρAℓ̄ from each adjacent edge
        std::array<FullVar, 3> vars{vertex_var(st, v, 0), vertex_var(st, v, 1), vertex_var(st, v, 2)};
        const Eigen::Matrix3d M = m * Eigen::Matrix3d::Identity();
        acc.add<3>(vars, Eigen::Vector3d::Zero(), &M);
      }
    } else {
      for (int e = 0; e < n; ++e) {
        // Translational part of a linear element, plus the rotation of the cross-section that a
        // transverse velocity difference of the two vertices implies.
        const Vec3& d1 = geo.d1[s][e];
        const Vec3& d2 = geo.d2[s][e];
        const Eigen::Matrix3d rot = (1.0 / le) * (st.stiffness.inertia1 * d2 * d2.transpose() +
                                                  st.stiffness.inertia2 * d1 * d1.transpose());
        const Eigen::Matrix3d diag = (mv / 3.0) * Eigen::Matrix3d::Identity() + rot;
        const Eigen::Matrix3d off = (mv / 6.0) * Eigen::Matrix3d::Identity() - rot;
        Eigen::Matrix<double, 6, 6> M;
        M << diag, off, off, diag;
        std::array<FullVar, 6> vars{vertex_var(st, e, 0),     vertex_var(st, e, 1),
                                    vertex_var(st, e, 2),     vertex_var(st, e + 1, 0),
                                    vertex_var(st, e + 1, 1), vertex_var(st, e + 1, 2)};
        acc.add<6>(vars, Eigen::Matrix<double, 6, 1>::Zero(), &M);
      }
    }
    for (int e = 0; e < n; ++e) {
      std::array<FullVar, 1> vars{theta_var(st, e)};
      const Eigen::Matrix<double, 1, 1> M = Eigen::Matrix<double, 1, 1>::Constant(Ith);
      acc.add<1>(vars, Eigen::Matrix<double, 1, 1>::Zero(), &M);
    }
  }
}

double Model::rod_bbox_diagonal() const {
  core::BoundingBox b;
  for (const auto& V : rod_geometry().vertices)
    for (const auto& p : V) b.extend(p);
  return b.diagonal();
}

}  // namespace umbrella::simulate

namespace umbrella::simulate {

// ---------------------------------------------------------------------------------------------
// Rest-length design variables (paper §3.3.4). Appended; the rod energy code above is unchanged.

double Model::segment_rest_length(int s) const {
  UMBRELLA_REQUIRE(s >= 0 && s < static_cast<int>(segments_.size()), "segment index ", s, " out of range");
  return segments_[s].rest_edge_length * (segments_[s].edges - 1);
}

void Model::set_segment_rest_length(int s, double L_model) {
  UMBRELLA_REQUIRE(s >= 0 && s < static_cast<int>(segments_.size()), "segment index ", s, " out of range");
  UMBRELLA_REQUIRE(std::isfinite(L_model) && L_model > 0, "segment ", s,
                   ": rest length must be finite and > 0, got ", L_model);
  auto& st = segments_[s];
  st.rest_edge_length = L_model / (st.edges - 1);
  for (int e = 0; e < 2; ++e) terminals_[st.terminal[e]].rest_length = st.rest_edge_length;
}

std::vector<std::array<double, 3>> Model::elastic_energy_per_segment() const {
  std::vector<std::array<double, 3>> out(segments_.size(), {0.0, 0.0, 0.0});
  const RodGeometry g = rod_geometry();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const auto& V = g.vertices[s];
    const double rest = st.rest_edge_length;
    std::vector<double> th(n, 0.0);
    th[0] = terminal_value(*this, terminals_[st.terminal[0]], x_).theta;
    th[n - 1] = terminal_value(*this, terminals_[st.terminal[1]], x_).theta;
    for (int e = 1; e <= n - 2; ++e) th[e] = x_[st.dof + 3 * (n - 3) + e - 1];
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      out[s][0] += stretch_energy(l, rest, st.stiffness.stretch);
    }
    for (int i = 1; i <= n - 1; ++i) {
      const auto bt = kernels::bend_twist(V3<double>::constant(Vec3(V[i] - V[i - 1])),
                                          V3<double>::constant(Vec3(V[i + 1] - V[i])), th[i - 1], th[i],
                                          st.ref_tangent[i - 1], st.ref_director[i - 1], st.ref_tangent[i],
                                          st.ref_director[i], rest, rest, st.stiffness);
      out[s][1] += bt.bend;
      out[s][2] += bt.twist;
    }
  }
  return out;
}

VectorXd Model::elastic_energy_rest_length_gradient() const {
  VectorXd dE = VectorXd::Zero(static_cast<int>(segments_.size()));
  const RodGeometry g = rod_geometry();
  const auto split = elastic_energy_per_segment();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const double rest = st.rest_edge_length;
    const auto& V = g.vertices[s];
    // Stretching: d/dℓ̄ [½k s² ℓ̄] with s = l/ℓ̄ − 1 is ½k s² − k s (s + 1) = −½k s² − k s.
    double d_stretch = 0;
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      const double strain = l / rest - 1.0;
      d_stretch += -0.5 * st.stiffness.stretch * strain * strain - st.stiffness.stretch * strain;
    }
    // Bending ∝ ℓ̄/(2ℓ̄)² = 1/(4ℓ̄) and twisting ∝ 1/(2ℓ̄) per stencil: both give −E/ℓ̄.
    const double d_bend_twist = -(split[s][1] + split[s][2]) / rest;
    dE[static_cast<int>(s)] = (d_stretch + d_bend_twist) / (n - 1);
  }
  return dE;
}

}  // namespace umbrella::simulate
