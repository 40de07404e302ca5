// The census and plan documents (see equilibria.hpp).
#include <algorithm>
#include <cmath>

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
  for (const auto& p : s.supports) supports.push_back({{"joint", p.joint}});
  return {{"label", s.label}, {"umbrellas", umbrellas}, {"supports", supports}, {"guided", s.guided}};
}

json outcome_to_json(const ProcedureOutcome& r) {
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
}  // namespace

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
    json j = outcome_to_json(r);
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
    json t = outcome_to_json(p.tried[k]);
    t["distance_to_target"] = number_or_null(p.tried_distance[k]);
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
