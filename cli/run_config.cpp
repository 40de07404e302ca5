// The settings of `run`: defaults, the --config merge, and the options they give (run_config.hpp).
#include "run_config.hpp"

#include <cmath>

#include "run.hpp"
#include "shared.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

nlohmann::json default_config() {
  return {{"format", "umbrella-fab/run-config"},
          {"version", 1},
          {"design",
           {{"units", "mm"},
            {"cells", 6},
            {"cell_size_mm", 0.0},
            {"rotation_deg", 0.0},
            {"anchor", "vertex"},
            {"clip", "corners"},
            {"boundary_arms", "drop"},
            {"flatten", "bff"},
            {"scale_policy", "fit-min-height"},
            {"plate_edge_mm", 30.0},
            {"thickness_mm", 3.0},
            {"width_mm", 5.0},
            {"spacing_factor", 5.0},
            {"min_height_mm", 32.0}}},
          // Tolerance 1e-6: on the measured front (docs/study) for the dome, the saddle and a
          // 348-umbrella hemisphere: the same joints as 1e-8; 1e-5 was enough on the small designs
          // but left joints 3e-3 of the diagonal off on the large one (a soft mode's small force).
          {"deploy",
           {{"subdivisions", 10}, {"tolerance", 1e-6}, {"max_iterations", 300}, {"continuation", "authors"}}},
          // The preview is information: its own Newton budget (0: deploy.max_iterations); when it
          // runs out the preview is reported as not converged and the optimisation deploys the
          // design itself.
          {"preview", {{"max_iterations", 0}}},
          {"optimize",
           {{"max_iterations", 100},
            // The force term needs about 30 L-BFGS iterations to clear the dome's tensile plates
            // (15 left 12 of 74 in tension), 50 to bring its deviation below 1.3 %.
            {"quick_max_iterations", 50},
            {"algorithm", "lbfgs"},
            {"single_height", false},
            // The plate-force term is on: a plate pair in tension cannot be held by the passive
            // spacers that are built (paper §5.2.3); "fit,energy" turns it off for studies.
            {"objective", "fit,energy,force"},
            {"fit_weight", 1e6},
            {"energy_weight", 1.0},
            {"force_weight", 1e10},
            // Attraction continuation (optimize --attraction-schedule): one more optimisation stage
            // per weight, each from the previous stage's best heights; empty: one stage at 0.1.
            {"attraction_schedule", json::array()},
            // A last stage for the maximum deviation (optimize --fit-power): the fit's distances to
            // the power fit_power (4..32; 2: no such stage) with weight fit_power_weight. The stages
            // before it stop once their best max deviation is flat over lead_in_window iterations,
            // it over fit_power_window (optimize --lead-in-window, --fit-power-window).
            {"fit_power", 2.0},
            {"fit_power_weight", 1e8},
            {"lead_in_window", 5},
            {"fit_power_window", 6},
            // Multi-fidelity (optimize --coarse-tolerance): the least-squares stages' equilibria to
            // this |g| only (0: off), then the fit-power stage, or polish_iterations, at the full
            // tolerance.
            {"coarse_tolerance", 0.0},
            {"polish_iterations", 3},
            // Multi-fidelity on a cheaper rod model (optimize --lead-in-subdivisions): the
            // least-squares stages on this many edges per segment, the last stage on the full
            // model; 0: off.
            {"lead_in_subdivisions", 0},
            // The optimisation's equilibrium re-solves (optimize --equilibrium-iterations,
            // --max-height-step, --fixed-height-step): Newton iterations per re-solve (a trial
            // that needs more is rejected), the limit on a trial's height step as a fraction of
            // min_height (0: none), and whether a failed re-solve shrinks that limit.
            {"equilibrium_iterations", 400},
            {"max_height_step", 0.25},
            {"adapt_height_step", true},
            // Optimise the state reached from rest (optimize --reachable, issue 18): rounds of
            // reachable_every iterations (reachable_algorithm), each followed by a plan from rest
            // with insertion orders and reachable_supports posts (empty: none); the optimiser goes
            // on from the state reached when it is another equilibrium. Off by default: each round
            // costs a plan (one to four deployments from rest).
            {"reachable", false},
            {"reachable_every", 20},
            {"reachable_rounds", 10},
            {"reachable_algorithm", "newton-cg"},
            {"reachable_min_stiffness", 0.1},
            {"reachable_supports", json::array()}}},
          // The deployment plan (umbrella-fab plan) from the optimiser's released equilibrium: the
          // procedure that brings the flat assembly to it; supports: the numbers of temporary posts
          // to try when no insertion order does (empty: none).
          {"plan",
           {{"same_tolerance", 2e-3},
            {"stages", 4},
            {"orders", true},
            {"supports", json::array({3, 6, 12, 24})}}},
          // equilibria: the census of the validated design's equilibria from rest (analyze --equilibria):
          // which shapes a builder may end in, by which procedure.
          {"analysis",
           {{"modes", 10},
            {"path_intervals", 16},
            {"quick_modes", 6},
            {"quick_path_intervals", 8},
            {"equilibria", true}}},
          {"fabrication",
           {{"process", "sls-pa12"},
            {"sheet", "1000x600"},
            {"rotations", "0,90,180,270"},
            {"bed", ""},
            {"copies", 1}}}};
}

nlohmann::json merge_config(const json& base, const json& user, const std::string& where) {
  UMBRELLA_REQUIRE(user.is_object(), where, ": expected a JSON object");
  json out = base;
  for (auto it = user.begin(); it != user.end(); ++it) {
    const std::string key = where + "." + it.key();
    UMBRELLA_REQUIRE(
        base.contains(it.key()), key, ": unknown setting (known: ",
        [&] {
          std::string k;
          for (auto b = base.begin(); b != base.end(); ++b) k += (k.empty() ? "" : ", ") + b.key();
          return k;
        }(),
        ")");
    const json& b = base[it.key()];
    const json& u = it.value();
    if (b.is_object()) {
      out[it.key()] = merge_config(b, u, key);
    } else if (b.is_number()) {
      UMBRELLA_REQUIRE(u.is_number(), key, ": expected a number");
      UMBRELLA_REQUIRE(std::isfinite(u.get<double>()), key, ": must be finite");
      if (b.is_number_integer()) {
        UMBRELLA_REQUIRE(u.is_number_integer(), key, ": expected an integer");
      }
      out[it.key()] = u;
    } else if (b.is_array()) {
      // List settings (optimize.attraction_schedule) hold weights: positive finite numbers.
      UMBRELLA_REQUIRE(u.is_array(), key, ": expected a list of numbers, got ", u.type_name());
      for (std::size_t i = 0; i < u.size(); ++i)
        UMBRELLA_REQUIRE(u[i].is_number() && std::isfinite(u[i].get<double>()) && u[i].get<double>() > 0, key,
                         "[", i, "]: expected a number > 0, got ", u[i].dump());
      out[it.key()] = u;
    } else {
      UMBRELLA_REQUIRE(u.type() == b.type(), key, ": expected a ", b.type_name(), ", got ", u.type_name());
      out[it.key()] = u;
    }
  }
  return out;
}

design::DesignOptions design_options(const json& c, const std::string& name) {
  design::DesignOptions opt;
  opt.name = name;
  opt.params.plate_edge = c["plate_edge_mm"].get<double>();
  opt.params.thickness = c["thickness_mm"].get<double>();
  opt.params.width = c["width_mm"].get<double>();
  opt.params.target_spacing_factor = c["spacing_factor"].get<double>();
  opt.params.min_height = c["min_height_mm"].get<double>();
  if (c["cells"].get<int>() > 0) opt.grid.cells_across = c["cells"].get<int>();
  if (c["cell_size_mm"].get<double>() != 0) opt.grid.cell_size = c["cell_size_mm"].get<double>();
  opt.grid.rotation_deg = c["rotation_deg"].get<double>();
  const std::string anchor = c["anchor"], clip = c["clip"];
  UMBRELLA_REQUIRE(anchor == "vertex" || anchor == "cell", "design.anchor \"", anchor,
                   "\": expected vertex or cell");
  UMBRELLA_REQUIRE(clip == "corners" || clip == "centroid", "design.clip \"", clip,
                   "\": expected corners or centroid");
  if (anchor == "cell") opt.grid.anchor = design::GridOptions::Anchor::Cell;
  if (clip == "centroid") opt.grid.clip = design::GridOptions::Clip::Centroid;
  opt.flatten.method = design::flatten_method_from_string(c["flatten"]);
  opt.boundary_arms = design::boundary_arms_from_string(c["boundary_arms"]);
  opt.scale_policy = design::scale_policy_from_string(c["scale_policy"]);
  return opt;
}

simulate::DeploymentOptions deployment_options(const json& c) {
  simulate::DeploymentOptions opt;
  opt.model.edges_per_segment = c["subdivisions"].get<int>();
  opt.newton.gradient_tolerance = c["tolerance"].get<double>();
  opt.newton.max_iterations = c["max_iterations"].get<int>();
  UMBRELLA_REQUIRE(opt.model.edges_per_segment >= 5 && opt.model.edges_per_segment <= 200,
                   "deploy.subdivisions must be in 5..200");
  UMBRELLA_REQUIRE(opt.newton.gradient_tolerance > 0 && opt.newton.gradient_tolerance < 1,
                   "deploy.tolerance must be in (0, 1)");
  UMBRELLA_REQUIRE(opt.newton.max_iterations >= 1, "deploy.max_iterations must be >= 1");
  const json& cont = c["continuation"];
  UMBRELLA_REQUIRE(cont.is_string() && (cont == "authors" || cont == "fast"),
                   "deploy.continuation must be \"authors\" or \"fast\", got ", cont.dump());
  if (cont == "fast") simulate::use_fast_continuation(opt);
  return opt;
}

// The preview's settings: the deploy section with the preview's own Newton budget.
simulate::DeploymentOptions preview_options(const json& c) {
  simulate::DeploymentOptions opt = deployment_options(c["deploy"]);
  const int budget = c["preview"]["max_iterations"].get<int>();
  UMBRELLA_REQUIRE(budget >= 0, "preview.max_iterations must be >= 0 (0: deploy.max_iterations)");
  if (budget > 0) opt.newton.max_iterations = budget;
  return opt;
}

simulate::PlanOptions plan_options(const json& c) {
  simulate::PlanOptions o;
  o.same_tolerance = c["same_tolerance"].get<double>();
  o.stages = c["stages"].get<int>();
  o.try_orders = c["orders"].get<bool>();
  o.support_counts.clear();
  for (const auto& n : c["supports"]) {
    UMBRELLA_REQUIRE(n.is_number_integer(), "plan.supports: expected whole numbers of supports, got ",
                     n.dump());
    o.support_counts.push_back(n.get<int>());
  }
  o.validate();  // the ranges, as `plan` checks them
  return o;
}

design::ReachableOptions reachable_options(const json& oc) {
  design::ReachableOptions ro;
  ro.every = oc["reachable_every"].get<int>();
  ro.max_rounds = oc["reachable_rounds"].get<int>();
  ro.min_stiffness_ratio = oc["reachable_min_stiffness"].get<double>();
  ro.algorithm = design::optimization_algorithm_from_string(oc["reachable_algorithm"].get<std::string>());
  for (const auto& n : oc["reachable_supports"]) {
    UMBRELLA_REQUIRE(n.is_number_integer(),
                     "optimize.reachable_supports: expected whole numbers of supports, got ", n.dump());
    ro.plan.support_counts.push_back(n.get<int>());
  }
  try {
    ro.validate();
  } catch (const InvalidInput& e) {
    throw InvalidInput(str_cat("optimize.reachable_every/_rounds/_min_stiffness/_supports: ", e.what()));
  }
  return ro;
}

bool is_design_file(const std::string& path) {
  return ends_with(path, ".json") || ends_with(path, ".json.gz");
}

}  // namespace umbrella::cli::run
