// umbrella-fab optimize: optimise per-umbrella top/bottom heights so that the deployed structure
// fits the target with low elastic energy (paper §5.2; method-notes §3).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "deployed_input.hpp"
#include "shared.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/design/reachable.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::cli {
namespace {

nlohmann::json plates_json(const design::PlateSummary& p, std::size_t count) {
  return {{"count", count},
          {"tensile_count", p.tensile_count},
          {"min_compressive_force", p.min_compressive_force},
          {"force_units", "N"}};
}

// "fit=1e6,energy=1,force=1e8"
void parse_weights(const std::string& s, double& fit, double& energy, double& force) {
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    UMBRELLA_REQUIRE(eq != std::string::npos, "--weights: \"", item, "\" is not name=value");
    const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
    double v = 0;
    try {
      v = std::stod(value);
    } catch (const std::exception&) {
      throw InvalidInput(str_cat("--weights: \"", value, "\" is not a number"));
    }
    UMBRELLA_REQUIRE(std::isfinite(v) && v >= 0, "--weights: ", name, " must be finite and >= 0");
    if (name == "fit")
      fit = v;
    else if (name == "energy")
      energy = v;
    else if (name == "force")
      force = v;
    else
      throw InvalidInput(str_cat("--weights: \"", name, "\" is not one of fit, energy, force"));
  }
}

// Where the optimisation starts: the input design deployed here (simulate defaults), or a
// deployed state and the scene it was deployed with, which the validations then use as well.
struct Start {
  core::Design design;
  simulate::Model model;
  simulate::DeploymentOptions scene;
  simulate::Deviation deviation;
  bool converged = true;
};

// The validations deploy the optimised design from rest. A state re-solved from another one
// (deploy --from) recorded the single weight of its re-solve; from rest the continuation is
// the default one.
simulate::DeploymentOptions from_rest(simulate::DeploymentOptions o) {
  o.from_current_state = false;
  if (o.weights.size() == 1) o.weights = simulate::DeploymentOptions{}.weights;
  return o;
}

Start optimisation_start(const std::string& input, int subdivisions, bool subdivisions_given) {
  const nlohmann::json j = io::read_json(input);
  if (is_deployed_state(j)) {
    LoadedDeployment ld = load_deployment(j, input);
    UMBRELLA_REQUIRE(!subdivisions_given || subdivisions == ld.model.options().edges_per_segment,
                     "--subdivisions: ", input, " is deployed with ", ld.model.options().edges_per_segment,
                     " edges per segment");
    require_equilibrium(ld, input, "the optimisation");
    const core::Design d = design_for_scene(ld, input, "the height optimisation", /*allow_gravity=*/false);
    simulate::Model m(d, ld.model.options());
    m.set_state(ld.model.state());
    const simulate::Deviation dev = simulate::measure_deviation(m, simulate::TargetSurface(d.target));
    spdlog::info("starting from the deployed state {} ({} umbrellas, {} DoFs): deviation max {:.4f} %", input,
                 d.umbrellas.size(), m.num_dofs(), 100 * dev.max_rel);
    return {d, m, from_rest(ld.scene.options), dev, true};
  }
  const core::Design d = core::read_design(input);
  simulate::DeploymentOptions dep;
  dep.model.edges_per_segment = subdivisions;
  simulate::Model m(d, dep.model);
  spdlog::info("deploying {} ({} umbrellas, {} DoFs)", input, d.umbrellas.size(), m.num_dofs());
  const simulate::DeploymentReport before = simulate::deploy(m, dep);
  if (!before.converged)
    spdlog::error("deployment of the input did not converge: {}", before.reason);
  else
    spdlog::info("input deviation max {:.4f} % ({} Newton iterations)", 100 * before.deviation.max_rel,
                 before.newton_iterations);
  return {d, m, dep, before.deviation, before.converged};
}

// --reachable-supports: "none" or numbers of temporary supports (plan --supports).
std::vector<int> reachable_support_counts(const std::vector<std::string>& items) {
  if (items.size() == 1 && items[0] == "none") return {};
  std::vector<int> counts;
  for (const auto& item : items) {
    std::size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    UMBRELLA_REQUIRE(used == item.size() && !item.empty(), "--reachable-supports: \"", item,
                     "\" is not a number of supports (or none)");
    counts.push_back(n);
  }
  return counts;
}

void register_optimize(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, output, report, released, objective = "fit,energy", weights, algorithm = "lbfgs";
    bool single_height = false;
    int max_iterations = 100, subdivisions = 10, equilibrium_iterations = 400;
    double max_height_step = 0.25;
    bool fixed_height_step = false;
    std::vector<double> attraction_schedule;
    double fit_power = 2, fit_power_weight = 1e8;
    int lead_in_window = 5, fit_power_window = 6;
    int lead_in_subdivisions = 0;
    double coarse_tolerance = 0;
    int polish_iterations = 3;
    double ftol = 1e-7, xtol = 1e-7;
    design::ConvergenceRule convergence;
    std::string force_threshold = "auto";
    bool reachable = false;
    int reachable_every = 20, reachable_rounds = 10;
    std::vector<std::string> reachable_supports{"none"};
    std::string reachable_algorithm = "newton-cg";
    double reachable_min_stiffness = 0.1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "optimize", "Optimise the umbrella heights to fit the target",
      "Optimise the top and bottom height of every umbrella (paper §5.2): J = (γ/U0)·E_el + (β/l0²)·T at the "
      "deployed equilibrium, adjoint gradients, NLopt (L-BFGS default), heights bounded below by the "
      "design's "
      "min_height. Deploys the input design first (simulate defaults), or starts from a deployed state "
      "(deploy/run output) and its recorded scene (spacing factor); validates the result by deploying the "
      "optimised design from rest with the same settings (final check pinned, no attraction).",
      "  umbrella-fab optimize dome.json -o dome_opt.json --report report.json\n"
      "  umbrella-fab optimize dome.json -o opt.json --single-height --algorithm mma --max-iters 50\n"
      "  umbrella-fab optimize dome.json -o opt.json --objective fit --weights fit=1e6\n"
      "  umbrella-fab optimize deployed-10.json -o opt10.json   # at the state's spacing factor\n"
      "  # the max deviation, fast:\n"
      "  umbrella-fab optimize dome.json -o opt.json --weights fit=1e7 --fit-power 12 \\\n"
      "      --fit-power-weight 1e9 --coarse-tolerance 1e-4 --lead-in-subdivisions 5\n"
      "  # a soft saddle: a weaker attraction, and re-solves that may creep along its soft mode:\n"
      "  umbrella-fab optimize saddle.json -o opt.json --attraction-schedule 1e-5\n");
  sub->add_option("design", o->input,
                  "design file (deployed here first), or a deployed state: the optimisation starts from it "
                  "and its scene's spacing factor")
      ->required();
  sub->add_option("-o,--output", o->output, "optimised design file to write")->required();
  sub->add_option("--report", o->report, "report (JSON)");
  sub->add_option("--released", o->released,
                  "also write the optimised equilibrium with the attraction released (deployed state, mm): "
                  "the state the optimiser tracked, which a deployment from rest may not reach (see `plan`)");
  sub->add_option("--objective", o->objective,
                  "comma-separated terms: fit (T), energy (E), force (D̂: plates whose arms pull the spacer "
                  "apart, paper §5.2.3)")
      ->capture_default_str();
  sub->add_option("--weights", o->weights,
                  "term weights as name=value, e.g. fit=1e6,energy=1,force=1e8 (defaults: the authors' β = "
                  "1e6, γ = 1, ι = 1e10)");
  sub->add_option("--force-threshold", o->force_threshold,
                  "D̂ penalises a plate once its separation force exceeds this many N; \"auto\" = the "
                  "authors' min(30th percentile at the start, 0)")
      ->capture_default_str();
  sub->add_flag("--single-height", o->single_height, "one height per umbrella (H_t = H_b)");
  sub->add_option("--algorithm", o->algorithm,
                  "lbfgs, mma, slsqp, tnewton (NLopt) or newton-cg (trust-region Newton-CG, exact "
                  "Hessian-vector products)")
      ->check(CLI::IsMember({"lbfgs", "mma", "slsqp", "tnewton", "newton-cg"}))
      ->capture_default_str();
  sub->add_option("--max-iters", o->max_iterations, "accepted optimisation iterations")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option(
         "--converge-window", o->convergence.window,
         "stop once, over this many accepted iterations, J fell by less than --converge-objective and "
         "the best max deviation improved by less than --converge-deviation (0: run to --max-iters "
         "or NLopt's tolerances)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  sub->add_option("--converge-objective", o->convergence.objective_change,
                  "relative decrease of J over the window below which J has stalled")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--converge-deviation", o->convergence.deviation_change,
                  "relative improvement of the best max deviation over the window below which the shape has "
                  "stalled")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--ftol", o->ftol, "NLopt relative objective tolerance")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--xtol", o->xtol, "NLopt relative parameter tolerance")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option(
         "--equilibrium-iterations", o->equilibrium_iterations,
         "Newton iterations allowed per equilibrium re-solve (authors: 50; a soft saddle's re-solves "
         "need up to 400); a solve that needs more rejects the trial heights")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--max-height-step", o->max_height_step,
                  "trial heights farther than this × min_height from the last accepted ones are rejected "
                  "without a solve (0: no limit); after a failed re-solve the limit shrinks to a quarter of "
                  "the failed step and doubles back after easy re-solves")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  sub->add_flag("--fixed-height-step", o->fixed_height_step,
                "keep --max-height-step fixed instead of shrinking it after failed re-solves");
  sub->add_option("--attraction-schedule", o->attraction_schedule,
                  "further simulation attraction weights after 1e-3, one stage each from the previous best "
                  "heights (authors: 1e-4,1e-5,1e-6,1e-7)")
      ->delimiter(',');
  sub->add_option("--coarse-tolerance", o->coarse_tolerance,
                  "multi-fidelity: solve the least-squares stages' equilibria only to this |g| (1e-3..1e-5: "
                  "half the Newton iterations), then the last stage at the full tolerance: the --fit-power "
                  "stage, or --polish-iterations; 0: off")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--polish-iterations", o->polish_iterations,
                  "accepted iterations at the full tolerance after the --coarse-tolerance stages (not with "
                  "--fit-power, whose stage is the full-tolerance one)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--fit-power", o->fit_power,
                  "a last stage for the maximum deviation: the fit's distances to the power p (a smooth "
                  "minimax, 4..32; 12 on the dome) from the least-squares stages' best heights; 2: no such "
                  "stage (the authors' objective)")
      ->check(CLI::Range(2.0, 32.0))
      ->capture_default_str();
  sub->add_option("--fit-power-weight", o->fit_power_weight,
                  "the fit's weight β in the --fit-power stage (normalised by l0² as the fit's)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--lead-in-window", o->lead_in_window,
                  "with --fit-power: the least-squares stages before it stop once their best max deviation "
                  "improved by less than --converge-deviation over this many iterations (0: by the "
                  "--converge-* rule like every stage)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  sub->add_option("--fit-power-window", o->fit_power_window,
                  "the --fit-power stage stops once its best max deviation improved by less than "
                  "--converge-deviation over this many iterations (0: by the --converge-* rule)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  sub->add_option(
         "--lead-in-subdivisions", o->lead_in_subdivisions,
         "multi-fidelity on a cheaper rod model: the least-squares stages on this many edges per "
         "segment (5..--subdivisions - 1; the deployed state carried over, no deployment of its own), "
         "then the last stage (--fit-power, or the --coarse-tolerance polish) on the full model; 0: off")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  sub->add_flag(
      "--reachable", o->reachable,
      "optimise the state reached from rest (issue 18): after the optimisation, rounds of "
      "--reachable-every iterations, each followed by a plan from rest of the design (insertion orders, "
      "--reachable-supports); when the plan ends in another equilibrium than the tracked one the "
      "optimiser goes on from the state reached. The design written is the round that deploys "
      "closest to the target from rest; the report's \"reachable\" section gives every round and the "
      "cost");
  sub->add_option("--reachable-every", o->reachable_every, "accepted iterations per --reachable round")
      ->capture_default_str();
  sub->add_option("--reachable-rounds", o->reachable_rounds, "cap on the --reachable rounds")
      ->capture_default_str();
  sub->add_option(
         "--reachable-algorithm", o->reachable_algorithm,
         "the optimiser of the --reachable rounds (as --algorithm; newton-cg: its trust region wastes "
         "fewer equilibrium solves on soft designs)")
      ->capture_default_str();
  sub->add_option("--reachable-min-stiffness", o->reachable_min_stiffness,
                  "a round's design counts only when the state it reaches from rest has a lowest stiffness "
                  "eigenvalue of at least this fraction of the first round's (0: any stable state)")
      ->capture_default_str();
  sub->add_option("--reachable-supports", o->reachable_supports,
                  "temporary supports the --reachable plans may use (numbers tried in order, as plan "
                  "--supports; none: the builder uses no posts)")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--subdivisions", o->subdivisions, "edges per rod segment")
      ->check(CLI::Range(5, 200))
      ->capture_default_str();
  sub->callback([o, sub, &action] {
    action = [o, sub] {
      const auto t0 = std::chrono::steady_clock::now();
      design::OptimizationOptions opt;
      const ObjectiveTerms terms = parse_objective(o->objective);
      opt.force_weight = 1e10;  // the authors' ι of ablation.py (1e8 leaves 30 dome plates in tension)
      if (!o->weights.empty()) parse_weights(o->weights, opt.fit_weight, opt.energy_weight, opt.force_weight);
      if (!terms.fit) opt.fit_weight = 0;
      if (!terms.energy) opt.energy_weight = 0;
      if (!terms.force) opt.force_weight = 0;
      if (o->force_threshold != "auto") {
        try {
          std::size_t used = 0;
          opt.force_threshold_n = std::stod(o->force_threshold, &used);
          if (used != o->force_threshold.size()) throw std::invalid_argument("trailing characters");
        } catch (const std::exception&) {
          throw InvalidInput(
              str_cat("--force-threshold: \"", o->force_threshold, "\" is not a number or auto"));
        }
        UMBRELLA_REQUIRE(std::isfinite(opt.force_threshold_n), "--force-threshold must be finite");
      }
      opt.single_height = o->single_height;
      opt.algorithm = design::optimization_algorithm_from_string(o->algorithm);
      opt.max_iterations = o->max_iterations;
      opt.convergence = o->convergence;
      opt.relative_objective_tolerance = o->ftol;
      opt.relative_parameter_tolerance = o->xtol;
      opt.equilibrium.max_iterations = o->equilibrium_iterations;
      opt.max_height_step = o->max_height_step;
      opt.adapt_height_step = !o->fixed_height_step;
      opt.attraction_schedule = o->attraction_schedule;
      UMBRELLA_REQUIRE(o->fit_power == 2 || o->fit_power >= 4,
                       "--fit-power must be 2 (off) or lie in [4, 32], got ", o->fit_power);
      UMBRELLA_REQUIRE(o->fit_power != 2 || sub->count("--fit-power-weight") == 0,
                       "--fit-power-weight needs --fit-power");
      opt.fit_power = o->fit_power;
      opt.fit_power_weight = o->fit_power_weight;
      for (const char* flag : {"--lead-in-window", "--fit-power-window"})
        UMBRELLA_REQUIRE(o->fit_power != 2 || sub->count(flag) == 0, flag, " needs --fit-power");
      opt.lead_in_window = o->lead_in_window;
      UMBRELLA_REQUIRE(o->lead_in_subdivisions == 0 || o->fit_power != 2 || o->coarse_tolerance > 0,
                       "--lead-in-subdivisions needs a last stage on the full model: --fit-power or "
                       "--coarse-tolerance");
      UMBRELLA_REQUIRE(o->lead_in_subdivisions == 0 || !o->reachable,
                       "--lead-in-subdivisions and --reachable do not combine");
      opt.fit_power_window = o->fit_power_window;
      opt.lead_in_subdivisions = o->lead_in_subdivisions;
      UMBRELLA_REQUIRE(o->coarse_tolerance > 0 || sub->count("--polish-iterations") == 0,
                       "--polish-iterations needs --coarse-tolerance");
      UMBRELLA_REQUIRE(o->fit_power == 2 || sub->count("--polish-iterations") == 0,
                       "--polish-iterations has no effect with --fit-power: its stage runs at the full "
                       "tolerance in place of the polish");
      opt.coarse_tolerance = o->coarse_tolerance;
      opt.polish_iterations = o->polish_iterations;
      opt.on_iteration = [](const design::IterationRecord& r) {
        spdlog::info(
            "  iter {:3d} (eval {:3d}): J {:.6e} = energy {:.6e} + fit {:.6e} + force {:.6e} ({} plates in "
            "tension), |dJ/dp| {:.3e}, deviation max {:.4f} %",
            r.iteration, r.evaluations, r.terms.total, r.terms.energy, r.terms.fit, r.terms.force,
            r.terms.tensile_plates, r.gradient_norm, 100 * r.deviation_max_rel);
      };
      opt.validate();
      design::ReachableOptions ro;
      for (const char* flag : {"--reachable-every", "--reachable-rounds", "--reachable-supports",
                               "--reachable-algorithm", "--reachable-min-stiffness"})
        UMBRELLA_REQUIRE(o->reachable || sub->count(flag) == 0, flag, " needs --reachable");
      ro.every = o->reachable_every;
      ro.max_rounds = o->reachable_rounds;
      ro.min_stiffness_ratio = o->reachable_min_stiffness;
      ro.algorithm = design::optimization_algorithm_from_string(o->reachable_algorithm);
      ro.plan.support_counts = reachable_support_counts(o->reachable_supports);
      ro.validate();  // bad input fails before any solve

      const Start start = optimisation_start(o->input, o->subdivisions, sub->count("--subdivisions") > 0);
      if (!start.converged) return static_cast<int>(kNotConverged);
      const core::Design& d = start.design;
      const simulate::DeploymentOptions& dep = start.scene;
      const simulate::Model& model = start.model;
      const auto plates_before = simulate::plate_forces(model);

      std::unique_ptr<design::HeightOptimizer> owned;
      const design::OptimizationReport rep = design::optimize_heights(model, opt, &owned);
      design::HeightOptimizer& hopt = *owned;
      spdlog::info(
          "optimiser status {} after {} iterations / {} evaluations ({} rejected: {} failed re-solves, {} "
          "beyond the height-step limit), {:.1f} s: {}",
          rep.status, rep.iterations, rep.evaluations, rep.rejected_evaluations, rep.failed_equilibria,
          rep.step_limit_rejections, rep.wall_time_s, rep.stop_reason);

      std::optional<design::ReachableReport> reach;
      if (o->reachable)
        reach = design::optimize_reachable(hopt, opt, dep, ro, rep.status, rep.iterations, rep.wall_time_s);

      // Two validations: the authors' (release the attraction from the optimised equilibrium,
      // pinned: method-notes §3.6) and a deployment of the optimised design from rest, which a
      // fabricated model goes through and which may settle in another equilibrium (soft saddles).
      spdlog::info("validating: releasing the attraction from the optimised equilibrium (pinned)");
      simulate::Model released = hopt.model();
      const simulate::DeploymentReport rel = design::release_validation(hopt, dep, &released);
      const auto plates_released = simulate::plate_forces(released);
      const core::Design out =
          reach ? reach->design : design::design_with_heights(d, rep.top_mm, rep.bottom_mm);
      simulate::Model check(out, dep.model);
      spdlog::info("validating: deploying the optimised design with the defaults");
      const simulate::DeploymentReport val = simulate::deploy(check, dep);
      const auto plates_after = simulate::plate_forces(check);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

      core::write_design(out, o->output);
      if (!o->released.empty()) {
        const simulate::Model record = design::released_on_optimised_design(released, out, dep);
        io::write_json(o->released, simulate::deployed_state_to_json(record, dep));
      }
      if (!o->report.empty()) {
        nlohmann::json j = {
            {"format", "umbrella-fab/optimize-report"},
            {"version", 1},
            {"units", "mm"},
            {"input", o->input},
            {"output", o->output},
            {"algorithm", o->algorithm},
            {"objective", o->objective},
            {"weights",
             {{"fit", opt.fit_weight}, {"energy", opt.energy_weight}, {"force", opt.force_weight}}},
            {"force_threshold_n", hopt.force_threshold() * std::pow(model.length_scale(), 2)},
            {"single_height", opt.single_height},
            {"wall_time_s", wall},
            {"deviation_before", design::deviation_to_json(start.deviation)},
            {"scene", simulate::scene_to_json(simulate::Scene{"", "", dep})},
            {"validation_release",
             {{"converged", rel.converged},
              {"reason", rel.reason},
              {"newton_iterations", rel.newton_iterations},
              {"deviation", design::deviation_to_json(rel.deviation)},
              {"plates",
               plates_json(design::summarize_plate_forces(plates_released), plates_released.size())}}},
            {"validation",
             {{"converged", val.converged},
              {"reason", val.reason},
              {"newton_iterations", val.newton_iterations},
              {"deviation", design::deviation_to_json(val.deviation)}}},
            {"plates_before",
             plates_json(design::summarize_plate_forces(plates_before), plates_before.size())},
            {"plates", plates_json(design::summarize_plate_forces(plates_after), plates_after.size())}};
        j.update(design::optimization_report_to_json(rep));
        if (reach) {
          // The plain optimisation's fields above describe the optimisation before the rounds; the
          // design written is the selected round's.
          j["reachable"] = design::reachable_report_to_json(*reach, rep.wall_time_s);
          j["reachable"]["note"] =
              "top_mm/bottom_mm/deviation_after above are the plain optimisation's; the design written is "
              "the selected round's (reachable.rounds[selected_round])";
        }
        io::write_json(o->report, j);
      }
      spdlog::info(
          "deviation max: input {:.4f} %, optimised equilibrium {:.4f} %, released {:.4f} %, deployed from "
          "rest "
          "{:.4f} % -> {}",
          100 * start.deviation.max_rel, 100 * rep.deviation_after.max_rel, 100 * rel.deviation.max_rel,
          100 * val.deviation.max_rel, o->output);
      spdlog::info("plates in tension: input {}, released {}, deployed from rest {}",
                   design::summarize_plate_forces(plates_before).tensile_count,
                   design::summarize_plate_forces(plates_released).tensile_count,
                   design::summarize_plate_forces(plates_after).tensile_count);
      if (reach) {
        const design::ReachableRound& s = reach->rounds[reach->selected];
        spdlog::info(
            "reachable: from rest the design lands at {:.4f} % ({}, {} supports; tracked equilibrium {:.4f} "
            "%, "
            "{}), round {} of {}; cost {:.1f} s = {:.1f} deployments from rest",
            100 * s.reachable.max_rel, s.procedure, s.supports, 100 * s.tracked.max_rel,
            s.same ? "the same equilibrium" : "another equilibrium", reach->selected,
            reach->rounds.size() - 1, reach->wall_time_s, reach->wall_time_s / reach->deployment_s);
      }
      if (!val.converged) {
        spdlog::error("validation deployment did not converge: {}", val.reason);
        return static_cast<int>(kNotConverged);
      }
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(50, register_optimize);

}  // namespace umbrella::cli
