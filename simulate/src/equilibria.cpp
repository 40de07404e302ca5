// Multistability census and deployment plans (see equilibria.hpp).
#include "umbrella/simulate/equilibria.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "umbrella/core/error.hpp"
#include "umbrella/simulate/analysis.hpp"

namespace umbrella::simulate {
namespace {

std::vector<Vec3> joints_at(const core::Design& d, const ModelOptions& options, const ModelState& s) {
  Model m(d, options);
  m.set_state(s);
  return joint_positions_mm(m);
}

std::vector<Vec3> midsurface_mm(const core::Design& d, const ModelOptions& options, const ModelState& s) {
  Model m(d, options);
  m.set_state(s);
  std::vector<Vec3> out;
  for (const auto& q : midsurface_query_points(m)) out.push_back(m.length_scale() * query_position(m, q));
  return out;
}

// Lowest non-rigid stiffness eigenvalue at `state` (NaN when the eigen solve fails: reported,
// not fatal, since the census is still informative without it).
double lowest_eigenvalue(const core::Design& d, const DeploymentOptions& scene, const ModelState& state) {
  Model m(d, scene.model);
  m.set_state(state);
  try {
    return stiffness_modes(m, scene, 1).lowest_nontrivial;
  } catch (const std::exception& e) {
    spdlog::warn("equilibria: stiffness of an equilibrium failed: {}", e.what());
    return std::numeric_limits<double>::quiet_NaN();
  }
}

// Support joints: spread over the structure and where the attempt strays farthest from the
// target (farthest-point sampling weighted by the displacement), so that a few posts pin the
// shape where the wrong equilibrium departs from the right one.
std::vector<int> choose_support_joints(const std::vector<Vec3>& attempt, const std::vector<Vec3>& target,
                                       int count) {
  const auto [R, t] = rigid_alignment(attempt, target);
  std::vector<double> moved(target.size());
  for (std::size_t j = 0; j < target.size(); ++j) moved[j] = (R * attempt[j] + t - target[j]).norm();
  std::vector<int> chosen;
  std::vector<double> gap(target.size(), std::numeric_limits<double>::infinity());
  count = std::min<int>(count, static_cast<int>(target.size()));
  while (static_cast<int>(chosen.size()) < count) {
    int best = -1;
    double best_score = -1;
    for (std::size_t j = 0; j < target.size(); ++j) {
      if (std::find(chosen.begin(), chosen.end(), static_cast<int>(j)) != chosen.end()) continue;
      // The first joint by displacement alone; then displacement (floored, so that a spread
      // still happens where nothing moved) times the distance to the supports already chosen.
      const double score = chosen.empty() ? moved[j] : (moved[j] + 1e-6) * gap[j];
      if (score > best_score) best_score = score, best = static_cast<int>(j);
    }
    chosen.push_back(best);
    for (std::size_t j = 0; j < target.size(); ++j)
      gap[j] = std::min(gap[j], (target[j] - target[best]).norm());
  }
  return chosen;
}

DeploymentProcedure supported_procedure(const core::Design& d, const DeploymentOptions& scene,
                                        const std::vector<PlannedSupport>& supports,
                                        const std::vector<Vec3>& rest_joints,
                                        const std::vector<Vec3>& target) {
  // The simulation holds the supports in the rest state's frame (the target equilibrium aligned
  // with the flat assembly), so that the posts lift the structure where it lies instead of
  // dragging it across the workshop; the plan reports them in the target's frame.
  const auto [R, t] = rigid_alignment(target, rest_joints);
  std::vector<std::pair<int, double>> all;
  for (int u : scene_umbrellas(d, scene)) all.emplace_back(u, 1.0);
  DeploymentStep held{str_cat("spacers in, ", supports.size(), " joints on supports"), all, {}, false};
  for (const auto& s : supports) held.supports.push_back({s.joint, R * s.position_mm + t});
  DeploymentStep released{"supports removed", all, {}, false};
  return {str_cat(supports.size(), " supports"),
          str_cat("posts hold ", supports.size(),
                  " joints at their target positions while every spacer goes in; then the posts are removed"),
          {held, released},
          {}};
}

}  // namespace

// When no attempt reaches the target, the closest one is what the builder is told to expect, so it
// must be a state that stays: a Newton descent can end where the Hessian is indefinite (measured:
// "centre out" ended 1.1 % of the diagonal from an optimised saddle at such a state).
int closest_stable_attempt(const core::Design& d, const DeploymentOptions& scene, DeploymentPlan& plan) {
  plan.tried_lowest_eigenvalue.resize(plan.tried.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<int> order;
  for (int k = 0; k < static_cast<int>(plan.tried.size()); ++k)
    if (std::isfinite(plan.tried_distance[k])) order.push_back(k);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return plan.tried_distance[a] < plan.tried_distance[b]; });
  for (int k : order) {
    double& lambda = plan.tried_lowest_eigenvalue[k];
    if (!std::isfinite(lambda)) lambda = lowest_eigenvalue(d, scene, plan.tried[k].state);
    if (lambda > 0) return k;
    spdlog::warn(
        "plan: {} ends {:.3g} % of the diagonal from the target at a state that is not stable "
        "(lowest eigenvalue {:.3g}): not a state to build",
        plan.tried[k].procedure, 100 * plan.tried_distance[k], lambda);
  }
  return order.empty() ? -1 : order.front();
}

void CensusOptions::validate() const {
  UMBRELLA_REQUIRE(same_tolerance > 0 && same_tolerance < 0.5, "equilibria: same_tolerance ", same_tolerance,
                   " is not in (0, 0.5)");
  UMBRELLA_REQUIRE(mirror_tolerance > 0 && mirror_tolerance < 0.5, "equilibria: mirror_tolerance ",
                   mirror_tolerance, " is not in (0, 0.5)");
  UMBRELLA_REQUIRE(stages >= 1 && stages <= 100, "equilibria: stages ", stages, " is not in 1..100");
}

void PlanOptions::validate() const {
  UMBRELLA_REQUIRE(same_tolerance > 0 && same_tolerance < 0.5, "plan: same_tolerance ", same_tolerance,
                   " is not in (0, 0.5)");
  UMBRELLA_REQUIRE(stages >= 1 && stages <= 100, "plan: stages ", stages, " is not in 1..100");
  for (int n : support_counts)
    UMBRELLA_REQUIRE(n >= 3 && n <= 1000, "plan: supports: ", n, " is not a number of supports in 3..1000");
}

EquilibriumCensus equilibrium_census(const core::Design& d, const DeploymentOptions& scene,
                                     const std::optional<ModelState>& given, const CensusOptions& o) {
  o.validate();
  EquilibriumCensus c;
  c.same_tolerance = o.same_tolerance;
  const double diagonal = TargetSurface(d.target).bbox_diagonal();
  std::vector<std::vector<Vec3>> shapes;  // per equilibrium
  auto add = [&](const std::string& who, const ModelState& s, const Deviation& dev, double energy_nmm) {
    const std::vector<Vec3> joints = joints_at(d, scene.model, s);
    for (std::size_t k = 0; k < shapes.size(); ++k)
      if (shape_distance(joints, shapes[k], diagonal) < o.same_tolerance) {
        c.equilibria[k].procedures.push_back(who);
        return;
      }
    FoundEquilibrium e;
    e.state = s;
    e.procedures = {who};
    e.deviation = dev;
    e.elastic_energy_nmm = energy_nmm;
    c.equilibria.push_back(std::move(e));
    shapes.push_back(joints);
  };
  const TargetSurface target_mm(d.target);
  std::vector<Vec3> given_joints;
  InitialBow bow;
  if (given) {
    Model m(d, scene.model);
    m.set_state(*given);
    bow = bow_towards(m);
    place_on_target(m, scene);
    given_joints = joint_positions_mm(m);
    add("given state", m.state(), measure_deviation(m, target_mm),
        m.elastic_energy() * std::pow(m.length_scale(), 3));
  }
  for (DeploymentProcedure& p : standard_procedures(d, scene, o.stages)) {
    spdlog::info("equilibria: deploying from rest, {}", p.name);
    p.bow = bow;
    ProcedureOutcome r = simulate_procedure(d, scene, p);
    if (r.converged)
      add(p.name, r.state, r.deviation, r.elastic_energy_nmm);
    else
      spdlog::warn("equilibria: {} did not converge: {}", p.name, r.reason);
    c.outcomes.push_back(std::move(r));
  }
  for (std::size_t k = 0; k < c.equilibria.size(); ++k) {
    FoundEquilibrium& e = c.equilibria[k];
    if (given) e.distance_to_given = shape_distance(shapes[k], given_joints, diagonal);
    if (o.stiffness) {
      e.lowest_eigenvalue = lowest_eigenvalue(d, scene, e.state);
      e.stable = std::isfinite(e.lowest_eigenvalue) && e.lowest_eigenvalue > 0;
    } else {
      e.lowest_eigenvalue = std::numeric_limits<double>::quiet_NaN();
      e.stable = true;  // every state a Newton descent ends on, unless the eigenvalue says otherwise
    }
  }
  std::vector<std::size_t> order(c.equilibria.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return c.equilibria[a].deviation.max_rel < c.equilibria[b].deviation.max_rel;
  });
  std::vector<FoundEquilibrium> sorted;
  for (std::size_t k : order) sorted.push_back(std::move(c.equilibria[k]));
  c.equilibria = std::move(sorted);
  // Mirror images compare by the midsurface (X-joints and plate-pair midpoints): the reflection
  // swaps the top and bottom layers, which the midsurface does not see.
  std::vector<std::vector<Vec3>> mid;
  for (const auto& e : c.equilibria) mid.push_back(midsurface_mm(d, scene.model, e.state));
  int shapes_distinct = 0;
  for (std::size_t k = 0; k < c.equilibria.size(); ++k) {
    FoundEquilibrium& e = c.equilibria[k];
    std::vector<Vec3> mirrored = mid[k];
    for (Vec3& p : mirrored) p.z() = -p.z();
    for (std::size_t i = 0; i < k && e.mirror_of < 0; ++i)
      if (shape_distance(mirrored, mid[i], diagonal) < o.mirror_tolerance) e.mirror_of = static_cast<int>(i);
    if (!e.stable) continue;
    if (c.target < 0) c.target = static_cast<int>(k);
    if (e.mirror_of < 0) ++shapes_distinct;
  }
  c.multistable = shapes_distinct >= 2;
  return c;
}

DeploymentPlan plan_deployment(const core::Design& d, const DeploymentOptions& scene,
                               const ModelState& target, const PlanOptions& o) {
  o.validate();
  DeploymentPlan plan;
  plan.same_tolerance = o.same_tolerance;
  const double diagonal = TargetSurface(d.target).bbox_diagonal();
  Model placed(d, scene.model);
  placed.set_state(target);
  const InitialBow bow = bow_towards(placed);
  place_on_target(placed, scene);
  plan.target_deviation = measure_deviation(placed, TargetSurface(d.target));
  const std::vector<Vec3> goal = joint_positions_mm(placed);
  std::vector<Vec3> rest_joints;
  for (const auto& j : d.joints) rest_joints.push_back(j.position);

  double best = std::numeric_limits<double>::infinity();
  int best_index = -1;
  std::vector<DeploymentProcedure> procedures;
  std::vector<std::vector<PlannedSupport>> tried_supports;
  auto attempt = [&](DeploymentProcedure p, std::vector<PlannedSupport> supports) {
    spdlog::info("plan: trying {}", p.name);
    if (supports.empty()) p.bow = bow;  // posts, where there are any, decide the side
    ProcedureOutcome r = simulate_procedure(d, scene, p);
    const double dist = r.converged ? shape_distance(joints_at(d, scene.model, r.state), goal, diagonal)
                                    : std::numeric_limits<double>::infinity();
    spdlog::info("plan: {}: {}, {:.3g} % of the diagonal (RMS of the joints) from the target equilibrium",
                 p.name, r.reason, 100 * dist);
    plan.tried.push_back(r);
    plan.tried_distance.push_back(dist);
    procedures.push_back(p);
    tried_supports.push_back(supports);
    if (dist < best) {
      best = dist;
      best_index = static_cast<int>(plan.tried.size()) - 1;
    }
    return dist < o.same_tolerance;
  };
  bool reached = false;
  for (const DeploymentProcedure& p : standard_procedures(d, scene, o.stages)) {
    if (p.steps.front().guided) continue;  // not a workshop procedure
    if (!o.try_orders && !procedures.empty()) break;
    if ((reached = attempt(p, {}))) break;
  }
  if (!reached) {
    const std::vector<Vec3> wrong = joints_at(d, scene.model, plan.tried[best_index].state);
    double floor = std::numeric_limits<double>::infinity();
    for (const Vec3& p : goal) floor = std::min(floor, p.z());
    for (int count : o.support_counts) {
      std::vector<PlannedSupport> supports;
      for (int j : choose_support_joints(wrong, goal, count))
        supports.push_back({j, goal[j], goal[j].z() - floor});
      if ((reached = attempt(supported_procedure(d, scene, supports, rest_joints, goal), supports))) break;
    }
  }
  plan.tried_lowest_eigenvalue.assign(plan.tried.size(), std::numeric_limits<double>::quiet_NaN());
  if (!reached) {
    const int k = closest_stable_attempt(d, scene, plan);
    best_index = k >= 0 ? k : 0;  // none converged: the first attempt, reported as such
  }
  plan.reaches_target = reached;
  plan.supports = tried_supports[best_index];
  best = plan.tried_distance[best_index];
  plan.procedure = procedures[best_index];
  plan.outcome = plan.tried[best_index];
  plan.distance_to_target = best;
  return plan;
}

}  // namespace umbrella::simulate
