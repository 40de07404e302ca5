// The spacer check (spacer_check.hpp): the actuators replaced by one-sided spacers, re-solved.
#include "umbrella/simulate/spacer_check.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "plate_pair_term.hpp"
#include "rod_kernels.hpp"
#include "scene_terms.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {
using ad::D2;
using ad::V3;

void SpacerSettings::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  UMBRELLA_REQUIRE(positive(normal_stiffness_n_per_mm), "spacers: the normal stiffness must be > 0 N/mm");
  UMBRELLA_REQUIRE(std::isfinite(lateral_stiffness_n_per_mm) && lateral_stiffness_n_per_mm >= 0,
                   "spacers: the lateral stiffness must be >= 0 N/mm");
  UMBRELLA_REQUIRE(!tilt_stiffness_nmm_per_rad ||
                       (std::isfinite(*tilt_stiffness_nmm_per_rad) && *tilt_stiffness_nmm_per_rad >= 0),
                   "spacers: the tilt stiffness must be >= 0 N*mm/rad");
  UMBRELLA_REQUIRE(positive(width_mm), "spacers: the width must be > 0 mm");
  UMBRELLA_REQUIRE(positive(contact_width_mm), "spacers: the contact width must be > 0 mm");
}

double SpacerTerm::penalty(double p, double delta, double* d1, double* d2) {
  if (p <= 0) {
    if (d1) *d1 = 0;
    if (d2) *d2 = 0;
    return 0;
  }
  if (p < delta) {
    if (d1) *d1 = p * p / (2 * delta);
    if (d2) *d2 = p / delta;
    return p * p * p / (6 * delta);
  }
  if (d1) *d1 = p - 0.5 * delta;
  if (d2) *d2 = 1;
  return 0.5 * p * p - 0.5 * delta * p + delta * delta / 6;
}

SpacerTerm::SpacerTerm(const Model& m, std::vector<int> umbrellas, std::vector<double> spacing,
                       const SpacerSettings& s)
    : umbrellas_(std::move(umbrellas)), spacing_(std::move(spacing)), D_(m.length_scale()) {
  s.validate();
  UMBRELLA_REQUIRE(umbrellas_.size() == spacing_.size(), "spacers: one spacing per umbrella");
  const auto& um = m.design().umbrellas;
  for (std::size_t k = 0; k < umbrellas_.size(); ++k) {
    const int u = umbrellas_[k];
    UMBRELLA_REQUIRE(u >= 0 && u < static_cast<int>(um.size()), "spacers: umbrella ", u, " does not exist");
    UMBRELLA_REQUIRE(std::isfinite(spacing_[k]) && spacing_[k] > 0, "spacers: spacing must be > 0");
    const int jt = um[u].top_joint, jb = um[u].bottom_joint;
    offset0_.push_back(m.joint_position(jt) - m.joint_position(jb));
    top_normal0_.push_back(m.joint_normal(jt));
    // The frame carried to the current ω (insertion may be at a state with pending rotations).
    const Vec3 w = m.x().segment<3>(m.joint_rotation_dof(jb));
    const Eigen::Matrix3d Rw = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                                            : Eigen::Matrix3d::Identity();
    bottom_frame0_.push_back(Rw * m.joints()[jb].frame);
  }
  // Model units: energy N·mm / D³, length mm / D.
  const double R = s.width_mm / std::sqrt(3.0);
  const double kr = s.tilt_stiffness_nmm_per_rad ? *s.tilt_stiffness_nmm_per_rad
                                                 : s.normal_stiffness_n_per_mm * 5 * R * R / 24;
  kn_ = s.normal_stiffness_n_per_mm / D_;
  kt_ = s.lateral_stiffness_n_per_mm / D_;
  kr_ = kr / (D_ * D_ * D_);
  delta_ = s.contact_width_mm / D_;
}

namespace {
// p ↦ ψ(p) (or another scalar function with its derivatives) on any scalar type.
template <typename S, typename F>
S chain(const S& p, F f) {
  if constexpr (std::is_same_v<S, double>) {
    return f(p, nullptr, nullptr);
  } else {
    double d1 = 0, d2 = 0;
    const double v = f(p.v, &d1, &d2);
    return ad::apply(p, v, d1, d2);
  }
}
}  // namespace

double SpacerTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  const auto& um = m.design().umbrellas;
  double total = 0;
  for (std::size_t k = 0; k < umbrellas_.size(); ++k) {
    const int u = umbrellas_[k];
    const int jt = um[u].top_joint, jb = um[u].bottom_joint;
    const Vec3 nt0 = m.joints()[jt].frame.col(2), nb0 = m.joints()[jb].frame.col(2);
    // The bottom plate's rotation since insertion, up to its pending ω.
    const Eigen::Matrix3d rel = m.joints()[jb].frame * bottom_frame0_[k].transpose();
    const Vec3 offset = rel * offset0_[k], top_normal = rel * top_normal0_[k];
    const double s = spacing_[k];
    auto energy = [&](auto qt, auto wt, auto qb, auto wb) {
      using S = std::decay_t<decltype(qt.x)>;
      const V3<S> nt = ad::rotate(wt, V3<S>::constant(nt0));
      const V3<S> nb = ad::rotate(wb, V3<S>::constant(nb0));
      const V3<S> uv = qt - qb;
      const V3<S> diff = nt - nb;
      const V3<S> a = ad::inv(ad::norm(diff)) * diff;
      const S p = s - ad::dot(a, uv);
      const S pressed =
          kn_ * chain(p, [this](double v, double* d1, double* d2) { return penalty(v, delta_, d1, d2); });
      const V3<S> slip = uv - ad::rotate(wb, V3<S>::constant(offset));
      const S along = ad::dot(slip, a);
      const V3<S> tilt = nt - ad::rotate(wb, V3<S>::constant(top_normal));
      const S e =
          pressed + (0.5 * kt_) * (ad::dot(slip, slip) - along * along) + (0.5 * kr_) * ad::dot(tilt, tilt);
      return e;
    };
    // Every Hessian entry, also for an open spacer: the solver's sparsity pattern must not change.
    total += plate_pair_energy(m, jt, jb, energy, g, H);
  }
  return total;
}

double SpacerTerm::compression(const Model& m, int k) const {
  const auto& um = m.design().umbrellas[umbrellas_[k]];
  const Vec3 nt = m.joint_normal(um.top_joint), nb = m.joint_normal(um.bottom_joint);
  const Vec3 a = (nt - nb).normalized();
  return spacing_[k] - a.dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
}

double SpacerTerm::force_n(const Model& m, int k) const {
  double d1 = 0;
  penalty(compression(m, k), delta_, &d1, nullptr);
  return kn_ * d1 * D_ * D_;  // model force × D² = N
}

namespace {

core::TriangleMesh scaled(const core::TriangleMesh& t, double s) {
  core::TriangleMesh r = t;
  for (auto& v : r.vertices) v *= s;
  return r;
}

// The scene's actuated umbrellas and their centre spacings (model units), as deploy() sets them.
std::pair<std::vector<int>, std::vector<double>> scene_spacers(const Model& m,
                                                               const DeploymentOptions& scene) {
  const auto& d = m.design();
  const int nu = static_cast<int>(d.umbrellas.size());
  const double factor = scene.spacing_factor > 0 ? scene.spacing_factor : d.params.target_spacing_factor;
  std::vector<int> umbrellas = scene.actuated;
  if (umbrellas.empty())
    for (int u = 0; u < nu; ++u) umbrellas.push_back(u);
  std::vector<double> spacing;
  for (int u : umbrellas) {
    UMBRELLA_REQUIRE(u >= 0 && u < nu, "spacer check: actuated umbrella ", u, " does not exist");
    double f = factor;
    for (const auto& [v, fv] : scene.umbrella_spacing_factors)
      if (v == u) f = fv;
    spacing.push_back(f * d.params.thickness / m.length_scale());
  }
  return {umbrellas, spacing};
}

// The release's Newton settings (deploy(): the final check's tolerance and budget).
NewtonOptions release_newton(const DeploymentOptions& scene) {
  NewtonOptions n = scene.newton;
  n.gradient_tolerance =
      std::max(n.gradient_tolerance * scene.release_tolerance_factor, std::min(n.gradient_tolerance, 1e-10));
  n.curvilinear_shift = scene.release_curvilinear_shift;
  if (scene.release_max_iterations > 0) n.max_iterations = scene.release_max_iterations;
  return n;
}

// Actuator force along a at the actuated state, N (> 0: it pushes the plates apart).
double actuator_push_n(const Model& m, const DeploymentOptions& scene, int u, double s) {
  const auto& um = m.design().umbrellas[u];
  const Vec3 nt = m.joint_normal(um.top_joint), nb = m.joint_normal(um.bottom_joint);
  const double h =
      (nt - nb).normalized().dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
  const double w = scene.mode == DeploymentMode::Staged || scene.weights.empty() ? 1.0 : scene.weights.back();
  const double D = m.length_scale();
  return w * ActuatorSettings{}.k_height * (s - h) * D * D;
}

}  // namespace

SpacerCheck spacer_check(const Model& actuated, const DeploymentOptions& scene, const SpacerCheckOptions& o) {
  o.spacer.validate();
  UMBRELLA_REQUIRE(std::isfinite(o.contact_tolerance_mm) && o.contact_tolerance_mm >= 0,
                   "spacer check: the contact tolerance must be >= 0 mm");
  UMBRELLA_REQUIRE(std::isfinite(o.basin_fraction) && o.basin_fraction > 0,
                   "spacer check: the basin fraction must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(o.friction_coefficient) && o.friction_coefficient >= 0,
                   "spacer check: the friction coefficient must be >= 0");
  SpacerCheck out;
  Model before = actuated;
  before.reset_parametrization();
  Model m = before;
  const auto& d = m.design();
  const double D = m.length_scale();
  const TargetSurface target_mm(d.target);
  auto [umbrellas, spacing] = scene_spacers(m, scene);
  UMBRELLA_REQUIRE(!umbrellas.empty(), "spacer check: the scene actuates no umbrella, so there is no spacer");

  Problem problem(m);
  problem.add(std::make_unique<RodElasticTerm>(m));
  auto term = std::make_unique<SpacerTerm>(m, umbrellas, spacing, o.spacer);
  const SpacerTerm* spacers = term.get();
  problem.add(std::move(term));
  if (scene.barrier) problem.add(std::make_unique<AngleBarrierTerm>(m));
  if (scene.gravity) problem.add(scene_gravity(m, scene));
  problem.fix_rigid_angles();
  // The final check's pins: the scene's joints, or the central one.
  const bool user_pins = !scene.pinned_joints.empty();
  if (!user_pins) problem.pin_joint(central_joint(m));
  for (int j : scene.pinned_joints) {
    UMBRELLA_REQUIRE(j >= 0 && j < static_cast<int>(m.joints().size()), "pinned joint ", j,
                     " does not exist");
    problem.pin_joint(j);
  }
  const NewtonOptions newton = o.use_scene_newton ? release_newton(scene) : o.newton;
  const NewtonReport r = solve_equilibrium(problem, newton);
  out.converged = r.converged;
  out.reason = r.reason;
  out.newton_iterations = r.iterations;
  out.gradient_norm = r.gradient_norm;

  for (std::size_t j = 0; j < m.joints().size(); ++j)
    out.max_joint_displacement_mm = std::max(
        out.max_joint_displacement_mm,
        D * (m.joint_position(static_cast<int>(j)) - before.joint_position(static_cast<int>(j))).norm());
  for (std::size_t k = 0; k < umbrellas.size(); ++k) {
    const int u = umbrellas[k];
    const auto& um = d.umbrellas[u];
    SpacerResult s;
    s.umbrella = u;
    s.spacing_mm = D * spacing[k];
    s.actuator_force_n = actuator_push_n(before, scene, u, spacing[k]);
    s.compression_n = spacers->force_n(m, static_cast<int>(k));
    s.opening_mm = std::max(0.0, -D * spacers->compression(m, static_cast<int>(k)));
    s.contact = s.opening_mm <= o.contact_tolerance_mm;
    // The lateral force: the slip spring's pull on the top plate, tangential to a.
    VectorXd g = VectorXd::Zero(m.num_dofs());
    SpacerTerm one(before, {u}, {spacing[k]}, o.spacer);
    one.evaluate(m, &g, nullptr);
    const Vec3 nt = m.joint_normal(um.top_joint), nb = m.joint_normal(um.bottom_joint);
    const Vec3 a = (nt - nb).normalized();
    const Vec3 f = g.segment<3>(m.joint_position_dof(um.top_joint));
    s.lateral_n = D * D * (f - a.dot(f) * a).norm();
    s.friction_ratio = s.compression_n > 0 ? s.lateral_n / s.compression_n : 0.0;
    for (int j : {um.top_joint, um.bottom_joint})
      s.plate_displacement_mm =
          std::max(s.plate_displacement_mm, D * (m.joint_position(j) - before.joint_position(j)).norm());
    if (!s.contact) ++out.lost_contact;
    if (s.contact && s.friction_ratio > o.friction_coefficient) ++out.above_friction;
    if (s.contact) out.max_friction_ratio = std::max(out.max_friction_ratio, s.friction_ratio);
    out.spacers.push_back(s);
  }
  out.basin_limit_mm = o.basin_fraction * target_mm.bbox_diagonal();
  out.in_basin = out.converged && out.max_joint_displacement_mm <= out.basin_limit_mm;
  out.holds = out.converged && out.lost_contact == 0 && out.in_basin;

  // Place the shape where the final check places its own (the attraction's best rigid motion),
  // so that the two deviations compare shapes, not placements.
  const GravityTerm* gravity = problem.find<GravityTerm>();
  if (!user_pins && !gravity) {
    auto target_model = std::make_shared<TargetSurface>(scaled(d.target, 1.0 / D));
    const AttractionTerm attraction(
        m, target_model,
        AttractionSettings{scene.attraction > 0 ? scene.attraction : 0.1, scene.attraction_rest_share, 1.0});
    const auto [R, t] = attraction.best_rigid_motion(m);
    m.apply_rigid_motion(R, t);
  }
  out.actuated = measure_deviation(before, target_mm);
  out.held = measure_deviation(m, target_mm);
  out.state = m.state();
  // Only a structure that holds with located spacers asks whether it would without them.
  if (o.frictionless_variant && out.holds) {
    SpacerCheckOptions free = o;
    free.frictionless_variant = false;
    free.spacer.lateral_stiffness_n_per_mm = 0;
    free.spacer.tilt_stiffness_nmm_per_rad = 0.0;
    const SpacerCheck f = spacer_check(actuated, scene, free);
    out.frictionless_checked = true;
    out.frictionless_converged = f.converged;
    out.frictionless_holds = f.holds;
    out.frictionless_lost_contact = f.lost_contact;
    out.frictionless_max_joint_displacement_mm = f.max_joint_displacement_mm;
    out.frictionless_held = f.held;
  }
  return out;
}

}  // namespace umbrella::simulate
