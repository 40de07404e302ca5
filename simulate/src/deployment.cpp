#include "umbrella/simulate/deployment.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "scene_terms.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::simulate {

void DeploymentOptions::validate() const {
  model.validate();
  newton.validate();
  UMBRELLA_REQUIRE(mode != DeploymentMode::Direct || !weights.empty(),
                   "deployment: the weight schedule is empty");
  for (double w : weights)
    UMBRELLA_REQUIRE(w > 0 && std::isfinite(w), "deployment: weights must be > 0, got ", w);
  UMBRELLA_REQUIRE(std::isfinite(round_tolerance) && round_tolerance >= 0 && round_tolerance < 1,
                   "deployment: the round tolerance must lie in [0, 1), got ", round_tolerance);
  UMBRELLA_REQUIRE(std::isfinite(release_curvilinear_shift) && release_curvilinear_shift >= 0 &&
                       release_curvilinear_shift <= 1,
                   "deployment: the release's curvilinear shift must lie in [0, 1], got ",
                   release_curvilinear_shift);
  UMBRELLA_REQUIRE(release_max_iterations >= 0 && release_max_iterations <= 1000000,
                   "deployment: the release's iteration budget must be >= 0, got ", release_max_iterations);
  UMBRELLA_REQUIRE(std::isfinite(release_tolerance_factor) && release_tolerance_factor > 0 &&
                       release_tolerance_factor <= 1,
                   "deployment: the release's tolerance factor must lie in (0, 1], got ",
                   release_tolerance_factor);
  UMBRELLA_REQUIRE(staged_steps >= 1 && staged_steps <= 1000, "deployment: --steps must lie in [1, 1000]");
  UMBRELLA_REQUIRE(std::isfinite(spacing_factor) && spacing_factor <= 1000, "deployment: bad spacing factor");
  UMBRELLA_REQUIRE(attraction >= 0 && std::isfinite(attraction),
                   "deployment: attraction weight must be >= 0");
  UMBRELLA_REQUIRE(std::isfinite(symmetry_break_angle) && std::abs(symmetry_break_angle) < 0.1,
                   "deployment: symmetry-break angle must be small");
  for (const auto& [u, f] : umbrella_spacing_factors)
    UMBRELLA_REQUIRE(u >= 0 && std::isfinite(f) && f > 0 && f <= 1000, "deployment: bad spacing factor ", f,
                     " for umbrella ", u);
  for (std::size_t a = 0; a < actuated.size(); ++a)
    for (std::size_t b = a + 1; b < actuated.size(); ++b)
      UMBRELLA_REQUIRE(actuated[a] != actuated[b], "deployment: umbrella ", actuated[a],
                       " is actuated twice");
  for (std::size_t a = 0; a < umbrella_spacing_factors.size(); ++a)
    for (std::size_t b = a + 1; b < umbrella_spacing_factors.size(); ++b)
      UMBRELLA_REQUIRE(umbrella_spacing_factors[a].first != umbrella_spacing_factors[b].first,
                       "deployment: umbrella ", umbrella_spacing_factors[a].first,
                       " has two spacing factors");
  for (int j : pinned_joints) UMBRELLA_REQUIRE(j >= 0, "deployment: pinned joint ", j, " does not exist");
  for (std::size_t a = 0; a < supports.size(); ++a) {
    UMBRELLA_REQUIRE(supports[a].joint >= 0 && supports[a].position.allFinite(), "deployment: support ", a,
                     " needs a joint and a finite position");
    for (std::size_t b = a + 1; b < supports.size(); ++b)
      UMBRELLA_REQUIRE(supports[a].joint != supports[b].joint, "deployment: joint ", supports[a].joint,
                       " has two supports");
  }
  UMBRELLA_REQUIRE(std::isfinite(support_stiffness) && support_stiffness > 0,
                   "deployment: the support stiffness must be > 0");
  UMBRELLA_REQUIRE(!gravity_density || (std::isfinite(*gravity_density) && *gravity_density >= 0),
                   "deployment: gravity density must be >= 0 kg/m^3");
  UMBRELLA_REQUIRE(gravity_direction.allFinite() && gravity_direction.norm() > 0,
                   "deployment: gravity direction must be a non-zero vector");
  UMBRELLA_REQUIRE(std::isfinite(gravity_acceleration) && gravity_acceleration > 0,
                   "deployment: gravity acceleration must be > 0");
}

void use_fast_continuation(DeploymentOptions& o) {
  o.round_tolerance = 1e-3;
  o.newton.nonmonotone_window = 10;
}

namespace {
// The deviation with the target given in units of `unit_mm` mm (1: a surface in mm; the model's
// length scale: the attraction's surface, so that a deployment builds one AABB tree, not two:
// 37 ms each on the dome's 39k-face target). `diag_mm`: the target's bounding-box diagonal.
Deviation deviation_from(const Model& m, const TargetSurface& target, double unit_mm, double diag_mm) {
  Deviation dev;
  dev.bbox_diagonal_mm = diag_mm;
  const double D = m.length_scale() / unit_mm;
  double sum = 0;
  for (const auto& q : midsurface_query_points(m)) {
    const Vec3 p = D * query_position(m, q);
    const Vec3 c = q.boundary ? target.closest_on_boundary(p).point : target.closest(p).point;
    const double d = unit_mm * (p - c).norm();
    dev.per_point_mm.push_back(d);
    dev.max_rel = std::max(dev.max_rel, d);
    sum += d;
  }
  const double n = std::max<std::size_t>(1, dev.per_point_mm.size());
  dev.mean_rel = sum / n / dev.bbox_diagonal_mm;
  dev.max_rel /= dev.bbox_diagonal_mm;
  return dev;
}
}  // namespace

Deviation measure_deviation(const Model& m, const TargetSurface& target) {
  return deviation_from(m, target, 1.0, target.bbox_diagonal());
}

std::vector<Vec3> joint_positions_mm(const Model& m) {
  std::vector<Vec3> out;
  for (std::size_t j = 0; j < m.joints().size(); ++j)
    out.push_back(m.length_scale() * m.joint_position(static_cast<int>(j)));
  return out;
}

namespace {
core::TriangleMesh scaled(const core::TriangleMesh& t, double s) {
  core::TriangleMesh r = t;
  for (auto& v : r.vertices) v *= s;
  return r;
}

// Whether a gravity term of the problem carries any weight (a zero density weighs nothing).
bool has_weight(const Problem& p) {
  const GravityTerm* gravity = p.find<GravityTerm>();
  if (!gravity) return false;
  VectorXd g = VectorXd::Zero(p.model().num_dofs());
  gravity->evaluate(p.model(), &g, nullptr);
  return g.lpNorm<Eigen::Infinity>() > 0;
}

void accumulate(DeploymentReport& rep, const NewtonReport& r) {
  rep.rounds.push_back(r);
  rep.newton_iterations += r.iterations;
  rep.assembly_s += r.time_assembly_s;
  rep.factorization_s += r.time_factorization_s;
  rep.gradient_norm = r.gradient_norm;
}
}  // namespace

DeploymentReport deploy(Model& model, const DeploymentOptions& opt) {
  opt.validate();
  const auto t0 = std::chrono::steady_clock::now();
  DeploymentReport rep;
  const auto& d = model.design();
  // Without arms the plates are unconnected rigid bodies (e.g. a single umbrella whose boundary
  // arms were dropped): the actuators could only slide them into each other.
  UMBRELLA_REQUIRE(d.count(core::SegmentKind::Arm) > 0,
                   "deployment: the design has no arms, so its plates are not linked and nothing can deploy "
                   "(a single umbrella needs its boundary arms: design --boundary-arms keep)");
  const double D = model.length_scale();
  const double factor = opt.spacing_factor > 0 ? opt.spacing_factor : d.params.target_spacing_factor;
  const double s_target = factor * d.params.thickness / D;
  auto target_model = std::make_shared<TargetSurface>(scaled(d.target, 1.0 / D));
  const double diag_mm = core::bounding_box(d.target.vertices).diagonal();

  if (!opt.from_current_state) model.set_hinge_angles(opt.symmetry_break_angle);
  Problem problem(model);
  problem.add(std::make_unique<RodElasticTerm>(model));
  ActuatorSettings act;
  if (opt.actuated.empty()) {
    for (std::size_t u = 0; u < d.umbrellas.size(); ++u) act.umbrellas.push_back(static_cast<int>(u));
  } else {
    for (int u : opt.actuated) {
      UMBRELLA_REQUIRE(u >= 0 && u < static_cast<int>(d.umbrellas.size()), "actuated umbrella ", u,
                       " does not exist (the design has ", d.umbrellas.size(), " umbrellas)");
      act.umbrellas.push_back(u);
    }
  }
  act.weights.assign(act.umbrellas.size(), opt.weights.front());
  act.target_spacing.assign(act.umbrellas.size(), s_target);
  for (const auto& [u, f] : opt.umbrella_spacing_factors) {
    const auto it = std::find(act.umbrellas.begin(), act.umbrellas.end(), u);
    UMBRELLA_REQUIRE(it != act.umbrellas.end(), "spacing factor given for umbrella ", u,
                     ", which is not actuated");
    act.target_spacing[it - act.umbrellas.begin()] = f * d.params.thickness / D;
  }
  const std::vector<double> s_goal = act.target_spacing;
  std::vector<double> rest_sep;
  for (int u : act.umbrellas)
    rest_sep.push_back((d.umbrellas[u].top_height + d.umbrellas[u].bottom_height) / D);
  ActuatorTerm* actuators = nullptr;
  if (!act.umbrellas.empty()) {
    auto a = std::make_unique<ActuatorTerm>(act);
    actuators = a.get();
    problem.add(std::move(a));
  }
  if (opt.barrier) problem.add(std::make_unique<AngleBarrierTerm>(model));
  AttractionTerm* attraction = nullptr;
  if (opt.attraction > 0) {
    auto t = std::make_unique<AttractionTerm>(
        model, target_model, AttractionSettings{opt.attraction, opt.attraction_rest_share, 1.0});
    attraction = t.get();
    problem.add(std::move(t));
  }
  if (opt.gravity) problem.add(scene_gravity(model, opt));
  if (!opt.supports.empty()) {
    std::vector<SupportPoint> held = opt.supports;
    for (auto& sp : held) {
      UMBRELLA_REQUIRE(sp.joint < static_cast<int>(model.joints().size()), "support on joint ", sp.joint,
                       ", which does not exist (", model.joints().size(), " joints)");
      sp.position /= D;
    }
    problem.add(std::make_unique<SupportTerm>(std::move(held), opt.support_stiffness));
  }
  problem.fix_rigid_angles();
  const int pinned = central_joint(model);
  // Pins or three supports hold the structure where they are: no central pin, no placement.
  const bool user_pins = !opt.pinned_joints.empty() || opt.supports.size() >= 3;
  for (int j : opt.pinned_joints) {
    UMBRELLA_REQUIRE(j < static_cast<int>(model.joints().size()), "pinned joint ", j, " does not exist (",
                     model.joints().size(), " joints)");
    problem.pin_joint(j);
    rep.pinned_joints.push_back(j);
  }
  if (opt.pin || (opt.attraction == 0 && !user_pins)) {
    problem.pin_joint(pinned);
    if (std::find(rep.pinned_joints.begin(), rep.pinned_joints.end(), pinned) == rep.pinned_joints.end())
      rep.pinned_joints.push_back(pinned);
  }
  for (const auto& t : problem.terms()) {
    rep.terms.push_back(t->name());
    rep.term_counts.push_back(t->count());
  }
  rep.dofs = model.num_dofs();
  rep.free_dofs = problem.num_free();

  bool ok = true;
  // One sparsity pattern and symbolic analysis for all rounds and the final check.
  NewtonWorkspace workspace;
  // `intermediate`: a weight round or stage whose state only starts the next one.
  auto run = [&](const char* what, bool intermediate = false, bool release = false) {
    NewtonOptions newton = opt.newton;
    if (intermediate && opt.round_tolerance > 0)
      newton.gradient_tolerance = std::max(opt.round_tolerance, newton.gradient_tolerance);
    if (release) {
      // Not below 1e-10 (round-off: at 16 edges per segment the stiff stretching leaves |g| ~ 1e-10),
      // unless the user asked for less.
      newton.gradient_tolerance = std::max(newton.gradient_tolerance * opt.release_tolerance_factor,
                                           std::min(newton.gradient_tolerance, 1e-10));
      newton.curvilinear_shift = opt.release_curvilinear_shift;
      if (opt.release_max_iterations > 0) newton.max_iterations = opt.release_max_iterations;
    }
    const NewtonReport r = solve_equilibrium(problem, newton, &workspace);
    accumulate(rep, r);
    spdlog::debug("{}: {} iterations, |g| = {:.3e}, {}", what, r.iterations, r.gradient_norm, r.reason);
    if (!r.converged) {
      ok = false;
      rep.reason = std::string(what) + ": " + r.reason;
    }
    return r.converged;
  };
  if (opt.mode == DeploymentMode::Direct) {
    for (std::size_t k = 0; k < opt.weights.size(); ++k) {
      if (actuators) actuators->settings().weights.assign(act.umbrellas.size(), opt.weights[k]);
      if (!run("weight round", k + 1 < opt.weights.size())) break;
    }
  } else {
    if (actuators) actuators->settings().weights.assign(act.umbrellas.size(), 1.0);
    for (int k = 1; k <= opt.staged_steps && ok; ++k) {
      const double lam = static_cast<double>(k) / opt.staged_steps;
      if (actuators)
        for (std::size_t i = 0; i < act.umbrellas.size(); ++i)
          actuators->settings().target_spacing[i] = (1 - lam) * rest_sep[i] + lam * s_goal[i];
      run("stage", k < opt.staged_steps);
    }
  }
  rep.deviation_before_check = deviation_from(model, *target_model, D, diag_mm);
  if (ok && opt.final_check && attraction) {
    // Paper §4: validate without fictitious forces: ε = 0, central joint pinned.
    const double eps = attraction->weight();
    attraction->set_weight(0.0);
    if (!user_pins) problem.pin_joint(pinned);
    run("final check (pinned, no attraction)", false, true);
    // Under gravity the orientation is part of the problem: a rigid motion would rotate the
    // equilibrium out of balance with its weight, so the state stays where the pin holds it.
    if (opt.place_on_target && !user_pins && !has_weight(problem)) {
      attraction->set_weight(eps);
      const auto [R, t] = attraction->best_rigid_motion(model);
      model.apply_rigid_motion(R, t);
      attraction->set_weight(0.0);
    }
  }
  rep.converged = ok;
  if (ok) rep.reason = "converged";
  rep.energies = problem.term_energies();
  rep.deviation = deviation_from(model, *target_model, D, diag_mm);
  rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace umbrella::simulate
