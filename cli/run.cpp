// umbrella-fab run: a target surface to a fabrication package in one command (see run.hpp).
#include "run.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "analysis_document.hpp"
#include "commands.hpp"
#include "deployed_input.hpp"
#include "progress.hpp"
#include "shared.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/flat_svg.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/fab/bed_layout.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/layout.hpp"
#include "umbrella/fab/parts.hpp"
#include "umbrella/fab/process_profile.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/io/step_solid.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli {

core::Design read_design_or_reference(const std::string& path) {
  const nlohmann::json j = nlohmann::json::parse(core::read_file_maybe_gzip(path), nullptr, false);
  if (!j.is_discarded() && j.is_object() && j.value("format", "") == "umbrella-fab/design")
    return core::read_design(path);
  return design::import_reference_file(path);  // the authors' format (it says what is missing)
}

}  // namespace umbrella::cli

namespace umbrella::cli::run {
namespace fs = std::filesystem;
using json = nlohmann::json;

nlohmann::json default_config() {
  return {
      {"format", "umbrella-fab/run-config"},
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
        {"quick_max_iterations", 15},
        {"algorithm", "lbfgs"},
        {"single_height", false},
        {"fit_weight", 1e6},
        {"energy_weight", 1.0},
        {"force_weight", 0.0},
        // Attraction continuation (optimize --attraction-schedule): one more optimisation stage
        // per weight, each from the previous stage's best heights; empty: one stage at 0.1.
        {"attraction_schedule", json::array()}}},
      {"analysis", {{"modes", 10}, {"path_intervals", 16}, {"quick_modes", 6}, {"quick_path_intervals", 8}}},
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

std::string RunPaths::path(const std::string& relative) const {
  return (fs::path(root) / relative).string();
}

namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Stage bookkeeping.

fs::file_time_type newest(const std::vector<std::string>& files) {
  fs::file_time_type t = fs::file_time_type::min();
  for (const auto& f : files) t = std::max(t, fs::last_write_time(f));
  return t;
}

struct Stage {
  std::string name;
  std::vector<std::string> inputs;   ///< absolute paths
  std::vector<std::string> outputs;  ///< relative to the output folder
  json settings;
  /// Returns "" or, for a stage whose result is information only, why it is incomplete (a
  /// preview that did not converge); throws when the stage failed.
  std::function<std::string()> body;
};

class StageRunner {
 public:
  StageRunner(RunPaths paths, bool force) : paths_(std::move(paths)), force_(force) {}

  StageRecord run(const Stage& s) {
    StageRecord rec;
    rec.name = s.name;
    rec.outputs = s.outputs;
    const auto t0 = Clock::now();
    if (!force_ && up_to_date(s)) {
      rec.skipped = true;
      rec.status = "up to date";
      spdlog::info("[{}] up to date, skipped (--force redoes it)", s.name);
      return rec;
    }
    std::error_code ec;
    fs::remove(stamp_path(s.name), ec);  // an interrupted stage must never look finished
    spdlog::info("[{}] running", s.name);
    try {
      rec.message = s.body();
      for (const auto& o : s.outputs)  // a stage that promised a file wrote it
        if (!fs::exists(paths_.path(o)))
          throw Error(str_cat("[", s.name, "] did not write ", paths_.path(o)));
      io::write_json(stamp_path(s.name),
                     {{"stage", s.name}, {"settings", s.settings}, {"outputs", s.outputs}});
      if (!rec.message.empty()) {
        rec.status = "not converged";
        spdlog::warn("[{}] {}; the run goes on", s.name, rec.message);
      }
    } catch (const std::exception& e) {
      rec.status = "failed";
      rec.message = e.what();
      rec.exit_code = exit_code_for(e);
      rec.error = std::current_exception();
    }
    rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return rec;
  }

 private:
  std::string stamp_path(const std::string& stage) const { return paths_.path(".stages/" + stage + ".json"); }

  bool up_to_date(const Stage& s) const {
    const std::string stamp = stamp_path(s.name);
    if (!fs::exists(stamp)) return false;
    json j;
    try {
      j = io::read_json(stamp);
    } catch (const std::exception&) {
      return false;
    }
    if (j.value("settings", json()) != s.settings || j.value("outputs", json()) != json(s.outputs))
      return false;
    std::vector<std::string> outs;
    for (const auto& o : s.outputs) {
      if (!fs::exists(paths_.path(o))) return false;
      outs.push_back(paths_.path(o));
    }
    outs.push_back(stamp);
    fs::file_time_type oldest_out = fs::file_time_type::max();
    for (const auto& o : outs) oldest_out = std::min(oldest_out, fs::last_write_time(o));
    return s.inputs.empty() || newest(s.inputs) <= oldest_out;
  }

  RunPaths paths_;
  bool force_;
};

// ---------------------------------------------------------------------------------------------
// Settings -> library options.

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

// Newton progress as a fraction: rounds of the weight continuation (plus the final check), and
// inside a round the decrease of log|g| towards the tolerance.
void attach_deploy_progress(simulate::DeploymentOptions& opt, Progress& bar) {
  const int rounds = static_cast<int>(opt.weights.size()) + (opt.final_check ? 1 : 0);
  const double tol = opt.newton.gradient_tolerance;
  auto state = std::make_shared<std::tuple<int, int, double>>(0, -1, 1.0);  // round, last it, g0
  opt.newton.on_iteration = [&bar, rounds, tol, state](int it, double U, double g) {
    auto& [round, last, g0] = *state;
    if (it <= last) ++round;  // a new round restarts the iteration count
    if (it == 0 || it <= last) g0 = std::max(g, tol * 10);
    last = it;
    const double inner = std::clamp(std::log(g0 / std::max(g, tol)) / std::log(g0 / tol), 0.0, 0.95);
    char detail[96];
    std::snprintf(detail, sizeof detail, "round %d/%d, Newton %d, E %.4e, |g| %.2e",
                  std::min(round + 1, rounds), rounds, it, U, g);
    // The first, softest round takes most of the Newton iterations (measured on the dome: about
    // two thirds), so it gets half of the bar; the others share the rest.
    const int r = std::min(round, rounds - 1);
    const double frac = rounds == 1 ? inner
                        : r == 0    ? 0.5 * inner
                                    : 0.5 + 0.5 * (r - 1 + inner) / (rounds - 1);
    bar.update(frac, detail);
  };
}

bool is_design_file(const std::string& path) {
  return ends_with(path, ".json") || ends_with(path, ".json.gz");
}

std::string rel(const std::string& stage_dir, const std::string& file) {
  return stage_dir + "/" + file;
}

std::string not_converged_message(const std::string& dir, const simulate::DeploymentReport& rep,
                                  const std::string& report_file) {
  return str_cat(dir, " deployment did not converge: ", rep.reason, " (|g| = ", rep.gradient_norm,
                 " after ", rep.newton_iterations, " Newton iterations; see ", report_file, ")");
}

// Writes a deployment's files: report.json, deployed.json (the state and its scene) and
// deployed.ply. A deployment that did not converge writes its report, then throws SolverError;
// with `unconverged_ok` (the preview) it writes the last state too, marked "converged": false,
// and returns the reason.
std::string write_deployment(const RunPaths& p, const std::string& dir, simulate::Model& model,
                             const simulate::DeploymentReport& rep, const simulate::DeploymentOptions& scene,
                             bool unconverged_ok) {
  const std::string report_file = p.path(rel(dir, "report.json"));
  io::write_json(report_file, simulate::deployment_report_to_json(rep));
  if (!rep.converged && !unconverged_ok) throw SolverError(not_converged_message(dir, rep, report_file));
  json state = simulate::deployed_state_to_json(model, scene);
  state["converged"] = rep.converged;
  io::write_json(p.path(rel(dir, "deployed.json")), state);
  io::write_triangle_mesh(p.path(rel(dir, "deployed.ply")), simulate::deployed_mesh(model));
  return rep.converged ? "" : str_cat("did not converge: ", rep.reason);
}

simulate::DeploymentReport deploy_with_progress(simulate::Model& model, simulate::DeploymentOptions opt,
                                                const std::string& stage) {
  Progress bar(stage);
  attach_deploy_progress(opt, bar);
  const simulate::DeploymentReport rep = simulate::deploy(model, opt);
  char detail[160];
  std::snprintf(detail, sizeof detail, "%s, %d Newton iterations, deviation max %.3f %% mean %.3f %%",
                rep.converged ? "converged" : "NOT converged", rep.newton_iterations,
                100 * rep.deviation.max_rel, 100 * rep.deviation.mean_rel);
  bar.finish(detail);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// The stages.

void stage_design(const RunPaths& p, const RunOptions& o, const json& c) {
  const std::string name = fs::path(o.input).stem().stem().string();
  if (is_design_file(o.input)) {
    core::Design d = read_design_or_reference(o.input);
    core::write_design(d, p.path("design/design.json"));
    io::write_json(p.path("design/summary.json"), {{"units", "mm"},
                                                   {"source", o.input},
                                                   {"umbrellas", d.umbrellas.size()},
                                                   {"joints", d.joints.size()},
                                                   {"segments", d.segments.size()},
                                                   {"note", "design read from a file; no flattening"}});
    return;
  }
  const json& dc = c["design"];
  const std::string units = dc["units"];
  const core::TriangleMesh target = io::read_triangle_mesh(o.input, io::units_to_mm(units));
  design::DesignResult r;
  try {
    r = design::design_from_target(target, design_options(dc, name));
  } catch (const GeometryError& e) {
    throw GeometryError(str_cat(o.input, ": ", e.what()));
  }
  r.design.source.file = fs::path(o.input).filename().string();
  for (const auto& w : r.report.warnings) spdlog::warn("[design] {}", w);
  core::write_design(r.design, p.path("design/design.json"));
  design::write_flat_svg(p.path("design/flat.svg"), r);
  io::write_json(p.path("design/summary.json"), design_summary_json(r));
  spdlog::info("[design] {} umbrellas, scale factors {:.3f}..{:.3f}", r.report.cells, r.report.sigma_min,
               r.report.sigma_max);
}

// The preview's settings: the deploy section with the preview's own Newton budget.
simulate::DeploymentOptions preview_options(const json& c) {
  simulate::DeploymentOptions opt = deployment_options(c["deploy"]);
  const int budget = c["preview"]["max_iterations"].get<int>();
  UMBRELLA_REQUIRE(budget >= 0, "preview.max_iterations must be >= 0 (0: deploy.max_iterations)");
  if (budget > 0) opt.newton.max_iterations = budget;
  return opt;
}

// The preview (`preview`) and the validation (`validate`) deployment; only the preview may end
// unconverged (it returns why).
std::string stage_deploy(const RunPaths& p, const std::string& design_file, const std::string& dir,
                         const simulate::DeploymentOptions& opt) {
  const core::Design d = core::read_design(design_file);
  simulate::Model model(d, opt.model);
  spdlog::info("[{}] {} umbrellas, {} DoFs", dir, d.umbrellas.size(), model.num_dofs());
  const simulate::DeploymentReport rep = deploy_with_progress(model, opt, dir);
  return write_deployment(p, dir, model, rep, opt, dir == "preview");
}

// The optimisation starts from the preview's equilibrium; when the preview did not converge,
// from a deployment of the initial design with the deploy settings.
simulate::Model optimisation_start(const RunPaths& p, const json& c, json& start) {
  const std::string preview = p.path("preview/deployed.json");
  if (io::read_json(preview).value("converged", true)) {
    start = "preview";
    return load_deployment(preview).model;
  }
  spdlog::warn(
      "[optimize] the preview did not converge: deploying the initial design with the deploy settings");
  const simulate::DeploymentOptions opt = deployment_options(c["deploy"]);
  simulate::Model model(core::read_design(p.path("design/design.json")), opt.model);
  const simulate::DeploymentReport rep = deploy_with_progress(model, opt, "optimize start");
  if (!rep.converged)
    throw SolverError(str_cat("the initial design does not deploy (", rep.reason,
                              ", |g| = ", rep.gradient_norm, "): no equilibrium to optimise from"));
  start = "initial design deployed with the deploy settings (the preview did not converge)";
  return model;
}

void stage_optimize(const RunPaths& p, const RunOptions& o, const json& c) {
  const json& oc = c["optimize"];
  const core::Design d = core::read_design(p.path("design/design.json"));
  json start;
  simulate::Model model = optimisation_start(p, c, start);
  design::OptimizationOptions opt;
  opt.fit_weight = oc["fit_weight"].get<double>();
  opt.energy_weight = oc["energy_weight"].get<double>();
  opt.force_weight = oc["force_weight"].get<double>();  // ι of D̂ (1e10: no plate in tension, §5.2.3)
  opt.single_height = oc["single_height"].get<bool>();
  opt.attraction_schedule = oc["attraction_schedule"].get<std::vector<double>>();
  opt.algorithm = design::optimization_algorithm_from_string(oc["algorithm"]);
  opt.max_iterations = oc[o.quick ? "quick_max_iterations" : "max_iterations"].get<int>();
  Progress bar("optimize");
  opt.on_iteration = [&bar, &opt](const design::IterationRecord& r) {
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "iteration %d/%d, J %.4e (energy %.3e + fit %.3e + force %.3e), deviation max %.3f %%",
                  r.iteration, opt.max_iterations, r.terms.total, r.terms.energy, r.terms.fit, r.terms.force,
                  100 * r.deviation_max_rel);
    bar.update(static_cast<double>(r.iteration) / opt.max_iterations, detail);
  };
  opt.validate();
  design::HeightOptimizer hopt(model, opt);
  const design::OptimizationReport rep = design::run_height_optimization(hopt, opt);
  bar.finish(
      str_cat("NLopt ", rep.status, ", ", rep.iterations, " iterations, ", rep.evaluations, " equilibria"));
  if (rep.rejected_evaluations > 0)
    spdlog::warn("[optimize] {} equilibrium solve(s) failed and were rejected (first: {})",
                 rep.rejected_evaluations,
                 rep.rejection_reasons.empty() ? "?" : rep.rejection_reasons.front());
  const core::Design out = design::design_with_heights(d, rep.top_mm, rep.bottom_mm);
  json j = {
      {"format", "umbrella-fab/optimize-report"},
      {"version", 1},
      {"units", "mm"},
      {"algorithm", oc["algorithm"]},
      {"objective", opt.force_weight > 0 ? "fit,energy,force" : "fit,energy"},
      {"weights", {{"fit", opt.fit_weight}, {"energy", opt.energy_weight}, {"force", opt.force_weight}}},
      {"single_height", opt.single_height},
      {"attraction_schedule", opt.attraction_schedule},
      {"max_iterations", opt.max_iterations},
      {"start", start}};
  j.update(design::optimization_report_to_json(rep));
  core::write_design(out, p.path("optimize/design.json"));
  io::write_json(p.path("optimize/report.json"), j);
}

void stage_analyze(const RunPaths& p, const RunOptions& o, const json& c) {
  const json& ac = c["analysis"];
  const int modes = ac[o.quick ? "quick_modes" : "modes"].get<int>();
  const int intervals = ac[o.quick ? "quick_path_intervals" : "path_intervals"].get<int>();
  UMBRELLA_REQUIRE(modes >= 1 && modes <= 200, "analysis.modes must be in 1..200");
  UMBRELLA_REQUIRE(intervals >= 2 && intervals <= 1000, "analysis.path_intervals must be in 2..1000");
  const std::string state = p.path("validate/deployed.json");
  LoadedDeployment d = load_deployment(state);
  const Equilibrium eq = require_equilibrium(d, state, "the analysis");
  Progress bar("analyze");
  const AnalysisDocument a = analyse_deployment(
      d, eq, modes, intervals, [&bar](double f, const std::string& what) { bar.update(f, what); });
  const std::string svg = simulate::deployment_path_svg(a.path);
  core::write_file_atomically(p.path("validate/path.svg"), [&](std::ostream& os) { os << svg; });
  io::write_json(p.path("validate/analysis.json"), a.report);
  bar.finish(str_cat(a.tensile_plates, " of ", a.forces.size(), " plates in tension; ", a.modes.rigid_modes,
                     " rigid modes, lowest non-rigid stiffness ", a.modes.lowest_nontrivial,
                     a.path.has_interior_barrier ? "; bistable" : ""));
}

std::vector<std::string> export_outputs(const fab::ProcessProfile& prof) {
  std::vector<std::string> out{"fab/umbrella.step", "fab/bom.csv", "fab/bom.json", "fab/export.json"};
  if (prof.process == fab::Process::Sls) {
    out.push_back("fab/umbrella.stl");
    out.push_back("fab/spacers.stl");
  }
  return out;
}

void stage_export(const RunPaths& p, const fab::ProcessProfile& prof) {
  io::silence_occt_messages();
  const core::Design d = core::read_design(p.path("optimize/design.json"));
  fab::ExportOptions ex;
  ex.step_path = p.path("fab/umbrella.step");
  ex.bom_csv_path = p.path("fab/bom.csv");
  if (prof.process == fab::Process::Sls) {
    ex.stl_path = p.path("fab/umbrella.stl");
    ex.spacers_stl_path = p.path("fab/spacers.stl");
  } else {
    ex.dxf_dir = p.path("fab/dxf");
  }
  Progress bar("export");
  bar.update(0.05, str_cat(d.umbrellas.size(), " umbrellas with ", prof.name));
  const fab::ExportReport rep = fab::export_design(d, prof, ex);
  io::write_json(p.path("fab/export.json"), rep.to_json());
  bar.finish(str_cat(rep.parts, " parts; design rules: ", rep.rules.checks.size(), " checks, ",
                     rep.rules.failures(), " failed"));
}

void stage_layout(const RunPaths& p, const fab::ProcessProfile& prof, const json& c) {
  const core::Design d = core::read_design(p.path("optimize/design.json"));
  const fab::PartSet parts = fab::build_parts(d, prof);
  const json& fc = c["fabrication"];
  if (prof.process == fab::Process::Cnc) {
    fab::LayoutOptions opt;
    const auto wh = fab::parse_dimensions(fc["sheet"], 2, "fabrication.sheet");
    opt.sheet_width_mm = wh[0];
    opt.sheet_height_mm = wh[1];
    opt.rotations_deg = fab::parse_rotations(fc["rotations"]);
    opt.validate();
    Progress bar("layout");
    bar.update(0.05, "nesting");
    fab::LayoutReport rep = fab::nest_cnc_sheets(parts, prof, opt);
    fab::write_layout(parts, prof, rep, p.path("layout"));
    bar.finish(str_cat(rep.sheets.size(), " sheet(s), utilisation ", 100 * rep.utilisation, " %"));
  } else {
    // SLS: copies of the one-piece print and its spacers packed in height bands of the build
    // volume (fab/bed_layout.hpp), re-checked by its validator.
    fab::BedOptions opt;
    const std::string bed = fc["bed"];
    if (!bed.empty()) {
      const auto whd = fab::parse_dimensions(bed, 3, "fabrication.bed");
      opt.width_mm = whd[0];
      opt.depth_mm = whd[1];
      opt.height_mm = whd[2];
    }
    opt.copies = fc["copies"].get<int>();
    UMBRELLA_REQUIRE(opt.copies >= 1 && opt.copies <= 1000, "fabrication.copies must be in 1..1000");
    opt.validate();
    Progress bar("layout");
    bar.update(0.05, str_cat("packing ", opt.copies, " cop", opt.copies == 1 ? "y" : "ies"));
    fab::BedLayout L = fab::arrange_sls_bed(parts, prof, opt);
    fab::write_bed_layout(parts, prof, L, p.path("layout"));
    bar.finish(str_cat(L.beds.size(), " bed(s), density ", 100 * L.density_used, " % of the used volume"));
  }
}

std::string layout_output(const fab::ProcessProfile& prof) {
  return prof.process == fab::Process::Cnc ? "layout/layout.json" : "layout/bed.json";
}

json stage_json(const StageRecord& r) {
  json j = {{"stage", r.name},
            {"skipped", r.skipped},
            {"status", r.status},
            {"seconds", r.seconds},
            {"outputs", r.outputs}};
  if (!r.message.empty()) j["message"] = r.message;
  if (r.status == "failed") j["exit_code"] = r.exit_code;
  return j;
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
       {"", "design", "preview", "optimize", "validate", "fab", "layout", "report", ".stages"})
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
  design::optimization_algorithm_from_string(c["optimize"]["algorithm"]);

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
             {"optimize/design.json", "optimize/report.json"},
             {{"optimize", c["optimize"]}, {"quick", o.quick}},
             done([&] { stage_optimize(p, o, c); })});
  const std::string optimized = p.path("optimize/design.json");
  run_stage({"validate", {optimized}, in_dir("validate", deploy_files), {{"deploy", c["deploy"]}}, done([&] {
               stage_deploy(p, optimized, "validate", deployment_options(c["deploy"]));
             })});
  run_stage({"analyze",
             {p.path("validate/deployed.json")},
             {"validate/analysis.json", "validate/path.svg"},
             {{"analysis", c["analysis"]}, {"quick", o.quick}},
             done([&] { stage_analyze(p, o, c); })});
  run_stage({"export", {optimized}, export_outputs(prof), {{"fabrication", c["fabrication"]}}, done([&] {
               stage_export(p, prof);
             })});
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
  json summary = {{"format", "umbrella-fab/run"},
                  {"version", 1},
                  {"units", "mm"},
                  {"input", in},
                  {"quick", o.quick},
                  {"process", prof.name},
                  {"deviation_initial", before},
                  {"deviation_optimized", after},
                  {"settings", c},
                  {"stages", json::array()}};
  for (const auto& r : records) summary["stages"].push_back(stage_json(r));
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
    std::string input, output, config, process, batch;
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
