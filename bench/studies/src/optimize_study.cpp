// `umbrella-fab bench optimize` (optimize_study.hpp).
#include "umbrella/studies/optimize_study.hpp"

#include <spdlog/spdlog.h>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::studies {
namespace {

namespace fs = std::filesystem;

struct OptimizeConfig {
  std::string name;
  bool force = false;
  bool single_height = false;
  design::OptimizationAlgorithm algorithm = design::OptimizationAlgorithm::Lbfgs;
  const char* authors = "";  ///< the authors' figure for the dome, where the paper/logs give one
  double fit_weight = 1e6;   ///< β (the authors')
  double fit_power = 2;      ///< > 2: the max-deviation stage (OptimizationOptions::fit_power)
  double fit_power_weight = 1e8;
  double coarse_tolerance = 0;  ///< > 0: multi-fidelity (OptimizationOptions::coarse_tolerance)
  /// > 0: optimise on a cheaper rod model with this many edges per segment (deployed at it, inside
  /// the timed cost), validated from rest at the study's --subdivisions like every row.
  int subdivisions = 0;
  /// > 0: run_multilevel_optimization: the lead-in on this many edges per segment (the deployed
  /// state carried down), the final stage on the study's model (carried up).
  int lead_in_subdivisions = 0;
  /// Further attraction stages (OptimizationOptions::attraction_schedule) and the re-solves'
  /// iteration budget (0: the default, OptimizationOptions::default_equilibrium): the reference
  /// saddle's settings.
  std::vector<double> attraction_schedule = {};
  int equilibrium_iterations = 0;
  bool fixed_height_step = false;  ///< OptimizationOptions::adapt_height_step off
};

std::vector<OptimizeConfig> all_configs() {
  using A = design::OptimizationAlgorithm;
  std::vector<OptimizeConfig> configs = {
      {"fit+energy", false, false, A::Lbfgs, "13 s (Knitro)"},
      {"fit+energy+force", true, false, A::Lbfgs, "56 s (Knitro)"},
      {"fit+energy single-height", false, true, A::Lbfgs, ""},
      {"fit+energy+force single-height", true, true, A::Lbfgs, ""},
      {"fit+energy mma", false, false, A::Mma, ""},
      {"fit+energy slsqp", false, false, A::Slsqp, ""},
      {"fit+energy tnewton", false, false, A::TNewton, ""},
      {"fit+energy newton-cg", false, false, A::NewtonCg, "Knitro Newton-CG: 13 s"},
      // Issue 22's trade: β = 1e7 then the max-deviation stage (p = 12); the force term with
      // β = 4e6 (at the authors' 1e6 the force term keeps the fit at 1.2 %).
      {"fit+energy beta=1e7 + max-dev stage", false, false, A::Lbfgs, "", 1e7, 12, 1e9},
      {"fit+energy+force beta=4e6", true, false, A::Lbfgs, "", 4e6},
      // Multi-fidelity: the equilibria to |g| < 1e-5 first, then 3 iterations at 1e-8.
      {"fit+energy coarse 1e-5 + polish", false, false, A::Lbfgs, "", 1e6, 2, 1e8, 1e-5},
      {"fit+energy beta=1e7 + max-dev stage, coarse 1e-5", false, false, A::Lbfgs, "", 1e7, 12, 1e9, 1e-5},
      {"fit+energy coarse 1e-4 + polish", false, false, A::Lbfgs, "", 1e6, 2, 1e8, 1e-4},
      {"fit+energy beta=1e7 + max-dev stage, coarse 1e-4", false, false, A::Lbfgs, "", 1e7, 12, 1e9, 1e-4},
      // The cheap model: 5 edges per segment (the minimum), validated at the study's 10.
      {"fit+energy at 5 edges/segment", false, false, A::Lbfgs, "", 1e6, 2, 1e8, 0, 5},
      {"fit+energy at 5 edges/segment, coarse 1e-4", false, false, A::Lbfgs, "", 1e6, 2, 1e8, 1e-4, 5},
      // Every saving at once: the cheap model, coarse equilibria and the max-deviation stage.
      {"fit+energy beta=1e7 + max-dev stage at 5 edges/segment, coarse 1e-4", false, false, A::Lbfgs, "", 1e7,
       12, 1e9, 1e-4, 5},
      // The lead-in on the cheap model, the max-deviation stage on the full one (state transfers).
      {"fit+energy beta=1e7, lead-in at 5 edges/segment coarse 1e-4, max-dev stage at the study's", false,
       false, A::Lbfgs, "", 1e7, 12, 1e9, 1e-4, 0, 5},
      {"fit+energy, lead-in at 5 edges/segment coarse 1e-4, polish at the study's", false, false, A::Lbfgs,
       "", 1e6, 2, 1e8, 1e-4, 0, 5}};
  // The reference saddle's schedule (issue 22): attraction 1e-3, then 1e-5 and 1e-7, with 200 and
  // 400 Newton iterations per re-solve (400 let its creeping re-solves at 1e-5 converge), the
  // height-step limit adapted to failed re-solves (the default) and fixed; then 1e-5 alone.
  for (const int budget : {200, 400})
    for (const bool fixed : {false, true}) {
      OptimizeConfig c;
      c.name = str_cat("fit+energy, attraction 1e-5 then 1e-7, ", budget, " its per re-solve",
                       fixed ? ", fixed height step" : "");
      c.attraction_schedule = {1e-5, 1e-7};
      c.equilibrium_iterations = budget;
      c.fixed_height_step = fixed;
      configs.push_back(c);
    }
  OptimizeConfig at_1e5;
  at_1e5.name = "fit+energy, attraction 1e-5, 400 its per re-solve";
  at_1e5.attraction_schedule = {1e-5};
  at_1e5.equilibrium_iterations = 400;
  configs.push_back(at_1e5);
  return configs;
}

struct OptimizeRow {
  OptimizeConfig config;
  design::OptimizationReport report;
  bool validated = false;
  std::string validation_reason;
  double validated_max_rel = 0, validated_mean_rel = 0;
  design::PlateSummary plates;
  double setup_s = 0;       ///< the cheaper model's deployment (if any) and the optimiser's construction
  double total_s = 0;       ///< setup + run_height_optimization: the optimisation's whole cost
  double deployment_s = 0;  ///< the validation: the optimised design deployed from rest, same run
  /// The same two costs in CPU seconds of the process: with one thread they do not grow with the
  /// machine's load the way wall times do on a shared machine, so their ratio is the steadier one.
  double total_cpu_s = 0, deployment_cpu_s = 0;
  int deployment_newton_iterations = 0;
  design::EvaluationProfile profile;
  bool released = false;
  double released_max_rel = 0;
  design::PlateSummary released_plates;
  std::string error;
};

double cpu_seconds_since(std::clock_t c0) {
  return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

OptimizeRow run_config(const OptimizeConfig& c, const core::Design& d, const simulate::Model& deployed,
                       const simulate::DeploymentOptions& dep, int max_iterations, int convergence_window) {
  OptimizeRow row;
  row.config = c;
  design::OptimizationOptions opt;
  opt.force_weight = c.force ? 1e10 : 0.0;
  opt.fit_weight = c.fit_weight;
  opt.fit_power = c.fit_power;
  opt.fit_power_weight = c.fit_power_weight;
  opt.coarse_tolerance = c.coarse_tolerance;
  opt.single_height = c.single_height;
  opt.algorithm = c.algorithm;
  opt.max_iterations = max_iterations;
  opt.convergence.window = convergence_window;
  opt.lead_in_subdivisions = c.lead_in_subdivisions;
  opt.attraction_schedule = c.attraction_schedule;
  if (c.equilibrium_iterations > 0) opt.equilibrium.max_iterations = c.equilibrium_iterations;
  opt.adapt_height_step = !c.fixed_height_step;
  try {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    // The cheap model's own deployment is part of its cost.
    std::optional<simulate::Model> cheap;
    if (c.subdivisions > 0 && c.subdivisions != dep.model.edges_per_segment) {
      simulate::DeploymentOptions cheap_dep = dep;
      cheap_dep.model.edges_per_segment = c.subdivisions;
      cheap.emplace(d, cheap_dep.model);
      const simulate::DeploymentReport r = simulate::deploy(*cheap, cheap_dep);
      if (!r.converged)
        throw SolverError(str_cat("the design does not deploy at ", c.subdivisions, " edges: ", r.reason));
    }
    const double cheap_deployment_s = seconds_since(t0);
    std::unique_ptr<design::HeightOptimizer> owned;
    row.report = design::optimize_heights(cheap ? *cheap : deployed, opt, &owned);
    row.setup_s = cheap_deployment_s + row.report.setup_time_s;
    design::HeightOptimizer& hopt = *owned;
    row.total_s = seconds_since(t0);
    row.total_cpu_s = cpu_seconds_since(c0);
    row.profile = hopt.profile();
    simulate::Model rel = hopt.model();
    const simulate::DeploymentReport rr = design::release_validation(hopt, dep, &rel);
    row.released = rr.converged;
    row.released_max_rel = rr.deviation.max_rel;
    row.released_plates = design::summarize_plate_forces(simulate::plate_forces(rel));
    const core::Design out = design::design_with_heights(d, row.report.top_mm, row.report.bottom_mm);
    const auto t1 = Clock::now();
    const std::clock_t c1 = std::clock();
    simulate::Model check(out, dep.model);
    const simulate::DeploymentReport val = simulate::deploy(check, dep);
    row.deployment_s = seconds_since(t1);
    row.deployment_cpu_s = cpu_seconds_since(c1);
    row.validated = val.converged;
    row.validation_reason = val.reason;
    row.validated_max_rel = val.deviation.max_rel;
    row.validated_mean_rel = val.deviation.mean_rel;
    row.deployment_newton_iterations = val.newton_iterations;
    row.plates = design::summarize_plate_forces(simulate::plate_forces(check));
  } catch (const std::exception& e) {
    row.error = e.what();
  }
  return row;
}

// The speed/accuracy front of the fit + energy rows (issue 22: the user's trade): a row is on it
// when no other row is both cheaper (CPU, × deployment) and closer from rest. The force rows
// trade the fit for the plates' tension, so they are not compared with these.
std::vector<bool> speed_accuracy_front(const std::vector<OptimizeRow>& rows) {
  auto cost = [](const OptimizeRow& r) { return r.total_cpu_s / r.deployment_cpu_s; };
  auto comparable = [](const OptimizeRow& r) { return r.error.empty() && r.validated && !r.config.force; };
  std::vector<bool> on_front(rows.size(), false);
  for (std::size_t a = 0; a < rows.size(); ++a) {
    if (!comparable(rows[a])) continue;
    bool dominated = false;
    for (std::size_t b = 0; b < rows.size() && !dominated; ++b)
      dominated = b != a && comparable(rows[b]) && cost(rows[b]) <= cost(rows[a]) &&
                  rows[b].validated_max_rel <= rows[a].validated_max_rel &&
                  (cost(rows[b]) < cost(rows[a]) || rows[b].validated_max_rel < rows[a].validated_max_rel);
    on_front[a] = !dominated;
  }
  return on_front;
}

// The conditions of a measurement, for the report: UTC date, threads, 1-minute load average.
std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}
std::string threads_setting() {
  const char* v = std::getenv("OMP_NUM_THREADS");
  return v && *v ? v : "all cores (OMP_NUM_THREADS unset)";
}
double load_average() {
  double l[1] = {NAN};
  return getloadavg(l, 1) == 1 ? l[0] : NAN;
}

// Where the optimisation's time went, per evaluation (ms), from the optimizer's profile.
std::string profile_row(const std::string& name, const design::OptimizationReport& rep,
                        const design::EvaluationProfile& p) {
  const double n = std::max(1, p.evaluations);
  const double known =
      p.prediction_s + p.equilibrium_s + p.terms_s + p.factorization_s + p.adjoint_s + p.deviation_s;
  auto ms = [&](double s) { return bench_number(1e3 * s / n); };
  std::ostringstream os;
  os << "| " << name << " | " << p.evaluations << " | " << bench_number(1e3 * rep.wall_time_s / n) << " | "
     << ms(p.equilibrium_s) << " | " << bench_number(static_cast<double>(rep.newton_iterations) / n) << " | "
     << ms(p.prediction_s) << " | " << ms(p.terms_s) << " | " << ms(p.factorization_s) << " ("
     << p.factorizations << ", " << p.reused_factorizations << " reused, assembly " << ms(p.assembly_s)
     << ", metric " << ms(p.metric_s) << ", analysis " << ms(p.analysis_s) << ") | " << ms(p.adjoint_s)
     << " | " << ms(p.deviation_s) << " | " << ms(rep.wall_time_s - known) << " |\n";
  return os.str();
}

}  // namespace

StudyStatus run_optimize_study(const OptimizeStudyOptions& o, const core::Design& d) {
  std::vector<OptimizeConfig> configs;
  for (const auto& c : all_configs())
    if (o.only.empty() || std::find(o.only.begin(), o.only.end(), c.name) != o.only.end())
      configs.push_back(c);
  for (const auto& name : o.only) {
    bool known = false;
    for (const auto& c : all_configs()) known |= c.name == name;
    UMBRELLA_REQUIRE(known, "bench optimize: --only: unknown configuration \"", name, "\"");
  }
  fs::create_directories(o.out);
  const std::string started = utc_now();
  const double load_start = load_average();
  simulate::DeploymentOptions dep;
  dep.model.edges_per_segment = o.subdivisions;
  simulate::Model deployed(d, dep.model);
  const simulate::DeploymentReport before = simulate::deploy(deployed, dep);
  if (!before.converged) {
    spdlog::error("bench optimize: the input does not deploy: {}", before.reason);
    return StudyStatus::NotConverged;
  }
  const design::PlateSummary plates_before = design::summarize_plate_forces(simulate::plate_forces(deployed));
  spdlog::info("input: deviation max {:.4f} %, {} plates in tension", 100 * before.deviation.max_rel,
               plates_before.tensile_count);
  std::vector<OptimizeRow> rows;
  for (const auto& c : configs) {
    spdlog::info("bench optimize: {}", c.name);
    rows.push_back(run_config(c, d, deployed, dep, o.max_iterations, o.convergence_window));
    const auto& r = rows.back();
    if (!r.error.empty())
      spdlog::warn("  {} failed: {}", c.name, r.error);
    else
      spdlog::info(
          "  {}: {:.1f} s = {:.2f} deployments (CPU; one: {:.1f} s), {} iterations ({}), {} evaluations, "
          "validated max "
          "{:.4f} %, {} plates in tension",
          c.name, r.total_s, r.total_cpu_s / r.deployment_cpu_s, r.deployment_s, r.report.iterations,
          r.report.status, r.report.evaluations, 100 * r.validated_max_rel, r.plates.tensile_count);
  }
  const double t0 = rows.empty() || !rows.front().error.empty() ? NAN : rows.front().total_s;
  const double load_end = load_average();

  const std::vector<bool> on_front = speed_accuracy_front(rows);
  std::ostringstream csv, md;
  csv << "# umbrella-fab bench optimize; units: deviations relative to the target bounding-box diagonal, "
         "forces N, times s; time_ratio against the first row (same process)\n"
      << "config,algorithm,force_term,single_height,status,iterations,evaluations,rejected,failed_equilibria,"
         "step_limit_rejections,newton_iterations,setup_seconds,seconds,time_ratio,deployment_seconds,"
         "deployments,cpu_seconds,deployment_cpu_seconds,"
         "deployments_cpu,J_before,J_after,deviation_opt_max_"
         "rel,deviation_validated_max_"
         "rel,deviation_validated_mean_rel,tensile_plates,min_compressive_force_n,deviation_released_max_"
         "rel,"
         "tensile_plates_released,on_front,error\n";
  md << "# Design optimisation benchmark: " << fs::path(o.design).filename().string() << "\n\n"
     << d.umbrellas.size() << " umbrellas; input deviation max "
     << bench_number(100 * before.deviation.max_rel, 4) << " %, " << plates_before.tensile_count << " of "
     << 2 * d.umbrellas.size()
     << " plates in tension. Force term: ι = 1e10, automatic threshold. Validations: *released* = the "
        "attraction released from the optimised equilibrium, pinned (the authors' procedure); *from "
        "rest* = "
        "the optimised design deployed from its rest state with the defaults (final check pinned, no "
        "attraction). Time ratio against the first row. "
        "The authors' figures are for the dome on their machine (Knitro Newton-CG, 12 threads). "
        "Time: the optimiser's construction (setup: the re-solve in the optimisation scene) and its run. "
        "*× deployment*: that time over the time (wall, and CPU of the process, steadier under load) of the "
        "from-rest deployment of the same "
        "(optimised) design measured right after it in the same process, the figure that travels between "
        "machines.\n\n"
     << "Measured " << started << ", threads: " << threads_setting() << ", load average (1 min) "
     << bench_number(load_start) << " at the start, " << bench_number(load_end) << " at the end on "
     << std::thread::hardware_concurrency() << " cores. Stop: "
     << (o.convergence_window > 0
             ? str_cat("the convergence rule (window ", o.convergence_window, ", J < ",
                       100 * design::ConvergenceRule{}.objective_change, " %, best max deviation < ",
                       100 * design::ConvergenceRule{}.deviation_change, " %), ")
             : std::string("convergence rule off, "))
     << "cap " << o.max_iterations << " accepted iterations.\n\n"
     << "| configuration | status | its | evals (rejected: failed re-solves + beyond the step limit) | "
        "Newton its | time (s) (of it setup) | × first | deployment "
        "(s) | × "
        "deployment (wall / CPU) | J after | max dev "
        "(released) | max dev (from rest) | plates in tension (released / from rest) | front | authors "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const OptimizeRow& r = rows[i];
    const auto& c = r.config;
    const auto& rep = r.report;
    const bool ok = r.error.empty();
    csv << csv_quote(c.name) << ',' << design::to_string(c.algorithm) << ',' << (c.force ? 1 : 0) << ','
        << (c.single_height ? 1 : 0) << ',' << rep.status << ',' << rep.iterations << ',' << rep.evaluations
        << ',' << rep.rejected_evaluations << ',' << rep.failed_equilibria << ',' << rep.step_limit_rejections
        << ',' << rep.newton_iterations << ',' << r.setup_s << ',' << r.total_s << ',' << r.total_s / t0
        << ',' << r.deployment_s << ',' << r.total_s / r.deployment_s << ',' << r.total_cpu_s << ','
        << r.deployment_cpu_s << ',' << r.total_cpu_s / r.deployment_cpu_s << ',' << rep.before.total << ','
        << rep.after.total << ',' << rep.deviation_after.max_rel << ',' << r.validated_max_rel << ','
        << r.validated_mean_rel << ',' << r.plates.tensile_count << ',' << r.plates.min_compressive_force
        << ',' << r.released_max_rel << ',' << r.released_plates.tensile_count << ',' << (on_front[i] ? 1 : 0)
        << ',' << csv_quote(r.error) << '\n';
    if (ok)
      md << "| " << c.name << " | " << rep.status << " | " << rep.iterations << " | " << rep.evaluations
         << " (" << rep.failed_equilibria << " + " << rep.step_limit_rejections << ")"
         << " | " << rep.newton_iterations << " | " << bench_number(r.total_s) << " ("
         << bench_number(r.setup_s, 2) << ") | " << bench_number(r.total_s / t0) << " | "
         << bench_number(r.deployment_s) << " | " << bench_number(r.total_s / r.deployment_s) << " / "
         << bench_number(r.total_cpu_s / r.deployment_cpu_s) << " | " << bench_number(rep.after.total, 4)
         << " | " << (r.released ? bench_number(100 * r.released_max_rel, 4) + " %" : "not converged")
         << " | " << (r.validated ? bench_number(100 * r.validated_max_rel, 4) + " %" : "not converged")
         << " | " << r.released_plates.tensile_count << " / " << r.plates.tensile_count << " | "
         << (on_front[i] ? "yes" : "") << " | " << c.authors << " |\n";
    else
      md << "| " << c.name << " | error: " << md_escape(r.error) << " | | | | | | | | | | | | | " << c.authors
         << " |\n";
    list.push_back(
        {{"config", c.name},
         {"algorithm", design::to_string(c.algorithm)},
         {"force_term", c.force},
         {"single_height", c.single_height},
         {"optimised_at_edges_per_segment",
          c.subdivisions > 0 ? c.subdivisions : dep.model.edges_per_segment},
         {"lead_in_at_edges_per_segment", c.lead_in_subdivisions},
         {"on_speed_accuracy_front", on_front[i]},
         {"error", r.error},
         {"report", ok ? design::optimization_report_to_json(rep) : nlohmann::json(nullptr)},
         {"time_ratio", ok && std::isfinite(t0) ? nlohmann::json(r.total_s / t0) : nlohmann::json(nullptr)},
         {"setup_s", r.setup_s},
         {"optimization_s", r.total_s},
         {"deployment_s", r.deployment_s},
         {"optimization_cpu_s", r.total_cpu_s},
         {"deployment_cpu_s", r.deployment_cpu_s},
         {"deployments_cpu",
          ok ? bench_json_number(r.total_cpu_s / r.deployment_cpu_s) : nlohmann::json(nullptr)},
         {"deployments", ok ? bench_json_number(r.total_s / r.deployment_s) : nlohmann::json(nullptr)},
         {"deployment_newton_iterations", r.deployment_newton_iterations},
         {"profile",
          {{"evaluations", r.profile.evaluations},
           {"gradients", r.profile.gradients},
           {"factorizations", r.profile.factorizations},
           {"reused_factorizations", r.profile.reused_factorizations},
           {"analyses", r.profile.analyses},
           {"prediction_s", r.profile.prediction_s},
           {"equilibrium_s", r.profile.equilibrium_s},
           {"terms_s", r.profile.terms_s},
           {"deviation_s", r.profile.deviation_s},
           {"analysis_s", r.profile.analysis_s},
           {"factorization_s", r.profile.factorization_s},
           {"adjoint_s", r.profile.adjoint_s}}},
         {"validation",
          {{"converged", r.validated},
           {"reason", r.validation_reason},
           {"max_rel", r.validated_max_rel},
           {"mean_rel", r.validated_mean_rel}}},
         {"release_validation",
          {{"converged", r.released},
           {"max_rel", r.released_max_rel},
           {"tensile_plates", r.released_plates.tensile_count},
           {"min_compressive_force", r.released_plates.min_compressive_force}}},
         {"plates",
          {{"tensile_count", r.plates.tensile_count},
           {"min_compressive_force", r.plates.min_compressive_force},
           {"force_units", "N"}}},
         {"authors", c.authors}});
  }
  md << "\n## Where the time goes (ms per evaluation)\n\nOne evaluation = the first-order prediction of the "
        "equilibrium, the Newton re-solve, the objective terms; an accepted one also the adjoint gradient, "
        "which "
        "factorises the equilibrium Hessian (shared with the next prediction) and solves with it. *other*: "
        "NLopt, "
        "the best-state bookkeeping, the final re-solve.\n\n"
     << "| configuration | evals | total | equilibrium | Newton its | prediction | terms | factorisation "
        "(count, Newton factors reused, of it: Hessian assembly, mass metric, symbolic analysis) | adjoint | "
        "deviation | other "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows)
    if (r.error.empty()) md << profile_row(r.config.name, r.report, r.profile);
  const std::string base = (fs::path(o.out) / "optimize").string();
  core::write_file_atomically(base + ".csv", [&](std::ostream& os) { os << csv.str(); });
  core::write_file_atomically(base + ".md", [&](std::ostream& os) { os << md.str(); });
  io::write_json(base + ".json", {{"format", "umbrella-fab/bench-optimize"},
                                  {"version", 1},
                                  {"units", "mm"},
                                  {"design", o.design},
                                  {"umbrellas", d.umbrellas.size()},
                                  {"measured", started},
                                  {"threads", threads_setting()},
                                  {"load_average_start", bench_json_number(load_start)},
                                  {"load_average_end", bench_json_number(load_end)},
                                  {"input_deviation_max_rel", before.deviation.max_rel},
                                  {"input_tensile_plates", plates_before.tensile_count},
                                  {"rows", list}});
  spdlog::info("wrote {}.csv/.md/.json", base);
  for (const auto& r : rows)
    if (!r.error.empty()) return StudyStatus::NotConverged;
  return StudyStatus::Ok;
}

// The configurations of the optimisation front: two heights, fit + energy, L-BFGS.
static bool on_optimization_front(const OptimizeConfig& c) {
  return !c.force && !c.single_height && c.algorithm == design::OptimizationAlgorithm::Lbfgs;
}

std::vector<OptimizationFrontPoint> optimization_front(const core::Design& d, int subdivisions,
                                                       const std::vector<std::string>& only) {
  for (const auto& name : only) {
    bool known = false;
    for (const auto& c : all_configs()) known |= c.name == name && on_optimization_front(c);
    UMBRELLA_REQUIRE(known, "optimisation front: unknown configuration \"", name,
                     "\" (the fit + energy L-BFGS configurations of bench optimize)");
  }
  simulate::DeploymentOptions dep;
  dep.model.edges_per_segment = subdivisions;
  simulate::Model deployed(d, dep.model);
  const simulate::DeploymentReport before = simulate::deploy(deployed, dep);
  if (!before.converged)
    throw SolverError(str_cat("optimisation front: the input does not deploy: ", before.reason));
  std::vector<OptimizeRow> rows;
  for (const auto& c : all_configs()) {
    if (!on_optimization_front(c)) continue;
    if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
    spdlog::info("optimisation front: {}", c.name);
    rows.push_back(run_config(c, d, deployed, dep, 100, design::ConvergenceRule{}.window));
  }
  const std::vector<bool> on_front = speed_accuracy_front(rows);
  std::vector<OptimizationFrontPoint> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const OptimizeRow& r = rows[i];
    OptimizationFrontPoint p;
    p.config = r.config.name;
    p.error = r.error;
    p.validated = r.error.empty() && r.validated;
    p.iterations = r.report.iterations;
    p.seconds = r.total_s;
    p.deployments = r.deployment_cpu_s > 0 ? r.total_cpu_s / r.deployment_cpu_s : NAN;
    p.deviation_from_rest = r.validated_max_rel;
    p.on_front = on_front[i];
    out.push_back(p);
  }
  return out;
}

}  // namespace umbrella::studies
