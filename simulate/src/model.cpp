#include "umbrella/simulate/model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "model_terminals.hpp"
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
}  // namespace

using namespace model_detail;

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

void Model::set_state_from(const ModelState& s, double source_length_scale) {
  UMBRELLA_REQUIRE(std::isfinite(source_length_scale) && source_length_scale > 0,
                   "state: the length scale must be > 0, got ", source_length_scale);
  set_state(s);
  const double k = source_length_scale / length_scale_;
  for (const auto& st : segments_) x_.segment(st.dof, 3 * (st.edges - 3)) *= k;  // interior vertices
  for (const auto& js : joints_) {
    x_.segment<3>(js.dof) *= k;  // position (then ω and α: angles)
    for (std::size_t t = 0; t < js.terminals.size(); ++t) x_[js.dof + 7 + static_cast<int>(t)] *= k;
  }
}

namespace {
// A polyline with its cumulative arclength, for resampling a rod's centreline.
struct Polyline {
  const std::vector<Vec3>& v;
  std::vector<double> s;  // arclength at each vertex
  explicit Polyline(const std::vector<Vec3>& vertices) : v(vertices), s(vertices.size(), 0.0) {
    for (std::size_t i = 1; i < v.size(); ++i) s[i] = s[i - 1] + (v[i] - v[i - 1]).norm();
  }
  // The edge containing arclength t (clamped) and the point there.
  std::size_t edge_at(double t) const {
    const auto it = std::upper_bound(s.begin(), s.end(), t);
    const std::size_t i = it == s.begin() ? 0 : static_cast<std::size_t>(it - s.begin()) - 1;
    return std::min(i, v.size() - 2);
  }
  // The point at arclength t on the cubic Hermite (Catmull-Rom) curve through the vertices: a
  // straight interpolation would leave a kink at every source vertex, bending energy that a finer
  // discretisation does not have (+22 % from 10 to 16 edges on the dome, +8 % with the cubic).
  Vec3 point_at(double t) const {
    const std::size_t e = edge_at(t);
    const double len = s[e + 1] - s[e];
    const double u = len > 0 ? std::clamp((t - s[e]) / len, 0.0, 1.0) : 0.0;
    auto tangent = [&](std::size_t i) -> Vec3 {  // per unit arclength, scaled to this edge below
      const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, v.size() - 1);
      const double ds = s[hi] - s[lo];
      return ds > 0 ? Vec3((v[hi] - v[lo]) / ds) : Vec3::Zero();
    };
    const Vec3 m0 = len * tangent(e), m1 = len * tangent(e + 1);
    const double u2 = u * u, u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * v[e] + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * v[e + 1] +
           (u3 - u2) * m1;
  }
  // Arclength of the point of the polyline closest to p.
  double arclength_of(const Vec3& p) const {
    double best = std::numeric_limits<double>::infinity(), at = 0;
    for (std::size_t e = 0; e + 1 < v.size(); ++e) {
      const Vec3 d = v[e + 1] - v[e];
      const double len2 = d.squaredNorm();
      const double u = len2 > 0 ? std::clamp((p - v[e]).dot(d) / len2, 0.0, 1.0) : 0.0;
      const double dist = (v[e] + u * d - p).squaredNorm();
      if (dist < best) {
        best = dist;
        at = s[e] + u * (s[e + 1] - s[e]);
      }
    }
    return at;
  }
};
}  // namespace

void Model::set_state_from_model(const Model& src) {
  UMBRELLA_REQUIRE(src.joints_.size() == joints_.size() && src.segments_.size() == segments_.size() &&
                       src.terminals_.size() == terminals_.size(),
                   "state transfer: the source model is of another design (", src.joints_.size(), " joints, ",
                   src.segments_.size(), " segments; this one ", joints_.size(), ", ", segments_.size(), ")");
  for (std::size_t j = 0; j < joints_.size(); ++j)
    UMBRELLA_REQUIRE(src.joints_[j].terminals.size() == joints_[j].terminals.size(), "state transfer: joint ",
                     j, " has another number of rods in the source model");
  const double k = src.length_scale_ / length_scale_;  // source units → ours
  const RodGeometry g = src.rod_geometry();            // the source's pending ω and θ included
  // Joints: position, frame and its pending rotation ω (folded in by the reset at the end), opening
  // angle.
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const JointState& sj = src.joints_[j];
    JointState& dj = joints_[j];
    x_.segment<3>(dj.dof) = k * src.x_.segment<3>(sj.dof);
    dj.frame = sj.frame;
    x_.segment<4>(dj.dof + 3) = src.x_.segment<4>(sj.dof + 3);  // ω, α
  }
  // Terminal edges keep their strain: length × (our rest edge / the source's).
  for (std::size_t t = 0; t < terminals_.size(); ++t) {
    const double ratio = segments_[terminals_[t].segment].rest_edge_length /
                         src.segments_[src.terminals_[t].segment].rest_edge_length;
    x_[terminals_[t].length_dof] = src.x_[src.terminals_[t].length_dof] * k * ratio;
  }
  // Interior vertices along the source centreline, evenly spaced between our terminal edges
  // (their inner ends are placed by the joints above).
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    SegmentState& st = segments_[s];
    const int n = st.edges;
    std::vector<Vec3> scaled = g.vertices[s];
    for (auto& p : scaled) p *= k;
    const Polyline line(scaled);
    const auto a = terminal_value(*this, terminals_[st.terminal[0]], x_);
    const auto b = terminal_value(*this, terminals_[st.terminal[1]], x_);
    // Vertex v (1..n-1) at arclength s1 + (s2 - s1)(v - 1)/(n - 2) of the source centreline.
    const double s1 = line.arclength_of(to_vec(a.xb)), s2 = line.arclength_of(to_vec(b.xa));
    auto arclength = [&](double v) { return s1 + (s2 - s1) * (v - 1) / (n - 2); };
    std::vector<Vec3> V(n + 1);
    V[0] = to_vec(a.xa);
    V[1] = to_vec(a.xb);
    V[n - 1] = to_vec(b.xa);
    V[n] = to_vec(b.xb);
    for (int v = 2; v <= n - 2; ++v) {
      V[v] = line.point_at(arclength(v));
      x_.segment<3>(st.dof + 3 * (v - 2)) = V[v];
    }
    // Interior edges: the source director at the edge's midpoint, made normal to our tangent.
    for (int e = 1; e <= n - 2; ++e) {
      const Vec3 t = (V[e + 1] - V[e]).normalized();
      const std::size_t se = line.edge_at(arclength(e + 0.5));
      Vec3 d1 = g.d1[s][se] - g.d1[s][se].dot(t) * t;
      if (d1.squaredNorm() < 1e-20) d1 = t.unitOrthogonal();
      st.ref_tangent[e] = t;
      st.ref_director[e] = d1.normalized();
      x_[st.dof + 3 * (n - 3) + e - 1] = 0.0;
    }
  }
  reset_parametrization();  // folds ω into the frames; the terminal edges' reference frames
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

double Model::rod_bbox_diagonal() const {
  core::BoundingBox b;
  for (const auto& V : rod_geometry().vertices)
    for (const auto& p : V) b.extend(p);
  return b.diagonal();
}

// Rest-length design variables (paper §3.3.4).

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

}  // namespace umbrella::simulate
