// `umbrella-fab bench optimize` (optimize_study.hpp).
#include "umbrella/studies/optimize_study.hpp"

#include <spdlog/spdlog.h>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <sstream>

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
};

std::vector<OptimizeConfig> all_configs() {
  using A = design::OptimizationAlgorithm;
  return {{"fit+energy", false, false, A::Lbfgs, "13 s (Knitro)"},
          {"fit+energy+force", true, false, A::Lbfgs, "56 s (Knitro)"},
          {"fit+energy single-height", false, true, A::Lbfgs, ""},
          {"fit+energy+force single-height", true, true, A::Lbfgs, ""},
          {"fit+energy mma", false, false, A::Mma, ""},
          {"fit+energy slsqp", false, false, A::Slsqp, ""},
          {"fit+energy tnewton", false, false, A::TNewton, ""},
          {"fit+energy newton-cg", false, false, A::NewtonCg, "Knitro Newton-CG: 13 s"}};
}

struct OptimizeRow {
  OptimizeConfig config;
  design::OptimizationReport report;
  bool validated = false;
  std::string validation_reason;
  double validated_max_rel = 0, validated_mean_rel = 0;
  design::PlateSummary plates;
  bool released = false;
  double released_max_rel = 0;
  design::PlateSummary released_plates;
  std::string error;
};

OptimizeRow run_config(const OptimizeConfig& c, const core::Design& d, const simulate::Model& deployed,
                       const simulate::DeploymentOptions& dep, int max_iterations) {
  OptimizeRow row;
  row.config = c;
  design::OptimizationOptions opt;
  opt.force_weight = c.force ? 1e10 : 0.0;
  opt.single_height = c.single_height;
  opt.algorithm = c.algorithm;
  opt.max_iterations = max_iterations;
  try {
    design::HeightOptimizer hopt(deployed, opt);
    row.report = design::run_height_optimization(hopt, opt);
    simulate::Model rel = hopt.model();
    const simulate::DeploymentReport rr = design::release_validation(hopt, dep, &rel);
    row.released = rr.converged;
    row.released_max_rel = rr.deviation.max_rel;
    row.released_plates = design::summarize_plate_forces(simulate::plate_forces(rel));
    const core::Design out = design::design_with_heights(d, row.report.top_mm, row.report.bottom_mm);
    simulate::Model check(out, dep.model);
    const simulate::DeploymentReport val = simulate::deploy(check, dep);
    row.validated = val.converged;
    row.validation_reason = val.reason;
    row.validated_max_rel = val.deviation.max_rel;
    row.validated_mean_rel = val.deviation.mean_rel;
    row.plates = design::summarize_plate_forces(simulate::plate_forces(check));
  } catch (const std::exception& e) {
    row.error = e.what();
  }
  return row;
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
    rows.push_back(run_config(c, d, deployed, dep, o.max_iterations));
    const auto& r = rows.back();
    if (!r.error.empty())
      spdlog::warn("  {} failed: {}", c.name, r.error);
    else
      spdlog::info(
          "  {}: {:.1f} s, {} iterations, {} evaluations, validated max {:.4f} %, {} plates in tension",
          c.name, r.report.wall_time_s, r.report.iterations, r.report.evaluations, 100 * r.validated_max_rel,
          r.plates.tensile_count);
  }
  const double t0 = rows.empty() || !rows.front().error.empty() ? NAN : rows.front().report.wall_time_s;

  std::ostringstream csv, md;
  csv << "# umbrella-fab bench optimize; units: deviations relative to the target bounding-box diagonal, "
         "forces N, times s; time_ratio against the first row (same process)\n"
      << "config,algorithm,force_term,single_height,status,iterations,evaluations,rejected,newton_"
         "iterations,seconds,time_ratio,J_before,J_after,deviation_opt_max_rel,deviation_validated_max_"
         "rel,deviation_validated_mean_rel,tensile_plates,min_compressive_force_n,deviation_released_max_"
         "rel,"
         "tensile_plates_released,error\n";
  md << "# Design optimisation benchmark: " << fs::path(o.design).filename().string() << "\n\n"
     << d.umbrellas.size() << " umbrellas; input deviation max "
     << bench_number(100 * before.deviation.max_rel, 4) << " %, " << plates_before.tensile_count << " of "
     << 2 * d.umbrellas.size()
     << " plates in tension. Force term: ι = 1e10, automatic threshold. Validations: *released* = the "
        "attraction released from the optimised equilibrium, pinned (the authors' procedure); *from "
        "rest* = "
        "the optimised design deployed from its rest state with the defaults (final check pinned, no "
        "attraction). Time ratio against the first row. "
        "The authors' figures are for the dome on their machine (Knitro Newton-CG, 12 threads).\n\n"
     << "| configuration | status | its | evals | Newton its | time (s) | × first | J after | max dev "
        "(released) | max dev (from rest) | plates in tension (released / from rest) | authors "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : rows) {
    const auto& c = r.config;
    const auto& rep = r.report;
    const bool ok = r.error.empty();
    csv << csv_quote(c.name) << ',' << design::to_string(c.algorithm) << ',' << (c.force ? 1 : 0) << ','
        << (c.single_height ? 1 : 0) << ',' << rep.status << ',' << rep.iterations << ',' << rep.evaluations
        << ',' << rep.rejected_evaluations << ',' << rep.newton_iterations << ',' << rep.wall_time_s << ','
        << rep.wall_time_s / t0 << ',' << rep.before.total << ',' << rep.after.total << ','
        << rep.deviation_after.max_rel << ',' << r.validated_max_rel << ',' << r.validated_mean_rel << ','
        << r.plates.tensile_count << ',' << r.plates.min_compressive_force << ',' << r.released_max_rel << ','
        << r.released_plates.tensile_count << ',' << csv_quote(r.error) << '\n';
    if (ok)
      md << "| " << c.name << " | " << rep.status << " | " << rep.iterations << " | " << rep.evaluations
         << " | " << rep.newton_iterations << " | " << bench_number(rep.wall_time_s) << " | "
         << bench_number(rep.wall_time_s / t0) << " | " << bench_number(rep.after.total, 4) << " | "
         << (r.released ? bench_number(100 * r.released_max_rel, 4) + " %" : "not converged") << " | "
         << (r.validated ? bench_number(100 * r.validated_max_rel, 4) + " %" : "not converged") << " | "
         << r.released_plates.tensile_count << " / " << r.plates.tensile_count << " | " << c.authors
         << " |\n";
    else
      md << "| " << c.name << " | error: " << md_escape(r.error) << " | | | | | | | | | | " << c.authors
         << " |\n";
    list.push_back({{"config", c.name},
                    {"algorithm", design::to_string(c.algorithm)},
                    {"force_term", c.force},
                    {"single_height", c.single_height},
                    {"error", r.error},
                    {"report", ok ? design::optimization_report_to_json(rep) : nlohmann::json(nullptr)},
                    {"time_ratio", ok && std::isfinite(t0) ? nlohmann::json(rep.wall_time_s / t0)
                                                           : nlohmann::json(nullptr)},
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
  const std::string base = (fs::path(o.out) / "optimize").string();
  core::write_file_atomically(base + ".csv", [&](std::ostream& os) { os << csv.str(); });
  core::write_file_atomically(base + ".md", [&](std::ostream& os) { os << md.str(); });
  io::write_json(base + ".json", {{"format", "umbrella-fab/bench-optimize"},
                                  {"version", 1},
                                  {"units", "mm"},
                                  {"design", o.design},
                                  {"umbrellas", d.umbrellas.size()},
                                  {"input_deviation_max_rel", before.deviation.max_rel},
                                  {"input_tensile_plates", plates_before.tensile_count},
                                  {"rows", list}});
  spdlog::info("wrote {}.csv/.md/.json", base);
  for (const auto& r : rows)
    if (!r.error.empty()) return StudyStatus::NotConverged;
  return StudyStatus::Ok;
}

}  // namespace umbrella::studies
