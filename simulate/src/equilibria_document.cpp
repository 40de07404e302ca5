// The census and plan documents (see equilibria.hpp).
#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::simulate {
namespace {
using nlohmann::json;

json number_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json step_to_json(const DeploymentStep& s) {
  json umbrellas = json::array();
  for (const auto& [u, f] : s.umbrellas) umbrellas.push_back({{"umbrella", u}, {"fraction", f}});
  json supports = json::array();
  // Where the simulation holds each joint: the flat assembly's frame (the plan's "supports"
  // give the same posts in the target's frame, for the builder).
  for (const auto& p : s.supports)
    supports.push_back(
        {{"joint", p.joint}, {"rest_frame_position_mm", {p.position.x(), p.position.y(), p.position.z()}}});
  return {{"label", s.label}, {"umbrellas", umbrellas}, {"supports", supports}, {"guided", s.guided}};
}

}  // namespace

json procedure_outcome_to_json(const ProcedureOutcome& r) {
  json steps = json::array();
  for (const auto& s : r.steps)
    steps.push_back({{"label", s.label},
                     {"converged", s.converged},
                     {"reason", s.reason},
                     {"newton_iterations", s.newton_iterations},
                     {"deviation", deviation_to_json(s.deviation)},
                     {"elastic_energy_nmm", s.elastic_energy_nmm}});
  return {{"name", r.procedure},
          {"converged", r.converged},
          {"reason", r.reason},
          {"newton_iterations", r.newton_iterations},
          {"wall_time_s", r.wall_time_s},
          {"deviation", deviation_to_json(r.deviation)},
          {"elastic_energy_nmm", r.elastic_energy_nmm},
          {"steps", steps}};
}

namespace {
template <class T>
T field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InvalidInput(str_cat("plan: ", where, ": missing \"", key, "\""));
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw InvalidInput(str_cat("plan: ", where, ".", key, ": wrong type"));
  }
}

Vec3 vec3_field(const json& j, const char* key, const std::string& where) {
  const auto v = field<std::vector<double>>(j, key, where);
  UMBRELLA_REQUIRE(v.size() == 3 && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]),
                   "plan: ", where, ".", key, ": expected three finite numbers");
  return {v[0], v[1], v[2]};
}

DeploymentStep step_from_json(const json& j, const std::string& where) {
  DeploymentStep s;
  s.label = field<std::string>(j, "label", where);
  s.guided = j.value("guided", false);
  for (const json& u : field<json>(j, "umbrellas", where)) {
    const int id = field<int>(u, "umbrella", where + ".umbrellas");
    const double f = field<double>(u, "fraction", where + ".umbrellas");
    UMBRELLA_REQUIRE(id >= 0, "plan: ", where, ": umbrella ", id, " is negative");
    UMBRELLA_REQUIRE(std::isfinite(f) && f > 0 && f <= 1, "plan: ", where, ": umbrella ", id, ": fraction ",
                     f, " is not in (0, 1]");
    s.umbrellas.emplace_back(id, f);
  }
  for (const json& p : field<json>(j, "supports", where)) {
    const int joint = field<int>(p, "joint", where + ".supports");
    UMBRELLA_REQUIRE(joint >= 0, "plan: ", where, ": support joint ", joint, " is negative");
    s.supports.push_back({joint, vec3_field(p, "rest_frame_position_mm", where + ".supports")});
  }
  return s;
}

}  // namespace

DeploymentProcedure procedure_from_plan_json(const json& plan) {
  UMBRELLA_REQUIRE(plan.is_object() && plan.value("format", "") == "umbrella-fab/plan",
                   "plan: not a plan document (expected \"format\": \"umbrella-fab/plan\")");
  DeploymentProcedure p;
  const json proc = field<json>(plan, "procedure", "document");
  p.name = field<std::string>(proc, "name", "procedure");
  p.description = proc.value("description", "");
  const json steps = field<json>(plan, "steps", "document");
  UMBRELLA_REQUIRE(steps.is_array() && !steps.empty(), "plan: steps: expected a non-empty array");
  for (std::size_t k = 0; k < steps.size(); ++k)
    p.steps.push_back(step_from_json(steps[k], str_cat("steps[", k, "]")));
  if (plan.contains("initial_bow")) {
    const json& b = plan["initial_bow"];
    p.bow.centre = vec3_field(b, "centre_mm", "initial_bow");
    p.bow.a_xx = field<double>(b, "a_xx_per_mm", "initial_bow");
    p.bow.a_xy = field<double>(b, "a_xy_per_mm", "initial_bow");
    p.bow.a_yy = field<double>(b, "a_yy_per_mm", "initial_bow");
    p.bow.amplitude_mm = field<double>(b, "amplitude_mm", "initial_bow");
    UMBRELLA_REQUIRE(std::isfinite(p.bow.a_xx) && std::isfinite(p.bow.a_xy) && std::isfinite(p.bow.a_yy) &&
                         std::isfinite(p.bow.amplitude_mm) && p.bow.amplitude_mm >= 0,
                     "plan: initial_bow: coefficients must be finite and the amplitude >= 0");
  }
  return p;
}

json census_to_json(const EquilibriumCensus& c) {
  json eq = json::array();
  for (const auto& e : c.equilibria)
    eq.push_back(
        {{"procedures", e.procedures},
         {"deviation", deviation_to_json(e.deviation)},
         {"elastic_energy_nmm", e.elastic_energy_nmm},
         {"lowest_eigenvalue", number_or_null(e.lowest_eigenvalue)},
         {"stable", e.stable},
         {"mirror_of", e.mirror_of >= 0 ? json(e.mirror_of) : json(nullptr)},
         {"distance_to_given", e.distance_to_given >= 0 ? json(e.distance_to_given) : json(nullptr)}});
  json procs = json::array();
  for (const auto& r : c.outcomes) {
    json j = procedure_outcome_to_json(r);
    j["equilibrium"] = nullptr;
    for (std::size_t k = 0; k < c.equilibria.size(); ++k)
      for (const auto& who : c.equilibria[k].procedures)
        if (who == r.procedure) j["equilibrium"] = k;
    procs.push_back(std::move(j));
  }
  return {
      {"multistable", c.multistable},
      {"stable_equilibria",
       std::count_if(c.equilibria.begin(), c.equilibria.end(), [](const auto& e) { return e.stable; })},
      {"target", c.target >= 0 ? json(c.target) : json(nullptr)},
      {"same_tolerance", c.same_tolerance},
      {"equilibria", eq},
      {"procedures", procs},
      {"note",
       "each procedure deploys the design from its flat rest state (no target attraction unless guided); "
       "states whose joints lie within same_tolerance of the diagonal (RMS, after rigid alignment) are one "
       "equilibrium; mirror_of: the mirror image of an earlier one (the flat structure buckled to the other "
       "side; "
       "not counted as another shape for multistable); deviations after the best rigid fit of each shape "
       "(correspondences, then closest points); target: the stable one closest to the target surface; the "
       "unguided procedures start from the rest state bowed slightly the given state's way; eigenvalues in "
       "model units"}};
}

json plan_to_json(const DeploymentPlan& p) {
  json steps = json::array();
  for (std::size_t k = 0; k < p.procedure.steps.size(); ++k) {
    json s = step_to_json(p.procedure.steps[k]);
    s["number"] = k + 1;
    if (k < p.outcome.steps.size()) {
      const StepOutcome& o = p.outcome.steps[k];
      s["converged"] = o.converged;
      s["newton_iterations"] = o.newton_iterations;
      s["deviation"] = deviation_to_json(o.deviation);
      s["elastic_energy_nmm"] = o.elastic_energy_nmm;
    }
    steps.push_back(std::move(s));
  }
  json supports = json::array();
  for (const auto& s : p.supports)
    supports.push_back({{"joint", s.joint},
                        {"position_mm", {s.position_mm.x(), s.position_mm.y(), s.position_mm.z()}},
                        {"post_height_mm", s.post_height_mm}});
  json tried = json::array();
  for (std::size_t k = 0; k < p.tried.size(); ++k) {
    json t = procedure_outcome_to_json(p.tried[k]);
    t["distance_to_target"] = number_or_null(p.tried_distance[k]);
    if (k < p.tried_lowest_eigenvalue.size() && std::isfinite(p.tried_lowest_eigenvalue[k])) {
      t["lowest_eigenvalue"] = p.tried_lowest_eigenvalue[k];
      t["stable"] = p.tried_lowest_eigenvalue[k] > 0;
    }
    tried.push_back(std::move(t));
  }
  return {
      {"format", "umbrella-fab/plan"},
      {"version", 1},
      {"units", "mm"},
      {"reaches_target", p.reaches_target},
      {"procedure", {{"name", p.procedure.name}, {"description", p.procedure.description}}},
      {"initial_bow",
       {{"amplitude_mm", p.procedure.bow.amplitude_mm},
        {"centre_mm", {p.procedure.bow.centre.x(), p.procedure.bow.centre.y(), p.procedure.bow.centre.z()}},
        {"a_xx_per_mm", p.procedure.bow.a_xx},
        {"a_xy_per_mm", p.procedure.bow.a_xy},
        {"a_yy_per_mm", p.procedure.bow.a_yy},
        {"note",
         "before the first step the flat assembly is bowed by hand the target's way, z += a_xx x^2 + "
         "a_xy x y + a_yy y^2 about the centre (rest-state coordinates), at most amplitude_mm at a joint: "
         "pulled flat, the structure would otherwise buckle to its mirror image as readily"}}},
      {"steps", steps},
      {"supports", supports},
      {"final",
       {{"deviation", deviation_to_json(p.outcome.deviation)},
        {"elastic_energy_nmm", p.outcome.elastic_energy_nmm},
        {"distance_to_target", number_or_null(p.distance_to_target)}}},
      {"target", {{"deviation", deviation_to_json(p.target_deviation)}}},
      {"same_tolerance", p.same_tolerance},
      {"tried", tried},
      {"note",
       "simulated from the flat rest state, step by step, with no target attraction; the final state is "
       "the structure's own equilibrium with every spacer in and every support removed. distance_to_target: "
       "RMS distance of the joints to the target equilibrium after rigid alignment, as a fraction of the "
       "target's bounding-box diagonal; deviation fractions likewise"}};
}

}  // namespace umbrella::simulate
