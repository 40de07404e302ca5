// `umbrella-fab bench extremes` (extremes_study.hpp).
#include "umbrella/studies/extremes_study.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/extreme_cases.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::studies {

namespace {

std::string fmt(double v, int precision, bool scientific = false) {
  if (!std::isfinite(v)) return "non-finite";
  std::ostringstream os;
  if (scientific)
    os << std::scientific;
  else
    os << std::fixed;
  os << std::setprecision(precision) << v;
  return os.str();
}

nlohmann::json result_json(const design::ExtremeResult& r, const design::ExtremeCase& c) {
  return {{"case", r.name},
          {"description", r.description},
          {"outcome", design::to_string(r.outcome)},
          {"error_kind", r.error_kind},
          {"message", r.message},
          {"expected_to_converge", c.expect_convergence},
          {"umbrellas", r.umbrellas},
          {"dofs", r.dofs},
          {"newton_iterations", r.iterations},
          {"iteration_cap_per_round", c.options.newton.max_iterations},
          {"edges_per_segment", c.options.model.edges_per_segment},
          {"wall_time_s", bench_json_number(r.wall_time_s)},
          {"energy", bench_json_number(r.energy)},
          {"gradient_norm", bench_json_number(r.gradient_norm)},
          {"gradient_tolerance", c.options.newton.gradient_tolerance},
          {"deviation_max_rel", bench_json_number(r.deviation_max_rel)},
          {"sigma", {bench_json_number(r.sigma_min), bench_json_number(r.sigma_max)}},
          {"full_height_mm", {bench_json_number(r.height_min_mm), bench_json_number(r.height_max_mm)}},
          {"checks",
           {{"ok", r.checks.ok},
            {"finite", r.checks.finite},
            {"min_edge_ratio", bench_json_number(r.checks.min_edge_ratio)},
            {"max_edge_ratio", bench_json_number(r.checks.max_edge_ratio)},
            {"max_turning_angle_rad", bench_json_number(r.checks.max_turning_angle)},
            {"max_bound_violation_rad", bench_json_number(r.checks.max_bound_violation)},
            {"inverted_umbrellas", r.checks.inverted_umbrellas},
            {"min_plate_separation_mm", bench_json_number(r.checks.min_plate_separation_mm)},
            {"failures", r.checks.failures}}}};
}

std::string markdown(const std::vector<design::ExtremeResult>& results, int edges, int cap) {
  std::ostringstream md;
  md << "# Stability at the extremes\n\n"
     << "`umbrella-fab bench extremes`: every case either converges to a state that passes the physical "
        "checks (finite energy, |g| below the tolerance, no collapsed or folded rod edges, hinges within "
        "their bounds, no inverted or overlapping plates, finite deviation) or fails with a diagnosed "
        "error (an input error, a solver that stopped and says why, or a converged state that a named "
        "check rejects). "
     << edges << " edges per rod segment, at most " << cap
     << " Newton iterations per round (fewer where the case list says so), gradient tolerance 1e-8. Energy "
        "in "
        "normalised units (MPa x rest-diagonal^3); deviation = max distance to the target / target "
        "diagonal.\n\n"
     << "| case | umbrellas | DoFs | outcome | iterations | time (s) | energy | \\|g\\| | deviation max |\n"
     << "|---|---:|---:|---|---:|---:|---:|---:|---:|\n";
  for (const auto& r : results) {
    std::string outcome = design::to_string(r.outcome);
    if (!r.error_kind.empty()) outcome += " (" + r.error_kind + ")";
    const bool solved = r.error_kind.empty();  // an exception stops a case before any number exists
    md << "| " << r.name << " | " << r.umbrellas << " | " << r.dofs << " | " << outcome << " | "
       << r.iterations << " | " << fmt(r.wall_time_s, 1) << " | " << (solved ? fmt(r.energy, 4, true) : "-")
       << " | " << (solved ? fmt(r.gradient_norm, 1, true) : "-") << " | "
       << (solved ? fmt(100 * r.deviation_max_rel, 2) + " %" : "-") << " |\n";
  }
  md << "\n## Cases\n\n";
  for (const auto& r : results) {
    md << "- **" << r.name << "**: " << md_escape(r.description) << ". sigma " << fmt(r.sigma_min, 2)
       << " .. " << fmt(r.sigma_max, 2) << ", full heights " << fmt(r.height_min_mm, 1) << " .. "
       << fmt(r.height_max_mm, 1) << " mm";
    if (r.error_kind.empty())  // the checks ran on the final state
      md << "; min edge ratio " << fmt(r.checks.min_edge_ratio, 3) << ", hinge bound excursion "
         << fmt(r.checks.max_bound_violation, 3) << " rad, min plate separation "
         << fmt(r.checks.min_plate_separation_mm, 2) << " mm";
    if (r.iteration_cap != cap) md << "; at most " << r.iteration_cap << " iterations per round";
    md << ".";
    if (!r.message.empty()) md << " " << md_escape(r.message) << ".";
    md << "\n";
  }
  return md.str();
}

}  // namespace

StudyStatus run_extremes_study(const ExtremesStudyOptions& o) {
  auto cases = design::extreme_cases(!o.no_large, o.subdivisions, o.max_iterations);
  if (!o.only.empty()) {
    const std::vector<std::string>& names = o.only;
    for (const auto& n : names)
      if (std::none_of(cases.begin(), cases.end(), [&](const auto& c) { return c.name == n; }))
        throw InvalidInput(str_cat("--only: no case named \"", n, "\""));
    cases.erase(std::remove_if(cases.begin(), cases.end(),
                               [&](const auto& c) {
                                 return std::find(names.begin(), names.end(), c.name) == names.end();
                               }),
                cases.end());
  }
  std::filesystem::create_directories(o.out);
  std::vector<design::ExtremeResult> results;
  nlohmann::json list = nlohmann::json::array();
  int broken = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    spdlog::info("[{}/{}] {}: {}", i + 1, cases.size(), cases[i].name, cases[i].description);
    const design::ExtremeResult r = design::run_extreme_case(cases[i]);
    spdlog::info("  {} ({} umbrellas, {} DoFs, {} iterations, {:.1f} s){}", design::to_string(r.outcome),
                 r.umbrellas, r.dofs, r.iterations, r.wall_time_s, r.message.empty() ? "" : ": " + r.message);
    broken += r.outcome == design::ExtremeOutcome::Broken;
    results.push_back(r);
    list.push_back(result_json(r, cases[i]));
  }
  const nlohmann::json doc = {
      {"format", "umbrella-fab/bench-extremes"},
      {"version", 1},
      {"units", "mm"},
      {"energy_units", "MPa * (model length unit)^3; model length unit = rest bbox diagonal"},
      {"edges_per_segment", o.subdivisions},
      {"max_iterations_per_round", o.max_iterations},
      {"cases", list}};
  const std::string json_path = (std::filesystem::path(o.out) / "extremes.json").string();
  const std::string md_path = (std::filesystem::path(o.out) / "extremes.md").string();
  io::write_json(json_path, doc);
  const std::string md = markdown(results, o.subdivisions, o.max_iterations);
  core::write_file_atomically(md_path, [&](std::ostream& os) { os << md; });
  spdlog::info(
      "{} case(s): {} converged, {} diagnosed failure(s), {} broken -> {}, {}", results.size(),
      std::count_if(results.begin(), results.end(),
                    [](const auto& r) { return r.outcome == design::ExtremeOutcome::Converged; }),
      std::count_if(results.begin(), results.end(),
                    [](const auto& r) { return r.outcome == design::ExtremeOutcome::DiagnosedFailure; }),
      broken, md_path, json_path);
  return broken ? StudyStatus::NotConverged : StudyStatus::Ok;
}

}  // namespace umbrella::studies
