#include "umbrella/simulate/model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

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

TerminalDerivs terminal_derivatives(const Model& m, const TerminalEdge& te, const VectorXd& x) {
  using S = D2<8>;
  const auto& js = m.joints()[te.joint];
  const auto& seg = m.segments()[te.segment];
  const int e = te.at_start ? 0 : seg.edges - 1;
  const int d = js.dof;
  V3<S> q(S::variable(x[d], 0), S::variable(x[d + 1], 1), S::variable(x[d + 2], 2));
  V3<S> w(S::variable(x[d + 3], 3), S::variable(x[d + 4], 4), S::variable(x[d + 5], 5));
  const S alpha = S::variable(x[d + 6], 6);
  const S len = S::variable(x[te.length_dof], 7);
  const auto out =
      kernels::terminal_map<S>(js.frame, te, seg.ref_tangent[e], seg.ref_director[e], q, w, alpha, len);
  TerminalDerivs r;
  const S* comps[7] = {&out.xa.x, &out.xa.y, &out.xa.z, &out.xb.x, &out.xb.y, &out.xb.z, &out.theta};
  for (int c = 0; c < 7; ++c) {
    r.value[c] = comps[c]->v;
    r.jac.row(c) = comps[c]->g.transpose();
    r.hess[c] = comps[c]->h;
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
      st.ref_tangent[e] = (g.vertices[s][e + 1] - g.vertices[s][e]).normalized();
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

double Model::elastic_energy(VectorXd* gradient, Triplets* hessian) const {
  const bool derivs = gradient || hessian;
  std::vector<TerminalDerivs> td;
  std::vector<kernels::TerminalOut<double>> tv;
  if (derivs) {
    td.resize(terminals_.size());
    const int nt = static_cast<int>(terminals_.size());
#pragma omp parallel for schedule(static)
    for (int t = 0; t < nt; ++t) td[t] = terminal_derivatives(*this, terminals_[t], x_);
  }
  tv.reserve(terminals_.size());
  for (const auto& te : terminals_) tv.push_back(terminal_value(*this, te, x_));
  std::vector<Eigen::Matrix<double, 7, 1>> tgrad(terminals_.size(), Eigen::Matrix<double, 7, 1>::Zero());

  // Segments are independent: each writes only its own free variables and its own terminal
  // edges' full gradients, so the loop runs in parallel with per-thread Hessian triplets.
  double energy = 0;
  const int num_segments = static_cast<int>(segments_.size());
#ifdef _OPENMP
  const int num_threads = derivs ? omp_get_max_threads() : 1;
#else
  const int num_threads = 1;
#endif
  std::vector<Triplets> local_triplets(hessian ? num_threads : 0);
#pragma omp parallel num_threads(num_threads) reduction(+ : energy)
  {
#ifdef _OPENMP
    const int tid = omp_get_thread_num();
#else
    const int tid = 0;
#endif
    Triplets* my_h = hessian ? &local_triplets[tid] : nullptr;
    ReducedAccumulator acc(*this, &td, gradient, my_h, &tgrad);
    std::vector<Vec3> V;
    std::vector<double> th;
#pragma omp for schedule(static)
    for (int s = 0; s < num_segments; ++s) {
      const auto& st = segments_[s];
      const int n = st.edges;
      const auto& k = st.stiffness;
      const double rest = st.rest_edge_length;
      V.assign(n + 1, Vec3::Zero());
      th.assign(n, 0.0);
      const auto& a = tv[st.terminal[0]];
      const auto& b = tv[st.terminal[1]];
      V[0] = to_vec(a.xa);
      V[1] = to_vec(a.xb);
      V[n - 1] = to_vec(b.xa);
      V[n] = to_vec(b.xb);
      th[0] = a.theta;
      th[n - 1] = b.theta;
      for (int v = 2; v <= n - 2; ++v) V[v] = x_.segment<3>(st.dof + 3 * (v - 2));
      for (int e = 1; e <= n - 2; ++e) th[e] = x_[st.dof + 3 * (n - 3) + e - 1];

      // Stretching. Terminal edges stretch through their length variable l (exactly |e|).
      for (int e = 0; e < n; ++e) {
        if (e == 0 || e == n - 1) {
          const TerminalEdge& te = terminals_[st.terminal[e == 0 ? 0 : 1]];
          const double l = x_[te.length_dof];
          energy += stretch_energy(l, rest, k.stretch);
          if (gradient) (*gradient)[te.length_dof] += k.stretch * (l / rest - 1.0);
          if (my_h) my_h->emplace_back(te.length_dof, te.length_dof, k.stretch / rest);
          continue;
        }
        const Vec3 ev = V[e + 1] - V[e];
        const double l = ev.norm();
        energy += stretch_energy(l, rest, k.stretch);
        if (!derivs) continue;
        const Vec3 t = ev / l;
        const Vec3 ge = k.stretch * (l / rest - 1.0) * t;
        Eigen::Matrix<double, 6, 1> g6;
        g6 << -ge, ge;
        std::array<FullVar, 6> vars{vertex_var(st, e, 0),     vertex_var(st, e, 1),
                                    vertex_var(st, e, 2),     vertex_var(st, e + 1, 0),
                                    vertex_var(st, e + 1, 1), vertex_var(st, e + 1, 2)};
        if (hessian) {
          const Eigen::Matrix3d He =
              (k.stretch / rest) * t * t.transpose() +
              (k.stretch * (l / rest - 1.0) / l) * (Eigen::Matrix3d::Identity() - t * t.transpose());
          Eigen::Matrix<double, 6, 6> H6;
          H6 << He, -He, -He, He;
          acc.add<6>(vars, g6, &H6);
        } else {
          acc.add<6>(vars, g6, nullptr);
        }
      }
      // Bending and twisting at interior vertices.
      for (int i = 1; i <= n - 1; ++i) {
        const Vec3 e0 = V[i] - V[i - 1], e1 = V[i + 1] - V[i];
        if (!derivs) {
          const auto bt = kernels::bend_twist<double>(
              V3<double>::constant(e0), V3<double>::constant(e1), th[i - 1], th[i], st.ref_tangent[i - 1],
              st.ref_director[i - 1], st.ref_tangent[i], st.ref_director[i], rest, rest, k);
          energy += bt.bend + bt.twist;
          continue;
        }
        using S = D2<8>;
        V3<S> E0(S::variable(e0.x(), 0), S::variable(e0.y(), 1), S::variable(e0.z(), 2));
        V3<S> E1(S::variable(e1.x(), 3), S::variable(e1.y(), 4), S::variable(e1.z(), 5));
        const auto bt = kernels::bend_twist<S>(E0, E1, S::variable(th[i - 1], 6), S::variable(th[i], 7),
                                               st.ref_tangent[i - 1], st.ref_director[i - 1],
                                               st.ref_tangent[i], st.ref_director[i], rest, rest, k);
        const S total = bt.bend + bt.twist;
        energy += total.v;
        // e0 = x_i − x_{i−1}, e1 = x_{i+1} − x_i: local full variables [x_{i−1}, x_i, x_{i+1}, θ_{i−1}, θ_i].
        Eigen::Matrix<double, 8, 11> A = Eigen::Matrix<double, 8, 11>::Zero();
        A.block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
        A.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity();
        A.block<3, 3>(3, 3) = -Eigen::Matrix3d::Identity();
        A.block<3, 3>(3, 6) = Eigen::Matrix3d::Identity();
        A(6, 9) = 1.0;
        A(7, 10) = 1.0;
        const Eigen::Matrix<double, 11, 1> g11 = A.transpose() * total.g;
        std::array<FullVar, 11> vars;
        for (int c = 0; c < 3; ++c) {
          vars[c] = vertex_var(st, i - 1, c);
          vars[3 + c] = vertex_var(st, i, c);
          vars[6 + c] = vertex_var(st, i + 1, c);
        }
        vars[9] = theta_var(st, i - 1);
        vars[10] = theta_var(st, i);
        if (hessian) {
          const Eigen::Matrix<double, 11, 11> H11 = A.transpose() * total.h * A;
          acc.add<11>(vars, g11, &H11);
        } else {
          acc.add<11>(vars, g11, nullptr);
        }
      }
    }
  }  // omp parallel
  if (hessian)
    for (const auto& lt : local_triplets) hessian->insert(hessian->end(), lt.begin(), lt.end());
  if (derivs) {
    // Chain rule through the terminal-edge maps: first and second order.
    for (std::size_t t = 0; t < terminals_.size(); ++t) {
      const TerminalEdge& te = terminals_[t];
      const Eigen::Matrix<double, 8, 1> gj = td[t].jac.transpose() * tgrad[t];
      if (gradient)
        for (int i = 0; i < 8; ++i) (*gradient)[terminal_var_index(*this, te, i)] += gj[i];
      if (hessian) {
        Eigen::Matrix<double, 8, 8> Hj = Eigen::Matrix<double, 8, 8>::Zero();
        for (int c = 0; c < 7; ++c) Hj += tgrad[t][c] * td[t].hess[c];
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b)

            hessian->emplace_back(terminal_var_index(*this, te, a), terminal_var_index(*this, te, b),
                                  Hj(a, b));
      }
    }
  }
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
      const auto bt = kernels::bend_twist<double>(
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
      const auto bt = kernels::bend_twist<double>(
          V3<double>::constant(Vec3(V[i] - V[i - 1])), V3<double>::constant(Vec3(V[i + 1] - V[i])), th[i - 1],
          th[i], st.ref_tangent[i - 1], st.ref_director[i - 1], st.ref_tangent[i], st.ref_director[i], rest,
          rest, st.stiffness);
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
