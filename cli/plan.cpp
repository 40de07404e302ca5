// umbrella-fab plan: a deployment procedure a person can follow from the flat rest state to the
// target equilibrium (issue 18; paper §6.3), simulated step by step.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "commands.hpp"
#include "deployed_input.hpp"
#include "plan_files.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/equilibria.hpp"

namespace umbrella::cli {
namespace {

struct PlanTarget {
  core::Design design;
  simulate::DeploymentOptions scene;
  simulate::ModelState state;
  std::string what;  ///< where the target equilibrium comes from, for the report
};

// A deployed state is the target itself; a design's target is the equilibrium the simulator's
// default (guided) deployment finds.
PlanTarget plan_target(const std::string& input) {
  const nlohmann::json j = io::read_json(input);
  if (is_deployed_state(j)) {
    LoadedDeployment ld = load_deployment(j, input);
    require_equilibrium(ld, input, "the plan");
    return {ld.model.design(), ld.scene.options, ld.model.state(), "the deployed state " + input};
  }
  PlanTarget t{core::read_design(input), {}, {}, ""};
  simulate::Model m(t.design, t.scene.model);
  spdlog::info("plan: deploying {} with the simulator's defaults to find its target equilibrium", input);
  const simulate::DeploymentReport r = simulate::deploy(m, t.scene);
  if (!r.converged) throw SolverError(input + ": the default deployment did not converge: " + r.reason);
  t.state = m.state();
  t.what = "the default (guided) deployment of " + input;
  return t;
}

std::vector<int> support_counts(const std::vector<std::string>& items) {
  if (items.size() == 1 && items[0] == "none") return {};
  std::vector<int> counts;
  for (const auto& item : items) {
    int n = 0;
    std::size_t used = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size()) throw InvalidInput("--supports: \"" + item + "\" is not a number (or none)");
    counts.push_back(n);
  }
  return counts;
}

void register_plan(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, output, report;
    double same_tolerance = 2e-3;
    int stages = 4;
    bool no_orders = false;
    std::vector<std::string> supports{"3", "6", "12", "24"};
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "plan", "A deployment procedure that reaches the target",
      "Find a procedure a person can follow from the flat rest state to the target equilibrium: the "
      "target is the given deployed state (e.g. optimize --released), or for a design the equilibrium of "
      "its default deployment. Tries, simplest first, every spacer at once, in stages, centre out and "
      "boundary in; when no order reaches the target, temporary supports (posts) hold a few joints at "
      "their target positions while the spacers go in and are removed at the end (3, 6, 12, 24 posts). "
      "Each attempt is simulated from rest with no target attraction. Writes plan.json (steps, each "
      "one's deviation and energy, supports in mm, every attempt), supports.csv and final.json (the "
      "state the plan ends in). Exit 3 when nothing reaches the target: the report then holds the "
      "closest attempt.",
      "  umbrella-fab optimize saddle.json -o opt.json --released released.json\n"
      "  umbrella-fab plan released.json -o plan/\n");
  sub->add_option("input", o->input, "target: deployed state (JSON) or design")->required();
  sub->add_option("-o,--output", o->output, "output directory")->required();
  sub->add_option("--report", o->report, "also write the plan report here (JSON; - for stdout)");
  sub->add_option("--same-tolerance", o->same_tolerance,
                  "the target is reached when the joints lie within this fraction of the target diagonal "
                  "(RMS, after rigid alignment)")
      ->check(CLI::Range(1e-8, 0.5))
      ->capture_default_str();
  sub->add_option("--stages", o->stages, "increments of the staged procedure")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_flag("--no-orders", o->no_orders,
                "skip the insertion orders (staged, centre out, boundary in): all at once, then supports");
  sub->add_option("--supports", o->supports,
                  "numbers of temporary supports to try, in order, when no order reaches the target "
                  "(none: no supports)")
      ->delimiter(',')
      ->capture_default_str();
  sub->callback([o, &action] {
    action = [o] {
      simulate::PlanOptions po;
      po.same_tolerance = o->same_tolerance;
      po.stages = o->stages;
      po.try_orders = !o->no_orders;
      po.support_counts = support_counts(o->supports);
      po.validate();  // bad input fails before any solve
      const PlanTarget t = plan_target(o->input);
      const simulate::DeploymentPlan p = simulate::plan_deployment(t.design, t.scene, t.state, po);
      nlohmann::json j = simulate::plan_to_json(p);
      j["input"] = o->input;
      j["target"]["source"] = t.what;
      write_plan_files(p, j, t.design, t.scene, o->output);
      if (!o->report.empty()) io::write_json(o->report, j);
      spdlog::info(
          "plan: {} ({} steps, {} supports): final deviation max {:.3f} % (target state {:.3f} %), "
          "{:.3g} % of the diagonal from the target equilibrium -> {}",
          p.procedure.name, p.procedure.steps.size(), p.supports.size(), 100 * p.outcome.deviation.max_rel,
          100 * p.target_deviation.max_rel, 100 * p.distance_to_target, o->output);
      if (!p.reaches_target) {
        spdlog::error(
            "plan: no procedure tried reaches the target equilibrium; the closest ({}) ends {:.3g} % of "
            "the diagonal away (plan.json lists every attempt)",
            p.procedure.name, 100 * p.distance_to_target);
        return static_cast<int>(kNotConverged);
      }
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(55, register_plan);

}  // namespace umbrella::cli
