// Scenes (issue 9): a scene file says what a deployment models. Parse errors name the field; a
// disabled term is absent from the assembled problem (term list, DoF count); switching off a
// term that is inactive anyway changes nothing; partial actuation leaves the unactuated umbrellas
// less deployed; per-umbrella target separations are honoured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "small_designs.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/physical_checks.hpp"
#include "umbrella/simulate/scene.hpp"

namespace umbrella::simulate {
namespace {
using nlohmann::json;
using test_designs::Layout;

json scene(json fields) {
  json j = {{"format", "umbrella-fab/scene"}, {"version", 1}};
  for (auto it = fields.begin(); it != fields.end(); ++it) j[it.key()] = it.value();
  return j;
}

std::string parse_error(const json& j) {
  try {
    scene_from_json(j);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SceneParse, ErrorsNameTheField) {
  const std::vector<std::pair<json, std::string>> cases = {
      {json::object(), "scene.format"},
      {json{{"format", "umbrella-fab/design"}, {"version", 1}}, "scene.format"},
      {json{{"format", "umbrella-fab/scene"}}, "missing key \"version\""},
      {scene({{"version", 2}}), "scene.version: version 2 is not supported"},
      {scene({{"gravty", true}}), "scene.gravty: unknown key"},
      {scene({{"actuated", json::array()}}), "scene.actuated: the list is empty"},
      {scene({{"actuated", "some"}}), "scene.actuated: expected \"all\""},
      {scene({{"actuated", {0, 2, 0}}}), "scene.actuated[2]: umbrella 0 is listed twice"},
      {scene({{"actuated", {-1}}}), "scene.actuated[0]: must lie in [0, "},
      {scene({{"actuated", {1.5}}}), "scene.actuated[0]: expected an integer"},
      {scene({{"attraction", -0.1}}), "scene.attraction: must lie in [0, "},
      {scene({{"attraction", {{"weight", 0.1}, {"share", 1}}}}), "scene.attraction.share: unknown key"},
      {scene({{"attraction", {{"rest_share", 2}}}}), "scene.attraction.rest_share: must lie in [0, 1]"},
      {scene({{"pin", "middle"}}), "scene.pin: expected \"none\", \"central\""},
      {scene({{"pin", {3, 3}}}), "scene.pin[1]: joint 3 is listed twice"},
      {scene({{"pin", {"central", "central"}}}), "scene.pin[1]"},
      {scene({{"gravity", "on"}}), "scene.gravity: expected an object"},
      {scene({{"gravity", {{"density", -1}}}}), "scene.gravity.density: must lie in [0, 23000]"},
      {scene({{"gravity", {{"direction", {0, 0, 0}}}}}), "scene.gravity.direction: must not be the zero"},
      {scene({{"gravity", {{"direction", {0, 1}}}}}), "scene.gravity.direction: expected 3 numbers"},
      {scene({{"gravity", {{"acceleration", 0}}}}), "scene.gravity.acceleration: must lie in (0, 1000]"},
      {scene({{"gravity", {{"enabled", 1}}}}), "scene.gravity.enabled: expected true or false"},
      {scene({{"barrier", "yes"}}), "scene.barrier: expected true or false"},
      {scene({{"separation", 0.5}}), "scene.separation: must lie in [1, 100], got 0.5"},
      {scene({{"separation", {{"factor", "auto"}}}}), "scene.separation.factor: expected a number"},
      {scene({{"separation", {{"per_umbrella", {{{"umbrella", 1}}}}}}}),
       "scene.separation.per_umbrella[0]: missing key \"factor\""},
      {scene({{"separation", {{"per_umbrella", {{{"umbrella", 1}, {"factor", 200}}}}}}}),
       "scene.separation.per_umbrella[0].factor: must lie in [1, 100]"},
      {scene({{"separation",
               {{"per_umbrella", {{{"umbrella", 1}, {"factor", 3}}, {{"umbrella", 1}, {"factor", 4}}}}}}}),
       "scene.separation.per_umbrella[1].umbrella: umbrella 1 is listed twice"},
      {scene({{"solver", {{"tol", 1e-6}}}}), "scene.solver.tol: unknown key"},
      {scene({{"solver", {{"tolerance", 0}}}}), "scene.solver.tolerance: must lie in (0, 1]"},
      {scene({{"solver", {{"max_iterations", 0}}}}), "scene.solver.max_iterations: must lie in [1, 100000]"},
      {scene({{"solver", {{"max_iterations", 2.5}}}}), "scene.solver.max_iterations: expected an integer"},
      {scene({{"solver", {{"energy_limit", 1}}}}), "scene.solver.energy_limit: must lie in (1, "},
      {scene({{"solver", {{"mode", "fast"}}}}), "scene.solver.mode: expected \"direct\" or \"staged\""},
      {scene({{"solver", {{"steps", 0}}}}), "scene.solver.steps: must lie in [1, 1000]"},
      {scene({{"solver", {{"weights", json::array()}}}}), "scene.solver.weights: expected a non-empty list"},
      {scene({{"solver", {{"weights", {1e-3, 0}}}}}), "scene.solver.weights[1]: must lie in (0, "},
      {scene({{"solver", {{"subdivisions", 3}}}}), "scene.solver.subdivisions: must lie in [5, 200]"},
      {scene({{"solver", {{"hessian_metric", "diagonal"}}}}),
       "scene.solver.hessian_metric: expected \"full\" or \"lumped\", got \"diagonal\""},
      {scene({{"solver", {{"preset", "quick"}}}}),
       "scene.solver.preset: expected \"authors\" or \"fast\", got \"quick\""},
      {scene({{"solver", {{"round_tolerance", -1e-3}}}}),
       "scene.solver.round_tolerance: must lie in [0, 0.5]"},
      {scene({{"solver", {{"nonmonotone_window", 0}}}}),
       "scene.solver.nonmonotone_window: must lie in [1, 100]"},
      {scene({{"name", 5}}), "scene.name: expected a string"},
  };
  for (const auto& [j, expected] : cases) {
    const std::string msg = parse_error(j);
    EXPECT_NE(msg.find(expected), std::string::npos) << j.dump() << "\n  -> " << msg;
  }
}

TEST(SceneParse, FilesNameThemselvesInMessages) {
  const std::string dir = testing::TempDir();
  std::ofstream(dir + "/bad_scene.json") << "{\"format\": \"umbrella-fab/scene\", \"version\": 1,";
  try {
    read_scene(dir + "/bad_scene.json");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("bad_scene.json: not valid JSON"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/typo_scene.json") << scene({{"solver", {{"mode", "fast"}}}}).dump();
  try {
    read_scene(dir + "/typo_scene.json");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("typo_scene.json: scene.solver.mode"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_scene(dir + "/no_such_scene.json"), IoError);
}

TEST(SceneParse, EveryFieldReachesTheOptionsAndRoundTrips) {
  const json j =
      scene({{"name", "everything"},
             {"description", "all fields"},
             {"actuated", {0, 2}},
             {"attraction", {{"weight", 0.05}, {"rest_share", 0.9}}},
             {"pin", {"central", 4, 7}},
             {"gravity", {{"density", 1010}, {"direction", {0, 0, -2}}, {"acceleration", 9.0}}},
             {"barrier", false},
             {"separation", {{"factor", 6}, {"per_umbrella", {{{"umbrella", 2}, {"factor", 7.5}}}}}},
             {"solver",
              {{"tolerance", 1e-6},
               {"max_iterations", 50},
               {"energy_limit", 3},
               {"mode", "staged"},
               {"steps", 4},
               {"weights", {0.5, 1}},
               {"subdivisions", 6},
               {"final_check", false},
               {"hessian_metric", "lumped"},
               {"round_tolerance", 2e-3},
               {"nonmonotone_window", 7}}}});
  const Scene s = scene_from_json(j);
  const DeploymentOptions& o = s.options;
  EXPECT_EQ(s.name, "everything");
  EXPECT_EQ(o.actuated, (std::vector<int>{0, 2}));
  EXPECT_DOUBLE_EQ(o.attraction, 0.05);
  EXPECT_DOUBLE_EQ(o.attraction_rest_share, 0.9);
  EXPECT_TRUE(o.pin);
  EXPECT_EQ(o.pinned_joints, (std::vector<int>{4, 7}));
  EXPECT_TRUE(o.gravity);
  ASSERT_TRUE(o.gravity_density.has_value());
  EXPECT_DOUBLE_EQ(*o.gravity_density, 1010);
  EXPECT_TRUE(o.gravity_direction.isApprox(-Vec3::UnitZ()));
  EXPECT_DOUBLE_EQ(o.gravity_acceleration, 9.0);
  EXPECT_FALSE(o.barrier);
  EXPECT_DOUBLE_EQ(o.spacing_factor, 6);
  ASSERT_EQ(o.umbrella_spacing_factors.size(), 1u);
  EXPECT_EQ(o.umbrella_spacing_factors[0], (std::pair<int, double>{2, 7.5}));
  EXPECT_DOUBLE_EQ(o.newton.gradient_tolerance, 1e-6);
  EXPECT_EQ(o.newton.max_iterations, 50);
  EXPECT_DOUBLE_EQ(o.newton.energy_increase_limit, 3);
  EXPECT_EQ(o.mode, DeploymentMode::Staged);
  EXPECT_EQ(o.staged_steps, 4);
  EXPECT_EQ(o.weights, (std::vector<double>{0.5, 1}));
  EXPECT_EQ(o.model.edges_per_segment, 6);
  EXPECT_FALSE(o.final_check);
  EXPECT_EQ(o.newton.metric, HessianMetric::Lumped);
  EXPECT_DOUBLE_EQ(o.round_tolerance, 2e-3);
  EXPECT_EQ(o.newton.nonmonotone_window, 7);
  EXPECT_EQ(DeploymentOptions{}.newton.metric, HessianMetric::Full);  // paper §4: the full mass matrix
  // Writing and reading again gives the same document.
  EXPECT_EQ(scene_to_json(scene_from_json(scene_to_json(s))), scene_to_json(s));
}

// "preset": "fast" is use_fast_continuation; keys of the same block refine it; "authors" is the
// defaults (the authors' settings).
TEST(SceneParse, SolverPresets) {
  DeploymentOptions fast;
  use_fast_continuation(fast);
  const DeploymentOptions a = scene_from_json(scene({{"solver", {{"preset", "fast"}}}})).options;
  EXPECT_DOUBLE_EQ(a.round_tolerance, fast.round_tolerance);
  EXPECT_EQ(a.newton.nonmonotone_window, fast.newton.nonmonotone_window);
  const DeploymentOptions b =
      scene_from_json(scene({{"solver", {{"nonmonotone_window", 3}, {"preset", "fast"}}}})).options;
  EXPECT_EQ(b.newton.nonmonotone_window, 3);
  EXPECT_DOUBLE_EQ(b.round_tolerance, fast.round_tolerance);
  const DeploymentOptions c = scene_from_json(scene({{"solver", {{"preset", "authors"}}}})).options;
  EXPECT_DOUBLE_EQ(c.round_tolerance, 0);
  EXPECT_EQ(c.newton.nonmonotone_window, 1);
}

TEST(SceneParse, FieldsLeftOutKeepTheBaseOptions) {
  DeploymentOptions base;
  base.newton.gradient_tolerance = 1e-5;
  base.gravity = true;
  const Scene s = scene_from_json(scene({{"barrier", false}, {"gravity", false}, {"actuated", "all"}}), base);
  EXPECT_DOUBLE_EQ(s.options.newton.gradient_tolerance, 1e-5);
  EXPECT_FALSE(s.options.barrier);
  EXPECT_FALSE(s.options.gravity);
  EXPECT_TRUE(s.options.actuated.empty());
}

TEST(SceneParse, ShippedSamplesParse) {
  for (const char* name : {"dome-partial-actuation.json", "dome-gravity.json", "quick-preview.json"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(read_scene(std::string(UMBRELLA_SOURCE_DIR) + "/samples/scenes/" + name));
  }
}

// ---- what gets assembled ----------------------------------------------------------------------
const core::Design& two() {
  static const core::Design d = test_designs::cap_design(Layout::Two);
  return d;
}

DeploymentOptions fast(DeploymentOptions o = {}) {
  o.model.edges_per_segment = 5;
  return o;
}

DeploymentReport assemble_only(const core::Design& d, DeploymentOptions o) {
  o.newton.max_iterations = 1;  // the problem is built and reported; the solve is cut short
  o.final_check = false;
  Model m(d, o.model);
  return deploy(m, o);
}

TEST(SceneProblem, DisabledTermsAreAbsentAndDofsAreCounted) {
  ASSERT_EQ(two().umbrellas.size(), 2u);
  Model m(two(), fast().model);
  int hinges = 0;
  for (const auto& j : m.joints()) hinges += j.hinge;
  const int rigid = static_cast<int>(m.joints().size()) - hinges;
  const int n = m.num_dofs();
  const int segments = static_cast<int>(two().segments.size());

  {  // Defaults: rods, actuators, barrier, attraction; only the rigid joints' angles are fixed.
    const DeploymentReport r = assemble_only(two(), fast());
    EXPECT_EQ(r.terms,
              (std::vector<std::string>{"rod_elastic", "actuators", "angle_barrier", "target_attraction"}));
    EXPECT_EQ(r.term_counts[0], segments);
    EXPECT_EQ(r.term_counts[1], 2);
    EXPECT_EQ(r.term_counts[2], hinges);
    EXPECT_EQ(r.dofs, n);
    EXPECT_EQ(r.free_dofs, n - rigid);
    EXPECT_TRUE(r.pinned_joints.empty());
  }
  {  // No barrier, no attraction: the central joint is pinned (6 DoFs) instead of attracted.
    const Scene s = scene_from_json(scene({{"barrier", false}, {"attraction", 0}}), fast());
    const DeploymentReport r = assemble_only(two(), s.options);
    EXPECT_EQ(r.terms, (std::vector<std::string>{"rod_elastic", "actuators"}));
    EXPECT_EQ(r.dofs, n);
    EXPECT_EQ(r.free_dofs, n - rigid - 6);
    EXPECT_EQ(r.pinned_joints.size(), 1u);
  }
  {  // One actuator, gravity on, two joints pinned.
    const Scene s = scene_from_json(
        scene({{"actuated", {1}}, {"gravity", {{"density", 0}}}, {"pin", {two().umbrellas[0].top_joint, 3}}}),
        fast());
    const DeploymentReport r = assemble_only(two(), s.options);
    EXPECT_EQ(r.terms, (std::vector<std::string>{"rod_elastic", "actuators", "angle_barrier",
                                                 "target_attraction", "gravity"}));
    EXPECT_EQ(r.term_counts[1], 1);
    EXPECT_EQ(r.term_counts[4], segments);
    EXPECT_EQ(r.free_dofs, n - rigid - 12);
    EXPECT_EQ(r.pinned_joints, (std::vector<int>{two().umbrellas[0].top_joint, 3}));
  }
  // Indices are checked against the design when the problem is built.
  EXPECT_THROW(assemble_only(two(), scene_from_json(scene({{"actuated", {2}}}), fast()).options),
               InvalidInput);
  EXPECT_THROW(assemble_only(two(), scene_from_json(scene({{"pin", {100000}}}), fast()).options),
               InvalidInput);
  EXPECT_THROW(assemble_only(
                   two(), scene_from_json(
                              scene({{"actuated", {0}},
                                     {"separation", {{"per_umbrella", {{{"umbrella", 1}, {"factor", 4}}}}}}}),
                              fast())
                              .options),
               InvalidInput);
}

// ---- switching off what is inactive anyway changes nothing -----------------------------------
struct Outcome {
  Model model;
  DeploymentReport report;
  std::vector<Vec3> joints;
};
Outcome run(const core::Design& d, const DeploymentOptions& o) {
  Model m(d, o.model);
  const DeploymentReport r = deploy(m, o);
  return Outcome{m, r, joint_positions_mm(m)};
}
const Outcome& reference_two() {
  static const Outcome r = run(two(), fast());
  return r;
}
double max_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}
double energy_of(const DeploymentReport& r, const std::string& term) {
  for (const auto& [name, e] : r.energies)
    if (name == term) return e;
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(SceneProblem, SwitchingOffAnInactiveBarrierChangesNothing) {
  // From the deployed state, move every umbrella's target separation from 5 t to 6 t and solve
  // again. The hinges stay far from their bounds, so the barrier is exactly zero on every iterate:
  // with or without it, Newton takes the same steps to the same equilibrium.
  const Outcome& deployed = reference_two();
  ASSERT_TRUE(deployed.report.converged) << deployed.report.reason;
  const Model& start = deployed.model;
  auto resolve = [&](bool barrier, NewtonReport* rep) {
    Model m = start;
    Problem p(m);
    p.add(std::make_unique<RodElasticTerm>(m));
    ActuatorSettings a;
    for (int u = 0; u < 2; ++u) a.umbrellas.push_back(u);
    a.weights.assign(2, 1.0);
    a.target_spacing.assign(2, 6 * two().params.thickness / m.length_scale());
    p.add(std::make_unique<ActuatorTerm>(a));
    if (barrier) p.add(std::make_unique<AngleBarrierTerm>(m));
    p.fix_rigid_angles();
    p.pin_joint(central_joint(m));
    *rep = solve_equilibrium(p, NewtonOptions{});
    if (barrier) {
      EXPECT_EQ(p.find<AngleBarrierTerm>()->evaluate(m, nullptr, nullptr), 0.0);
    }
    double closest = 1e9;  // distance of the nearest hinge angle to one of its bounds, rad
    for (std::size_t j = 0; j < m.joints().size(); ++j)
      if (m.joints()[j].hinge) {
        const auto& b = two().joints[j].bounds;
        const double al = m.joint_angle(static_cast<int>(j));
        closest = std::min({closest, al - b.lo, b.hi - al});
      }
    EXPECT_GT(closest, 0.02) << "a hinge entered the barrier's activation zone";
    return joint_positions_mm(m);
  };
  NewtonReport with, without;
  const auto a = resolve(true, &with), b = resolve(false, &without);
  ASSERT_TRUE(with.converged) << with.reason;
  ASSERT_TRUE(without.converged) << without.reason;
  EXPECT_GT(with.iterations, 2);
  EXPECT_EQ(with.iterations, without.iterations);
  EXPECT_LT(max_difference(a, b), 1e-9 * deployed.report.deviation.bbox_diagonal_mm);
}

TEST(SceneProblem, TheBarrierIsActiveWhenDeployingFromRest) {
  // Why the barrier is on by default: the hinges start 1e-3 rad from their lower bound (the
  // symmetry break), and without the barrier the first Newton steps push them through it; the
  // structure then deploys with hinges outside their bounds.
  const Outcome without = run(two(), scene_from_json(scene({{"barrier", false}}), fast()).options);
  EXPECT_EQ(std::count(without.report.terms.begin(), without.report.terms.end(), "angle_barrier"), 0);
  // The hinges end in other angles (the joint positions alone may not tell: a hinge swung through
  // its bound can come back near the same point).
  double angle_difference = 0;
  for (std::size_t j = 0; j < without.model.joints().size(); ++j)
    if (without.model.joints()[j].hinge)
      angle_difference =
          std::max(angle_difference, std::abs(without.model.joint_angle(static_cast<int>(j)) -
                                              reference_two().model.joint_angle(static_cast<int>(j))));
  EXPECT_GT(angle_difference, 0.5);  // rad
  // Without it the hinges swing far outside [lo, hi] (here by radians).
  EXPECT_GT(check_physical(without.model, without.report, 1e-8).max_bound_violation, 1.0);
  EXPECT_LT(check_physical(reference_two().model, reference_two().report, 1e-8).max_bound_violation, 0.1);
}

TEST(SceneProblem, GravityWithZeroDensityChangesNothing) {
  const Outcome& without = reference_two();
  const Outcome with = run(two(), scene_from_json(scene({{"gravity", {{"density", 0}}}}), fast()).options);
  ASSERT_TRUE(with.report.converged) << with.report.reason;
  EXPECT_EQ(energy_of(with.report, "gravity"), 0.0);
  EXPECT_EQ(with.report.newton_iterations, without.report.newton_iterations);
  EXPECT_LT(max_difference(with.joints, without.joints), 1e-6 * with.report.deviation.bbox_diagonal_mm);
}

TEST(SceneProblem, GravityWithDensityPullsTheStructureDown) {
  // Pinned at the central joint and without attraction, the only thing that moves the structure
  // relative to the pin is its weight (PA12, 1010 kg/m³).
  const Scene pinned = scene_from_json(scene({{"attraction", 0}, {"barrier", false}}), fast());
  const Scene heavy = scene_from_json(
      scene({{"attraction", 0},
             {"barrier", false},
             {"gravity", {{"density", 1010}, {"acceleration", 9.81}, {"direction", {0, 0, -1}}}}}),
      fast());
  const Outcome a = run(two(), pinned.options), b = run(two(), heavy.options);
  ASSERT_TRUE(a.report.converged) << a.report.reason;
  ASSERT_TRUE(b.report.converged) << b.report.reason;
  EXPECT_TRUE(std::isfinite(energy_of(b.report, "gravity")));
  EXPECT_NE(energy_of(b.report, "gravity"), 0.0);
  double za = 0, zb = 0;
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    za += a.joints[i].z();
    zb += b.joints[i].z();
  }
  EXPECT_LT(zb, za - 1e-3 * static_cast<double>(a.joints.size()))
      << "the mean joint height must drop under gravity: " << (za - zb) / static_cast<double>(a.joints.size())
      << " mm";
}

// ---- partial actuation and per-umbrella separations -------------------------------------------
const core::Design& four() {
  static const core::Design d = test_designs::cap_design(Layout::Four);
  return d;
}

TEST(SceneProblem, UnactuatedUmbrellasOpenLess) {
  // Four umbrellas, pure mechanics (no attraction, central joint pinned): actuating only the
  // central umbrella opens its three neighbours through the shared scissor beams, but less: their
  // plates stay further apart than the target separation s. (Actuating one outer umbrella instead
  // drives the centre past s, to about 0.7 s: nothing models the spacers that stop real plates.)
  const core::Design& d = four();
  ASSERT_EQ(d.umbrellas.size(), 4u);
  int centre = 0;
  for (int u = 0; u < 4; ++u)
    if (d.umbrellas[u].plate_target->head<2>().norm() < d.umbrellas[centre].plate_target->head<2>().norm())
      centre = u;
  const Scene all = scene_from_json(scene({{"attraction", 0}}), fast());
  const Scene partial = scene_from_json(scene({{"attraction", 0}, {"actuated", {centre}}}), fast());
  Model mf(d, all.options.model), mp(d, partial.options.model);
  const DeploymentReport rf = deploy(mf, all.options), rp = deploy(mp, partial.options);
  ASSERT_TRUE(rf.converged) << rf.reason;
  ASSERT_TRUE(rp.converged) << rp.reason;
  EXPECT_EQ(rp.term_counts[1], 1);
  const double t = d.params.thickness, s = d.params.target_spacing_factor * t;
  const double rest = d.umbrellas[centre].top_height + d.umbrellas[centre].bottom_height;
  for (int u = 0; u < 4; ++u) {
    const double full = test_designs::plate_separation_mm(mf, u),
                 part = test_designs::plate_separation_mm(mp, u);
    EXPECT_NEAR(full, s, 0.1 * t) << "umbrella " << u;
    if (u == centre) {
      EXPECT_NEAR(part, s, 0.1 * t);
    } else {
      EXPECT_GT(part, s + t) << "umbrella " << u << " (passive) is as open as an actuated one";
      EXPECT_LT(part, 0.5 * rest) << "umbrella " << u << " (passive) did not open at all";
    }
  }
}

TEST(SceneProblem, PerUmbrellaSeparationIsHonoured) {
  const core::Design& d = two();
  const double t = d.params.thickness;
  const Scene s = scene_from_json(
      scene({{"separation", {{"factor", 5}, {"per_umbrella", {{{"umbrella", 1}, {"factor", 8}}}}}}}), fast());
  Model m(d, s.options.model);
  const DeploymentReport r = deploy(m, s.options);
  ASSERT_TRUE(r.converged) << r.reason;
  EXPECT_NEAR(test_designs::plate_separation_mm(m, 0), 5 * t, 0.5 * t);
  EXPECT_NEAR(test_designs::plate_separation_mm(m, 1), 8 * t, 0.5 * t);
}

}  // namespace
}  // namespace umbrella::simulate

namespace umbrella::simulate {
namespace {
// Solves that share a NewtonWorkspace (one pattern and symbolic analysis, as a deployment's
// rounds do) give bit-identical iterates to solves with private workspaces, also when the
// workspace then serves another problem (its pattern is checked in full at a solve's start).
TEST(NewtonWorkspace, SharedSolvesMatchPrivateOnes) {
  const core::Design d = test_designs::cap_design(test_designs::Layout::Two);
  auto solve_rounds = [&](NewtonWorkspace* ws) {
    ModelOptions mo;
    mo.edges_per_segment = 5;
    Model m(d, mo);
    m.set_hinge_angles(1e-3);
    Problem p(m);
    p.add(std::make_unique<RodElasticTerm>(m));
    ActuatorSettings a;
    for (int u = 0; u < 2; ++u) a.umbrellas.push_back(u);
    a.weights.assign(2, 1e-2);
    a.target_spacing.assign(2, 5 * d.params.thickness / m.length_scale());
    p.add(std::make_unique<ActuatorTerm>(a));
    p.fix_rigid_angles();
    p.pin_joint(central_joint(m));
    std::vector<int> iterations;
    for (double w : {1e-2, 1e-1, 1.0}) {
      p.find<ActuatorTerm>()->settings().weights.assign(2, w);
      const NewtonReport r = solve_equilibrium(p, NewtonOptions{}, ws);
      EXPECT_TRUE(r.converged) << r.reason;
      iterations.push_back(r.iterations);
    }
    return std::pair{iterations, Eigen::VectorXd(m.x())};
  };
  NewtonWorkspace shared;
  const auto [it_shared, x_shared] = solve_rounds(&shared);
  const auto [it_private, x_private] = solve_rounds(nullptr);
  EXPECT_EQ(it_shared, it_private);
  EXPECT_EQ((x_shared - x_private).lpNorm<Eigen::Infinity>(), 0.0);
  // The same workspace serving a new problem (another model of the same design).
  const auto [it_again, x_again] = solve_rounds(&shared);
  EXPECT_EQ(it_again, it_private);
  EXPECT_EQ((x_again - x_private).lpNorm<Eigen::Infinity>(), 0.0);
}
}  // namespace
}  // namespace umbrella::simulate
