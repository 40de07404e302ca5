#include "umbrella/simulate/energy.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "plate_pair_term.hpp"
#include "rod_kernels.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
using ad::D2;
using ad::V3;

// ---- actuators -------------------------------------------------------------------------------
double ActuatorTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  const auto& um = m.design().umbrellas;
  double total = 0;
  for (std::size_t k = 0; k < s_.umbrellas.size(); ++k) {
    const int u = s_.umbrellas[k];
    const int jt = um[u].top_joint, jb = um[u].bottom_joint;
    const Vec3 nt0 = m.joints()[jt].frame.col(2), nb0 = m.joints()[jb].frame.col(2);
    const double w = s_.weights[k], s = s_.target_spacing[k];
    auto energy = [&](auto qt, auto wt, auto qb, auto wb) {
      using S = std::decay_t<decltype(qt.x)>;
      const V3<S> nt = ad::rotate(wt, V3<S>::constant(nt0));
      const V3<S> nb = ad::rotate(wb, V3<S>::constant(nb0));
      const V3<S> u = qt - qb;
      const V3<S> diff = nt - nb;
      const S a_len = ad::norm(diff);
      const S h = ad::dot(diff, u) / a_len;
      const S dh = h - s;
      return w * (s_.k_alpha * ad::dot(nt, nb) + (0.5 * s_.k_height) * (dh * dh) +
                  (0.5 * s_.k_tangent) * (ad::dot(u, u) - h * h));
    };
    total += plate_pair_energy(m, jt, jb, energy, g, H);
  }
  return total;
}

// ---- angle barrier ---------------------------------------------------------------------------
AngleBarrierTerm::AngleBarrierTerm(const Model& m, double activation, double infinite)
    : A_(activation), B_(infinite) {
  UMBRELLA_REQUIRE(activation < 0 && infinite > 0, "angle barrier: need activation < 0 < infinite");
  for (std::size_t j = 0; j < m.joints().size(); ++j)
    if (m.joints()[j].hinge) joints_.push_back(static_cast<int>(j));
}

double AngleBarrierTerm::barrier(double c, double A, double B, double* d1, double* d2) {
  if (d1) *d1 = 0;
  if (d2) *d2 = 0;
  if (c <= A) return 0.0;
  if (c >= B) return std::numeric_limits<double>::infinity();
  const double lam = std::log((B - A) / (B - c));
  const double r = 1.0 / (B - c);
  if (d1) *d1 = 3 * lam * lam * r;
  if (d2) *d2 = 3 * lam * (lam + 2) * r * r;
  return lam * lam * lam;
}

double AngleBarrierTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  double total = 0;
  for (int j : joints_) {
    const auto& b = m.design().joints[j].bounds;
    const int d = m.joint_angle_dof(j);
    const double alpha = m.x()[d];
    double g1, h1, g2, h2;
    total += barrier(alpha - b.hi, A_, B_, &g1, &h1) + barrier(b.lo - alpha, A_, B_, &g2, &h2);
    if (g) (*g)[d] += g1 - g2;
    if (H) H->emplace_back(d, d, h1 + h2);  // always: the pattern must not change
  }
  return total;
}

// ---- attraction ------------------------------------------------------------------------------
std::vector<QueryPoint> midsurface_query_points(const Model& m) {
  std::vector<QueryPoint> pts;
  const auto& d = m.design();
  const double D = m.length_scale();
  for (std::size_t j = 0; j < d.joints.size(); ++j) {
    const auto& jt = d.joints[j];
    if (jt.kind != core::JointKind::XJoint) continue;
    QueryPoint q;
    q.joint_a = static_cast<int>(j);
    q.boundary = jt.boundary;
    if (!q.boundary && jt.target) q.rest_target = *jt.target / D;
    pts.push_back(q);
  }
  for (const auto& u : d.umbrellas) {
    QueryPoint q;
    q.joint_a = u.top_joint;
    q.joint_b = u.bottom_joint;
    if (u.plate_target) q.rest_target = *u.plate_target / D;
    pts.push_back(q);
  }
  return pts;
}

Vec3 query_position(const Model& m, const QueryPoint& p) {
  return p.joint_b < 0 ? m.joint_position(p.joint_a)
                       : Vec3(0.5 * (m.joint_position(p.joint_a) + m.joint_position(p.joint_b)));
}

AttractionTerm::AttractionTerm(const Model& m, std::shared_ptr<const TargetSurface> target,
                               AttractionSettings s)
    : target_(std::move(target)), s_(s), points_(midsurface_query_points(m)) {
  UMBRELLA_REQUIRE(s_.weight >= 0 && std::isfinite(s_.weight), "attraction weight must be finite and >= 0");
  UMBRELLA_REQUIRE(s_.rest_target_share >= 0 && s_.rest_target_share <= 1,
                   "attraction: jp must lie in [0, 1]");
  set_surface_power(s_.surface_power, s_.surface_reference);
  int n_int = 0, n_bdry = 0;
  for (const auto& p : points_) (p.boundary ? n_bdry : n_int)++;
  const double jp = s_.rest_target_share, bm = s_.boundary_multiplier;
  for (const auto& p : points_) {
    // Weights of method-notes §2.6; boundary points have no m̄ term (W = 0 there).
    w_rest_.push_back(p.boundary || !p.rest_target ? 0.0 : jp / (3.0 * n_int));
    const double ws = (1 - jp) / (3.0 * (n_int + bm * n_bdry));
    w_surface_.push_back(p.boundary ? bm * ws : ws);
  }
  l0_ = m.rod_bbox_diagonal();
  face_hint_.assign(points_.size(), -1);
}

void AttractionTerm::set_surface_power(double power, double reference) {
  // Below 4, φ'' = (p/2 − 1)/s_ref·(s/s_ref)^(p/2−2) is unbounded at s → 0 (a point on the target).
  UMBRELLA_REQUIRE(power == 2.0 || (power >= 4 && power <= 32),
                   "attraction: the surface power must be 2 or lie in [4, 32], got ", power);
  UMBRELLA_REQUIRE(power == 2.0 || (std::isfinite(reference) && reference > 0),
                   "attraction: a surface power other than 2 needs a reference distance > 0, got ",
                   reference);
  s_.surface_power = power;
  s_.surface_reference = reference;
}

AttractionTerm::SurfacePull AttractionTerm::surface_pull(double s) const {
  const double p = s_.surface_power;
  if (p == 2.0) return {s, 1.0, 0.0};
  // φ(s) = (2/p)·s_ref·(s/s_ref)^(p/2): φ' = (s/s_ref)^(p/2−1), φ'' = (p/2−1)/s_ref·(s/s_ref)^(p/2−2).
  const double s_ref = 0.5 * s_.surface_reference * s_.surface_reference;
  const double ratio = s / s_ref;
  const double h = 0.5 * p;
  return {s_ref / h * std::pow(ratio, h), std::pow(ratio, h - 1), (h - 1) / s_ref * std::pow(ratio, h - 2)};
}

double AttractionTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  const double c = s_.weight / (l0_ * l0_);
  if (c == 0) return 0;
  double total = 0;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const auto& p = points_[i];
    const Vec3 Q = query_position(m, p);
    const ClosestPoint cp =
        p.boundary ? target_->closest_on_boundary(Q) : target_->closest(Q, &face_hint_[i]);
    const Vec3 rs = Q - cp.point;
    const SurfacePull pull = surface_pull(0.5 * rs.squaredNorm());
    double e = w_surface_[i] * pull.value;
    Vec3 gq = (w_surface_[i] * pull.slope) * rs;
    core::Mat3 hq = (w_surface_[i] * pull.slope) * (core::Mat3::Identity() - cp.jacobian);
    if (pull.curvature != 0) hq += (w_surface_[i] * pull.curvature) * (rs * rs.transpose());
    if (p.rest_target && w_rest_[i] > 0) {
      const Vec3 rr = Q - *p.rest_target;
      e += 0.5 * w_rest_[i] * rr.squaredNorm();
      gq += w_rest_[i] * rr;
      hq += w_rest_[i] * core::Mat3::Identity();
    }
    total += c * e;
    const int ja = m.joint_position_dof(p.joint_a);
    if (p.joint_b < 0) {
      if (g) (*g).segment<3>(ja) += c * gq;
      if (H)
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) H->emplace_back(ja + a, ja + b, c * hq(a, b));
    } else {
      const int jb = m.joint_position_dof(p.joint_b);
      if (g) {
        (*g).segment<3>(ja) += 0.5 * c * gq;
        (*g).segment<3>(jb) += 0.5 * c * gq;
      }
      if (H)
        for (int r : {ja, jb})
          for (int s : {ja, jb})
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b) H->emplace_back(r + a, s + b, 0.25 * c * hq(a, b));
    }
  }
  return total;
}

std::pair<core::Mat3, Vec3> AttractionTerm::best_rigid_motion(const Model& m, int iterations) const {
  const int n = static_cast<int>(points_.size());
  std::vector<Vec3> Q(n);
  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) Q[i] = query_position(m, points_[i]);
  core::Mat3 R = core::Mat3::Identity();
  Vec3 t = Vec3::Zero();
  for (int it = 0; it < iterations; ++it) {
    // For fixed closest points the energy is Σ (W + W_s)|RQ + t − C|² + const with
    // C = (W Q̄ + W_s P) / (W + W_s): a weighted Procrustes problem.
    std::vector<Vec3> C(n);
    double wsum = 0;
    Vec3 qc = Vec3::Zero(), cc = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      const Vec3 y = R * Q[i] + t;
      const Vec3 P = points_[i].boundary ? target_->closest_on_boundary(y).point : target_->closest(y).point;
      const double wr = points_[i].rest_target ? w_rest_[i] : 0.0;
      w[i] = wr + w_surface_[i];
      C[i] = w[i] > 0 ? Vec3((wr * (points_[i].rest_target ? *points_[i].rest_target : Vec3::Zero()) +
                              w_surface_[i] * P) /
                             w[i])
                      : P;
      wsum += w[i];
      qc += w[i] * Q[i];
      cc += w[i] * C[i];
    }
    qc /= wsum;
    cc /= wsum;
    core::Mat3 cov = core::Mat3::Zero();
    for (int i = 0; i < n; ++i) cov += w[i] * (C[i] - cc) * (Q[i] - qc).transpose();
    Eigen::JacobiSVD<core::Mat3> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    core::Mat3 S = core::Mat3::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
    const core::Mat3 Rn = svd.matrixU() * S * svd.matrixV().transpose();
    const Vec3 tn = cc - Rn * qc;
    const double change = (Rn - R).norm() + (tn - t).norm();
    R = Rn;
    t = tn;
    if (change < 1e-14) break;
  }
  return {R, t};
}

// ---- gravity ---------------------------------------------------------------------------------
GravityTerm::GravityTerm(const Model& m, double g_mm_s2, Vec3 direction)
    : force_dir_(direction.normalized()), g_(g_mm_s2) {
  const double D = m.length_scale();
  for (std::size_t s = 0; s < m.segments().size(); ++s) {
    const auto& st = m.segments()[s];
    const double rho = m.design().materials[m.design().segments[s].material].density;  // kg/m³
    // Energy in model units is N·mm / D³; mass per vertex ρ·A·ℓ̄ (1e-9 m³/mm³), g in m/s².
    mass_.push_back(rho * 1e-9 * st.stiffness.area * st.rest_edge_length * D * D * D * (g_ / 1000.0) /
                    (D * D));
  }
}

double GravityTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  // Linear in the rod vertices. Free vertices take the force directly; the two vertices of a
  // terminal edge are functions of its joint (x_a + x_b = 2(q + p(ω, α))), differentiated
  // exactly through the terminal-edge map.
  double total = 0;
  const VectorXd& x = m.x();
  for (std::size_t s = 0; s < m.segments().size(); ++s) {
    const auto& st = m.segments()[s];
    const int n = st.edges;
    const Vec3 f = mass_[s] * force_dir_;
    for (int v = 2; v <= n - 2; ++v) {
      total -= f.dot(x.segment<3>(st.dof + 3 * (v - 2)));
      if (g) (*g).segment<3>(st.dof + 3 * (v - 2)) -= f;
    }
    for (int e = 0; e < 2; ++e) {
      const TerminalEdge& te = m.terminals()[st.terminal[e]];
      const auto& js = m.joints()[te.joint];
      const int edge = te.at_start ? 0 : n - 1;
      const int d = js.dof;
      using S = D2<8>;
      const V3<S> q(S::variable(x[d], 0), S::variable(x[d + 1], 1), S::variable(x[d + 2], 2));
      const V3<S> w(S::variable(x[d + 3], 3), S::variable(x[d + 4], 4), S::variable(x[d + 5], 5));
      const auto out =
          kernels::terminal_map<S>(js.frame, te, st.ref_tangent[edge], st.ref_director[edge], q, w,
                                   S::variable(x[d + 6], 6), S::variable(x[te.length_dof], 7));
      const V3<S> sum = out.xa + out.xb;
      const S en = -(f.x() * sum.x + f.y() * sum.y + f.z() * sum.z);
      total += en.v;
      const int idx[8] = {d, d + 1, d + 2, d + 3, d + 4, d + 5, d + 6, te.length_dof};
      if (g)
        for (int a = 0; a < 8; ++a) (*g)[idx[a]] += en.g[a];
      if (H)
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b) H->emplace_back(idx[a], idx[b], en.h(a, b));
    }
  }
  return total;
}

// ---- problem ---------------------------------------------------------------------------------
double Problem::evaluate(VectorXd* g, Triplets* H) const {
  if (g) g->setZero(model_.num_dofs());
  double e = 0;
  for (const auto& t : terms_) e += t->evaluate(model_, g, H);
  if (g)
    for (int i = 0; i < model_.num_dofs(); ++i)
      if (fixed_[i]) (*g)[i] = 0;
  return e;
}

std::vector<std::pair<std::string, double>> Problem::term_energies() const {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& t : terms_) out.emplace_back(t->name(), t->evaluate(model_, nullptr, nullptr));
  return out;
}

void Problem::fix_rigid_angles() {
  for (std::size_t j = 0; j < model_.joints().size(); ++j)
    if (!model_.joints()[j].hinge) fix(model_.joint_angle_dof(static_cast<int>(j)));
}

void Problem::pin_joint(int j) {
  for (int k = 0; k < 6; ++k) fix(model_.joint_position_dof(j) + k);
}

int Problem::num_free() const {
  return static_cast<int>(std::count(fixed_.begin(), fixed_.end(), false));
}

int central_joint(const Model& m) {
  Vec3 c = Vec3::Zero();
  const auto& d = m.design();
  for (const auto& u : d.umbrellas)
    c += 0.5 * (m.joint_position(u.top_joint) + m.joint_position(u.bottom_joint));
  c /= static_cast<double>(std::max<std::size_t>(1, d.umbrellas.size()));
  int best = -1;
  double bd = 1e300;
  for (const auto& u : d.umbrellas)
    for (int j : {u.top_joint}) {
      const double dist = (m.joint_position(j) - c).norm();
      if (dist < bd) {
        bd = dist;
        best = j;
      }
    }
  return best;
}

}  // namespace umbrella::simulate
