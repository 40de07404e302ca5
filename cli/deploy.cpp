// umbrella-fab deploy: simulate the deployment of a design (paper §4).
#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>
#include <sstream>
#include <vector>

#include "commands.hpp"
#include "deployed_input.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/json_text.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"
#include "umbrella/simulate/deployment_report.hpp"
#include "umbrella/simulate/physical_checks.hpp"
#include "umbrella/simulate/scene.hpp"

namespace umbrella::cli {
namespace {

void nulls_for_non_finite(nlohmann::json& j, const std::string& path, std::vector<std::string>& found) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    found.push_back(path);
    j = nullptr;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      nulls_for_non_finite(it.value(), path.empty() ? it.key() : path + "." + it.key(), found);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) nulls_for_non_finite(j[i], str_cat(path, "[", i, "]"), found);
  }
}

// True when the scene file sets solver.weights (then a re-solve --from keeps them).
bool scene_lists_weights(const std::string& scene_file) {
  if (scene_file.empty()) return false;
  const nlohmann::json j = core::read_json_file(scene_file);
  return j.is_object() && j.contains("solver") && j["solver"].is_object() && j["solver"].contains("weights");
}

void register_deploy(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, from, output, report, mesh, scene, mode = "direct";
    int steps = 8, subdivisions = 10, max_iterations = 300;
    double spacing_factor = 0, attraction = 0.1, energy_limit = 2.5, tolerance = 1e-8;
    bool pin = false, no_check = false, fast = false;
    double round_tolerance = 0;
    int nonmonotone_window = 1;
    std::string weights;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "deploy", "Simulate the deployment of a design",
      "Simulate the deployment of a design to its target plate separation (discrete elastic rods + hinge "
      "joints, Newton equilibrium). Defaults reproduce the authors' settings (method-notes §2): "
      "attraction 0.1 during deployment, actuator weights 1e-3..1 in 4 rounds, energy-increase limit 2.5, "
      "gradient tolerance 1e-8, 10 edges per segment, then a final check with the attraction switched "
      "off. A scene file (--scene, samples/scenes/) says what the deployment models: actuated umbrellas, "
      "attraction, pins, gravity, barrier, separations, solver settings. Precedence: defaults < scene < "
      "flags given on the command line. The deployed state records its scene. --from DEPLOYED.json "
      "re-solves a deployed state under a changed scene instead (its recorded scene < --scene < flags; "
      "from the state, actuators at the last weight unless --weights or the scene's solver.weights say "
      "otherwise), the authors' way of sweeping the spacing factor.",
      "  umbrella-fab deploy dome.json -o deployed.json --report report.json\n"
      "  umbrella-fab deploy dome.json -o deployed.json --mode staged --steps 10 --pin\n"
      "  umbrella-fab deploy dome.json --scene samples/scenes/dome-partial-actuation.json -o partial.json\n"
      "  umbrella-fab deploy dome.json --scene samples/scenes/dome-gravity.json --tolerance 1e-6 -o "
      "g.json\n"
      "  umbrella-fab deploy --from deployed.json --spacing-factor 10 -o deployed-10.json\n");
  sub->add_option("design", o->input, "design file (or --from)");
  sub->add_option("--from", o->from,
                  "start from this deployed state (deploy/run output) and its recorded scene instead of a "
                  "design's rest state")
      ->excludes("design");
  sub->add_option("-o,--output", o->output, "deployed state to write (JSON, mm)")->required();
  sub->add_option("--report", o->report, "deployment report (JSON)");
  sub->add_option("--mesh", o->mesh,
                  "deployed beams and plates as a triangle mesh (.ply, .obj, .gltf, .glb; mm)");
  sub->add_option("--scene", o->scene,
                  "scene file (JSON, \"format\": \"umbrella-fab/scene\"); the flags below override its "
                  "settings when given");
  sub->add_option("--mode", o->mode, "direct (one shot, weight continuation) or staged")
      ->check(CLI::IsMember({"direct", "staged"}))
      ->capture_default_str();
  sub->add_option("--steps", o->steps, "stages of the staged mode")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  sub->add_option("--subdivisions", o->subdivisions, "edges per rod segment")
      ->check(CLI::Range(5, 200))
      ->capture_default_str();
  // The same range as a scene file's separation.factor (simulate/scene.cpp), so that a factor the
  // command line takes can be written to and read back from deployed.json.
  sub->add_option("--spacing-factor", o->spacing_factor,
                  "target plate separation / thickness, 1-100 (default: the design's)")
      ->check(CLI::Range(1.0, 100.0));
  sub->add_option("--attraction", o->attraction, "target attraction weight during deployment")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  sub->add_option("--weights", o->weights,
                  "comma-separated actuator weight schedule (default 1e-3,1e-2,1e-1,1)");
  sub->add_option("--energy-limit", o->energy_limit, "max elastic-energy growth factor per Newton step")
      ->check(CLI::Range(1.01, 1e6))
      ->capture_default_str();
  sub->add_option("--tolerance", o->tolerance, "Newton gradient tolerance")
      ->check(CLI::Range(1e-14, 1.0))
      ->capture_default_str();
  sub->add_option("--max-iterations", o->max_iterations, "Newton iterations per round")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_flag("--pin", o->pin,
                "pin the central joint during deployment too (the final check always pins it)");
  sub->add_flag("--no-check", o->no_check, "skip the final solve without attraction");
  sub->add_flag(
      "--fast", o->fast,
      "faster continuation (ours, not the authors'): intermediate rounds solved to |g| < 1e-3 and a "
      "non-monotone line search over 10 iterates; same equilibrium wherever measured except on "
      "strongly path-dependent designs (README, \"Deployment speed\")");
  sub->add_option("--round-tolerance", o->round_tolerance,
                  "gradient tolerance of every round or stage but the last (0: --tolerance everywhere)")
      ->check(CLI::Range(0.0, 0.5));
  sub->add_option("--nonmonotone-window", o->nonmonotone_window,
                  "Armijo compares with the largest energy of this many last iterates (1: monotone)")
      ->check(CLI::Range(1, 100));
  sub->callback([o, sub, &action] {
    action = [o, sub] {
      UMBRELLA_REQUIRE(!o->input.empty() || !o->from.empty(),
                       "deploy: give a design file or --from DEPLOYED");
      std::optional<LoadedDeployment> start;
      if (!o->from.empty()) start = load_deployment(o->from);
      simulate::Scene scene;
      if (start) scene = start->scene;
      if (!o->scene.empty()) scene = simulate::read_scene(o->scene, scene.options);
      simulate::DeploymentOptions& opt = scene.options;
      // Only flags the user typed override the scene (CLI11 counts them); untouched flags keep
      // the scene's value, or the defaults when there is no scene.
      auto given = [sub](const char* name) { return sub->count(name) > 0; };
      if (given("--mode"))
        opt.mode = o->mode == "staged" ? simulate::DeploymentMode::Staged : simulate::DeploymentMode::Direct;
      if (given("--steps")) opt.staged_steps = o->steps;
      if (given("--subdivisions")) opt.model.edges_per_segment = o->subdivisions;
      if (given("--spacing-factor")) opt.spacing_factor = o->spacing_factor;
      if (given("--attraction")) opt.attraction = o->attraction;
      if (given("--pin")) opt.pin = true;
      if (given("--no-check")) opt.final_check = false;
      if (given("--fast")) simulate::use_fast_continuation(opt);
      if (given("--round-tolerance")) opt.round_tolerance = o->round_tolerance;
      if (given("--nonmonotone-window")) opt.newton.nonmonotone_window = o->nonmonotone_window;
      if (given("--energy-limit")) opt.newton.energy_increase_limit = o->energy_limit;
      if (given("--tolerance")) opt.newton.gradient_tolerance = o->tolerance;
      if (given("--max-iterations")) opt.newton.max_iterations = o->max_iterations;
      if (given("--weights")) {
        opt.weights.clear();
        std::stringstream ss(o->weights);
        std::string item;
        while (std::getline(ss, item, ',')) {
          try {
            opt.weights.push_back(std::stod(item));
          } catch (const std::exception&) {
            throw InvalidInput(str_cat("--weights: \"", item, "\" is not a number"));
          }
        }
      }
      if (start) {
        UMBRELLA_REQUIRE(opt.model.edges_per_segment == start->model.options().edges_per_segment,
                         "deploy --from: the state has ", start->model.options().edges_per_segment,
                         " edges per segment; a re-solve cannot change them (--subdivisions, "
                         "solver.subdivisions)");
        // The state is deployed already: a continuation from a small actuator weight would first
        // let it fold back towards rest. Re-solve at the last weight unless told otherwise.
        if (!given("--weights") && !scene_lists_weights(o->scene) && !opt.weights.empty())
          opt.weights = {opt.weights.back()};
        opt.from_current_state = true;
      }
      if (!o->scene.empty())
        spdlog::info("scene {}{}", o->scene, scene.name.empty() ? "" : " (" + scene.name + ")");
      int last_logged = -1;
      opt.newton.on_iteration = [&last_logged](int it, double U, double g) {
        if (it % 10 == 0 && it != last_logged)
          spdlog::info("  Newton {:4d}: energy {:.6e}, |g| {:.3e}", it, U, g);
        last_logged = it;
      };
      simulate::Model model = start ? start->model : simulate::Model(core::read_design(o->input), opt.model);
      const core::Design& d = model.design();
      spdlog::info("{} {} ({} umbrellas, {} DoFs)", start ? "re-solving" : "deploying",
                   start ? o->from : o->input, d.umbrellas.size(), model.num_dofs());
      const simulate::DeploymentReport rep = simulate::deploy(model, opt);
      std::string terms;
      for (std::size_t i = 0; i < rep.terms.size(); ++i)
        terms += str_cat(i ? ", " : "", rep.terms[i], " (", rep.term_counts[i], ")");
      spdlog::info(
          "modelled: {}; {} DoFs, {} free{}", terms, rep.dofs, rep.free_dofs,
          rep.pinned_joints.empty() ? "" : str_cat(", ", rep.pinned_joints.size(), " joint(s) pinned"));
      // Physical checks of the result (rod edges, hinge bounds, plates, finite numbers): a state
      // that converged but fails one is reported, not hidden.
      const simulate::PhysicalCheck checks =
          simulate::check_physical(model, rep, opt.newton.gradient_tolerance);
      if (rep.converged)
        for (const auto& f : checks.failures) spdlog::warn("physical check: {}", f);
      nlohmann::json rj = simulate::deployment_report_document(rep, scene, checks);
      if (!o->report.empty()) {
        // A solver that met a NaN says so in "reason"; the numbers it could not compute are
        // written as null (and listed), never as NaN or Inf.
        std::vector<std::string> non_finite;
        nulls_for_non_finite(rj, "", non_finite);
        if (!non_finite.empty()) rj["non_finite_values"] = non_finite;
        io::write_json(o->report, rj);
      }
      if (!rep.converged) {
        spdlog::error(
            "deployment did not converge: {} (|g| = {:.3e} after {} Newton iterations); {} not written",
            rep.reason, rep.gradient_norm, rep.newton_iterations, o->output);
        return static_cast<int>(kNotConverged);
      }
      io::write_json(o->output, simulate::deployed_state_to_json(model, opt));
      if (!o->mesh.empty()) io::write_triangle_mesh(o->mesh, simulate::deployed_mesh(model));
      spdlog::info(
          "converged in {} Newton iterations, {:.2f} s; deviation max {:.3f} %, mean {:.3f} % of the target "
          "diagonal ({:.1f} mm) -> {}",
          rep.newton_iterations, rep.wall_time_s, 100 * rep.deviation.max_rel, 100 * rep.deviation.mean_rel,
          rep.deviation.bbox_diagonal_mm, o->output);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(30, register_deploy);

}  // namespace umbrella::cli
