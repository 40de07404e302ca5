// umbrella-fab run: a target surface to a fabrication package in one command (see run.hpp): the
// pipeline of stages and the subcommand. The settings are in run_config.cpp, the scheduling in
// run_scheduler.cpp, each stage in its run_stage_*.cpp and the page in run_report.cpp.
#include "run.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "progress.hpp"
#include "run_config.hpp"
#include "run_scheduler.hpp"
#include "run_stages.hpp"
#include "shared.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::cli::run {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

json plan_summary(const json& plan) {
  return {{"procedure", plan["procedure"]["name"]},
          {"reaches_target", plan["reaches_target"]},
          {"steps", plan["steps"].size()},
          {"supports", plan["supports"].size()},
          {"final_deviation", plan["final"]["deviation"]},
          {"target_deviation", plan["target"]["deviation"]},
          {"distance_to_target", plan["final"]["distance_to_target"]},
          {"file", "plan/plan.json"}};
}

json census_summary(const json& c) {
  return {{"multistable", c["multistable"]},
          {"equilibria", c["equilibria"].size()},
          {"target", c["target"]},
          {"file", "validate/equilibria.json"}};
}

json reachable_summary(const json& opt) {
  if (!opt.contains("reachable")) return json::object();
  const json& r = opt["reachable"];
  return {{"selected_round", r["selected_round"]},
          {"rounds", r["rounds"].size()},
          {"procedure", r["reachable"]["procedure"]},
          {"deviation", r["reachable"]["deviation"]},
          {"same_as_tracked", r["reachable"].value("same_as_tracked", false)},
          {"stop_reason", r["stop_reason"]},
          {"cost_deployments", r["cost"]["deployments"]},
          {"file", "optimize/report.json"}};
}

json deviation_figures(const std::string& report_json) {
  const json r = io::read_json(report_json);
  return r.value("deviation", json::object());
}

}  // namespace

int run_pipeline(const RunOptions& o) {
  const auto t0 = Clock::now();
  UMBRELLA_REQUIRE(!o.input.empty(), "run: no input");
  UMBRELLA_REQUIRE(fs::exists(o.input), o.input, ": no such file");
  UMBRELLA_REQUIRE(!o.output.empty(), "run: no output folder (-o)");
  RunPaths p{o.output};
  for (const char* sub :
       {"", "design", "preview", "optimize", "plan", "validate", "fab", "layout", "report", ".stages"})
    fs::create_directories(p.path(sub));
  const json& c = o.config;
  // Validate every section before the first long stage, so a typo costs nothing.
  if (!is_design_file(o.input)) design_options(c["design"], "check").validate();
  preview_options(c);
  const fab::ProcessProfile prof = fab::load_profile(c["fabrication"]["process"]);
  prof.validate();
  UMBRELLA_REQUIRE(c["optimize"]["max_iterations"].get<int>() >= 1 &&
                       c["optimize"]["quick_max_iterations"].get<int>() >= 1,
                   "optimize.max_iterations and optimize.quick_max_iterations must be >= 1");
  {
    const int its = c["optimize"]["equilibrium_iterations"].get<int>();
    UMBRELLA_REQUIRE(its >= 1 && its <= 100000,
                     "optimize.equilibrium_iterations must lie in [1, 100000], got ", its);
    const double step = c["optimize"]["max_height_step"].get<double>();
    UMBRELLA_REQUIRE(std::isfinite(step) && step >= 0 && step <= 100,
                     "optimize.max_height_step must lie in [0, 100] (0: no limit), got ", step);
  }
  design::optimization_algorithm_from_string(c["optimize"]["algorithm"]);
  parse_objective(c["optimize"]["objective"].get<std::string>());
  if (c["optimize"]["reachable"].get<bool>()) reachable_options(c["optimize"]);
  {
    design::OptimizationOptions fit_stage;  // the max-deviation stage's settings, as optimize checks them
    fit_stage.fit_power = c["optimize"]["fit_power"].get<double>();
    fit_stage.fit_power_weight = c["optimize"]["fit_power_weight"].get<double>();
    fit_stage.coarse_tolerance = c["optimize"]["coarse_tolerance"].get<double>();
    fit_stage.polish_iterations = c["optimize"]["polish_iterations"].get<int>();
    fit_stage.lead_in_window = c["optimize"]["lead_in_window"].get<int>();
    fit_stage.fit_power_window = c["optimize"]["fit_power_window"].get<int>();
    const int lead_in_subdivisions = c["optimize"]["lead_in_subdivisions"].get<int>();
    UMBRELLA_REQUIRE(lead_in_subdivisions == 0 || (lead_in_subdivisions >= 5 && lead_in_subdivisions <= 200),
                     "optimize.lead_in_subdivisions must be 0 (off) or lie in [5, 200], got ",
                     lead_in_subdivisions);
    UMBRELLA_REQUIRE(
        lead_in_subdivisions == 0 || fit_stage.fit_power != 2 || fit_stage.coarse_tolerance > 0,
        "optimize.lead_in_subdivisions needs a last stage on the full model: optimize.fit_power or "
        "optimize.coarse_tolerance");
    try {
      fit_stage.validate();
    } catch (const InvalidInput& e) {
      throw InvalidInput(
          str_cat("optimize.fit_power/fit_power_weight/lead_in_window/fit_power_window/coarse_tolerance/"
                  "polish_iterations: ",
                  e.what()));
    }
  }

  const std::string in = fs::absolute(o.input).string();
  StageRunner runner(p, o.force);
  std::vector<StageRecord> records;
  int exit_code = kOk;
  // After a failed stage the ones after it are not run: their inputs would be missing or wrong.
  auto run_stage = [&](Stage s) {
    if (exit_code != kOk) {
      StageRecord r;
      r.name = s.name;
      r.outputs = s.outputs;
      r.status = "not run";
      records.push_back(r);
      return;
    }
    records.push_back(runner.run(s));
    const StageRecord& r = records.back();
    if (r.status != "failed") return;
    // Without a design nothing ran that a report could show: the error is the run's, as before.
    if (r.name == "design") std::rethrow_exception(r.error);
    spdlog::error("[{}] failed: {}", r.name, r.message);
    exit_code = r.exit_code;
  };
  auto done = [](auto&& body) {
    return [body]() -> std::string {
      body();
      return "";
    };
  };
  const std::string design_json = p.path("design/design.json");
  const std::vector<std::string> design_outputs =
      is_design_file(o.input)
          ? std::vector<std::string>{"design/design.json", "design/summary.json"}
          : std::vector<std::string>{"design/design.json", "design/summary.json", "design/flat.svg"};
  run_stage({"design", {in}, design_outputs, {{"input", in}, {"design", c["design"]}}, done([&] {
               stage_design(p, o, c);
             })});
  const std::vector<std::string> deploy_files{"deployed.json", "report.json", "deployed.ply"};
  auto in_dir = [](const std::string& dir, const std::vector<std::string>& files) {
    std::vector<std::string> r;
    for (const auto& f : files) r.push_back(dir + "/" + f);
    return r;
  };
  run_stage({"preview",
             {design_json},
             in_dir("preview", deploy_files),
             {{"deploy", c["deploy"]}, {"preview", c["preview"]}},
             [&] { return stage_deploy(p, design_json, "preview", preview_options(c)); }});
  run_stage({"optimize",
             {design_json, p.path("preview/deployed.json")},
             {"optimize/design.json", "optimize/report.json", "optimize/released.json"},
             {{"optimize", c["optimize"]}, {"quick", o.quick}},
             done([&] { stage_optimize(p, o, c); })});
  const std::string optimized = p.path("optimize/design.json");
  run_stage({"plan",
             {p.path("optimize/released.json")},
             {"plan/plan.json", "plan/final.json", "plan/supports.csv"},
             {{"plan", c["plan"]}, {"deploy", c["deploy"]}, {"quick", o.quick}},
             [&] { return stage_plan(p, o, c); }});
  // The validation deploys by the plan (what a builder does). The stages after a failed one do
  // not run, so a validation always has the plan.
  const std::string plan_file = "plan/plan.json";
  run_stage({"validate",
             {optimized, p.path(plan_file)},
             in_dir("validate", deploy_files),
             {{"deploy", c["deploy"]}},
             done([&] { stage_validate(p, optimized, plan_file, deployment_options(c["deploy"])); })});
  run_stage({"analyze",
             {p.path("validate/deployed.json")},
             {"validate/analysis.json", "validate/path.svg", "validate/motion.json", "validate/spacers.json"},
             {{"analysis", c["analysis"]}, {"quick", o.quick}, {"process", c["fabrication"]["process"]}},
             done([&] { stage_analyze(p, o, c); })});
  run_stage({"export",
             {optimized, p.path(plan_file)},
             export_outputs(prof),
             {{"fabrication", c["fabrication"]}},
             done([&] { stage_export(p, prof, plan_file); })});
  run_stage({"layout", {optimized}, {layout_output(prof)}, {{"fabrication", c["fabrication"]}}, done([&] {
               stage_layout(p, prof, c);
             })});

  auto usable = [&](const std::string& stage) {
    for (const auto& r : records)
      if (r.name == stage) return r.usable();
    return false;
  };
  const json before = usable("preview") ? deviation_figures(p.path("preview/report.json")) : json::object();
  const json after = usable("validate") ? deviation_figures(p.path("validate/report.json")) : json::object();
  json summary = {
      {"format", "umbrella-fab/run"},
      {"version", 1},
      {"units", "mm"},
      {"input", in},
      {"quick", o.quick},
      {"process", prof.name},
      {"deviation_initial", before},
      {"deviation_optimized", after},
      // Which procedure the validated figure comes from (validate/report.json "procedure").
      {"deviation_optimized_procedure",
       usable("validate") ? validated_procedure(io::read_json(p.path("validate/report.json"))) : ""},
      {"objective", usable("optimize") ? io::read_json(p.path("optimize/report.json")).value("objective", "")
                                       : c["optimize"]["objective"].get<std::string>()},
      // The actuators replaced by the spacers that are built (validate/spacers.json).
      {"spacer_check", usable("analyze") ? io::read_json(p.path("validate/spacers.json")) : json::object()},
      // How a builder reaches the optimised equilibrium from the flat assembly (plan/plan.json).
      {"plan", usable("plan") ? plan_summary(io::read_json(p.path("plan/plan.json"))) : json::object()},
      // optimize.reachable: the state a builder reaches from rest, optimised (optimize/report.json).
      {"reachable", usable("optimize") ? reachable_summary(io::read_json(p.path("optimize/report.json")))
                                       : json::object()},
      // The census of the built design's equilibria from rest (validate/equilibria.json).
      {"equilibria", usable("analyze") && fs::exists(p.path("validate/equilibria.json"))
                         ? census_summary(io::read_json(p.path("validate/equilibria.json")))
                         : json::object()},
      {"settings", c},
      {"stages", json::array()}};
  for (const auto& r : records) summary["stages"].push_back(stage_json(r));
  if (optimized_worse_than_initial(summary))
    spdlog::warn(
        "the optimised design, deployed from rest, deviates more than the initial one ({:.3f} % against "
        "{:.3f} %): the state reached from rest is not the one the optimisation tracked (report.html says "
        "why; optimize.reachable optimises the state reached from rest)",
        100 * after["max_rel"].get<double>(), 100 * before["max_rel"].get<double>());
  // The report is written whatever happened before it; it is redone whenever a stage's status
  // changes (a failure, a preview that did not converge), not only when an input file does.
  std::vector<std::string> report_inputs;
  json incomplete = json::array();
  for (const auto& r : records) {
    if (r.usable())
      for (const auto& f : r.outputs) report_inputs.push_back(p.path(f));
    if (r.status != "ran" && r.status != "up to date") incomplete.push_back({r.name, r.status});
  }
  const bool report_forced = exit_code != kOk;
  StageRunner report_runner(p, o.force || report_forced);
  records.push_back(report_runner.run(
      {"report", report_inputs, {"report.html"}, {{"quick", o.quick}, {"incomplete", incomplete}}, done([&] {
         Progress bar("report");
         write_report(p, summary);
         bar.finish(p.path("report.html"));
       })}));
  if (records.back().status == "failed") {
    spdlog::error("[report] failed: {}", records.back().message);
    if (exit_code == kOk) exit_code = records.back().exit_code;
  }
  summary["stages"].push_back(stage_json(records.back()));
  summary["exit_code"] = exit_code;
  summary["wall_time_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
  io::write_json(p.path("run.json"), summary);
  if (usable("preview") && usable("validate"))
    spdlog::info(
        "deviation max (paper metric, % of the target diagonal): initial {:.3f} %{}, optimised {:.3f} %",
        100 * before.value("max_rel", 0.0),
        io::read_json(p.path("preview/report.json")).value("converged", false) ? "" : " (not converged)",
        100 * after.value("max_rel", 0.0));
  if (exit_code != kOk)
    spdlog::error("run stopped after a failed stage (exit code {}); what ran is in {}", exit_code,
                  p.path("report.html"));
  else
    spdlog::info("done in {}: {}", format_duration(summary["wall_time_s"].get<double>()),
                 p.path("report.html"));
  return exit_code;
}

namespace {

// "INPUT [OUTPUT]" per line; # comments and blank lines are skipped.
std::vector<std::pair<std::string, std::string>> read_batch(const std::string& file,
                                                            const std::string& out_root) {
  std::ifstream in(file);
  UMBRELLA_REQUIRE_AS(IoError, in.good(), file, ": cannot read the batch list");
  std::vector<std::pair<std::string, std::string>> jobs;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream is(line);
    std::string input, output, extra;
    if (!(is >> input)) continue;
    is >> output;
    UMBRELLA_REQUIRE(!(is >> extra), file, ":", n, ": expected INPUT [OUTPUT_DIR]");
    if (output.empty()) {
      UMBRELLA_REQUIRE(!out_root.empty(), file, ":", n, ": no output folder and no -o given");
      output = (fs::path(out_root) / fs::path(input).stem().stem()).string();
    }
    jobs.emplace_back(input, output);
  }
  UMBRELLA_REQUIRE(!jobs.empty(), file, ": no designs listed");
  return jobs;
}

void register_run(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, output, config, process, batch, objective;
    bool quick = false, force = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "run", "The whole job, from a target surface to files",
      "The whole job: target surface -> umbrella design -> preview deployment -> height optimisation -> "
      "validation (pinned, no attraction) -> stiffness and deployment-path analysis -> fabrication files -> "
      "layout -> report.html (self-contained). Each stage writes into a folder of OUT and is skipped when "
      "its "
      "outputs are newer than its inputs and its settings are unchanged, so an interrupted run resumes. "
      "Input: "
      "a target surface (OBJ, PLY, STL, OFF, glTF), a design .json or one of the authors' .json.gz designs.",
      "  umbrella-fab run samples/targets/hemisphere.obj -o out/dome --config samples/run/dome.json --quick\n"
      "  umbrella-fab run target.obj -o out/t --process cnc-pp-pmma\n"
      "  umbrella-fab run --batch designs.txt -o out/   # one line per design: INPUT [OUTPUT_DIR]\n");
  sub->add_option("input", o->input, "target surface or design file");
  sub->add_option("-o,--output", o->output, "output folder (with --batch: parent of the per-design folders)");
  sub->add_option("--config", o->config, "settings JSON (see samples/run/*.json; unknown keys are errors)");
  sub->add_option("--process", o->process, "process profile: sls-pa12 (default), cnc-pp-pmma or FILE.json");
  sub->add_option(
      "--objective", o->objective,
      "terms of the height optimisation, as optimize --objective (default fit,energy,force: no plate "
      "pair the spacers cannot hold; fit,energy for studies); overrides optimize.objective");
  sub->add_flag("--quick", o->quick, "fewer optimisation iterations, fewer modes and path samples");
  sub->add_flag("--force", o->force, "redo every stage even when its outputs are up to date");
  sub->add_option("--batch", o->batch, "run every design listed in FILE, one after another");
  sub->callback([o, &action] {
    action = [o] {
      json config = default_config();
      if (!o->config.empty()) {
        json user = io::read_json(o->config);
        UMBRELLA_REQUIRE(user.is_object(), o->config, ": expected a JSON object");
        UMBRELLA_REQUIRE(user.value("format", "umbrella-fab/run-config") == "umbrella-fab/run-config",
                         o->config, ": format must be umbrella-fab/run-config");
        config = merge_config(config, user, o->config);
      }
      if (!o->process.empty()) config["fabrication"]["process"] = o->process;
      if (!o->objective.empty()) config["optimize"]["objective"] = parse_objective(o->objective).str();
      if (o->batch.empty()) {
        UMBRELLA_REQUIRE(!o->input.empty(), "run: give a target surface or design (or --batch FILE)");
        UMBRELLA_REQUIRE(!o->output.empty(), "run: -o OUT is required");
        return run_pipeline({o->input, o->output, config, o->quick, o->force});
      }
      UMBRELLA_REQUIRE(o->input.empty(), "run: give either an input or --batch, not both");
      const auto jobs = read_batch(o->batch, o->output);
      int worst = kOk, failed = 0;
      for (std::size_t i = 0; i < jobs.size(); ++i) {
        spdlog::info("=== batch {}/{}: {} -> {}", i + 1, jobs.size(), jobs[i].first, jobs[i].second);
        int rc = kOk;
        try {
          rc = run_pipeline({jobs[i].first, jobs[i].second, config, o->quick, o->force});
        } catch (const SolverError& e) {
          spdlog::error("{}: {}", jobs[i].first, e.what());
          rc = kNotConverged;
        } catch (const InvalidInput& e) {
          spdlog::error("{}: {}", jobs[i].first, e.what());
          rc = kBadInput;
        } catch (const IoError& e) {
          spdlog::error("{}: {}", jobs[i].first, e.what());
          rc = kBadInput;
        }
        if (rc != kOk) ++failed;
        worst = std::max(worst, rc);
      }
      spdlog::info("batch: {} of {} designs finished, {} failed", jobs.size() - failed, jobs.size(), failed);
      return worst;
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(100, register_run);

}  // namespace umbrella::cli::run
