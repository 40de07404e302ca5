// `umbrella-fab bench validate` (validate_study.hpp).
#include "umbrella/studies/validate_study.hpp"

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/fab/scan/synthetic_scan.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/studies/scan_bench.hpp"

namespace umbrella::studies {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = ScanBenchRow::kNaN;

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(decimals) << v;
  return os.str();
}
std::string sci(double v) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::scientific << std::setprecision(1) << v;
  return os.str();
}
// "1 M", "100 k", "5 M" for the table's first column.
std::string size_label(std::size_t n) {
  if (n >= 1000000 && n % 100000 == 0) return bench_number(static_cast<double>(n) / 1e6, 4) + " M";
  if (n >= 1000 && n % 100 == 0) return bench_number(static_cast<double>(n) / 1e3, 4) + " k";
  return std::to_string(n);
}

double ratio(double a, double b) {
  return std::isfinite(a) && std::isfinite(b) && b > 0 ? a / b : kNaN;
}

// The grouped stages of the md table: read the scan, register, distances (+ statistics), coverage,
// write the outputs.
struct Groups {
  double read, registration, distances, coverage, write, total, per_point;
};
Groups groups(const ScanBenchRow& r) {
  if (!r.ok()) return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  return {r.read_seconds + r.target_read_seconds,
          r.stages.input + r.stages.target + r.registration_seconds(),
          r.stages.distances + r.stages.statistics,
          r.stages.coverage,
          r.write_seconds(),
          r.total_seconds,
          r.total_seconds / static_cast<double>(r.points)};
}

nlohmann::json row_json(const ScanBenchRow& r, const ScanBenchRow& base) {
  const Groups g = groups(r), b = groups(base);
  const auto& s = r.stages;
  return {{"target", r.target},
          {"points_requested", r.points_requested},
          {"points", r.points},
          {"inliers", r.inliers},
          {"outliers", r.outliers},
          {"ok", r.ok()},
          {"error", r.error},
          {"ply_bytes", r.ply_bytes},
          {"heatmap_bytes", r.heatmap_bytes},
          {"setup_seconds",
           {{"generate", bench_json_number(r.generate_seconds)},
            {"write_ply", bench_json_number(r.write_ply_seconds)}}},
          {"seconds",
           {{"read_scan", bench_json_number(r.read_seconds)},
            {"read_target", bench_json_number(r.target_read_seconds)},
            {"input_checks", bench_json_number(r.ok() ? s.input : kNaN)},
            {"target_tree", bench_json_number(r.ok() ? s.target : kNaN)},
            {"downsample", bench_json_number(r.ok() ? s.downsample : kNaN)},
            {"global_registration", bench_json_number(r.ok() ? s.global : kNaN)},
            {"icp", bench_json_number(r.ok() ? s.icp : kNaN)},
            {"registration", bench_json_number(r.ok() ? r.registration_seconds() : kNaN)},
            {"distances", bench_json_number(r.ok() ? s.distances : kNaN)},
            {"statistics", bench_json_number(r.ok() ? s.statistics : kNaN)},
            {"coverage", bench_json_number(r.ok() ? s.coverage : kNaN)},
            {"validate_scan", bench_json_number(r.validate_seconds)},
            {"report", bench_json_number(r.report_seconds)},
            {"heatmap", bench_json_number(r.heatmap_seconds)},
            {"histogram", bench_json_number(r.histogram_seconds)},
            {"total", bench_json_number(r.total_seconds)},
            {"total_cpu", bench_json_number(r.total_cpu_seconds)}}},
          {"points_per_second", bench_json_number(r.points_per_second)},
          {"distance_points_per_second", bench_json_number(r.distance_points_per_second)},
          {"ratios_to_first",
           {{"points", ratio(static_cast<double>(r.points), static_cast<double>(base.points))},
            {"total_time", bench_json_number(ratio(g.total, b.total))},
            {"time_per_point", bench_json_number(ratio(g.per_point, b.per_point))},
            {"read", bench_json_number(ratio(g.read, b.read))},
            {"registration", bench_json_number(ratio(g.registration, b.registration))},
            {"distances", bench_json_number(ratio(g.distances, b.distances))},
            {"coverage", bench_json_number(ratio(g.coverage, b.coverage))},
            {"write", bench_json_number(ratio(g.write, b.write))},
            {"case_peak_rss", bench_json_number(ratio(r.case_peak_rss_mb, base.case_peak_rss_mb))}}},
          {"memory_mib",
           {{"peak_rss_process", bench_json_number(r.peak_rss_mb)},
            {"peak_rss_case", bench_json_number(r.case_peak_rss_mb)},
            {"rss_before", bench_json_number(r.rss_before_mb)}}},
          {"accuracy",
           {{"true_scale", bench_json_number(r.true_scale)},
            {"scale", bench_json_number(r.scale)},
            {"scale_error", bench_json_number(r.scale_error)},
            {"rotation_error_deg", bench_json_number(r.rotation_error_deg)},
            {"pose_error_rel", bench_json_number(r.pose_error_rel)},
            {"rmse", bench_json_number(r.rmse_mm)},
            {"rmse_rel", bench_json_number(r.rmse_rel)},
            {"overlap", bench_json_number(r.overlap)},
            {"iterations", r.iterations},
            {"converged", r.converged},
            {"mean_deviation", bench_json_number(r.mean_deviation_mm)},
            {"true_mean_deviation", bench_json_number(r.true_mean_deviation_mm)},
            {"mean_deviation_error", bench_json_number(r.mean_deviation_error)},
            {"max_deviation", bench_json_number(r.max_deviation_mm)},
            {"p95_deviation", bench_json_number(r.p95_deviation_mm)},
            {"coverage", bench_json_number(r.coverage)},
            {"points_trimmed", r.points_trimmed},
            {"bbox_diagonal", bench_json_number(r.bbox_diagonal)}}}};
}

void write_reports(const std::string& out, const std::vector<ScanBenchRow>& rows,
                   const ScanBenchOptions& opt) {
  const ScanBenchRow& base = rows.front();
  const auto& rc = opt.recipe;
  std::ostringstream csv, md;
  csv << "# umbrella-fab bench validate; units: times s (wall clock, one thread, this process), memory MiB, "
         "lengths mm, *_rel fractions of the target bbox diagonal, errors: scale/true-1, degrees, "
         "mean/true-1; ratios: this row / first row\n"
      << "target,points,inliers,outliers,ok,read_s,read_target_s,input_checks_s,target_tree_s,downsample_s,"
         "global_s,icp_s,distances_s,statistics_s,coverage_s,validate_scan_s,report_s,heatmap_s,histogram_s,"
         "total_s,total_cpu_s,points_per_s,distance_points_per_s,total_ratio,per_point_ratio,peak_rss_"
         "process_mib,"
         "peak_rss_case_mib,rss_before_mib,true_scale,scale_error,rotation_error_deg,pose_error_rel,rmse_mm,"
         "rmse_rel,overlap,iterations,mean_deviation_mm,true_mean_deviation_mm,mean_deviation_error,"
         "coverage,points_trimmed,generate_s,write_ply_s,ply_bytes,heatmap_bytes,error\n";
  for (const auto& r : rows) {
    const Groups g = groups(r), b = groups(base);
    const auto& s = r.stages;
    const auto st = [&](double v) { return r.ok() ? bench_number(v, 6) : std::string("-"); };
    csv << csv_quote(r.target) << ',' << r.points << ',' << r.inliers << ',' << r.outliers << ','
        << (r.ok() ? 1 : 0) << ',' << bench_number(r.read_seconds, 6) << ','
        << bench_number(r.target_read_seconds, 6) << ',' << st(s.input) << ',' << st(s.target) << ','
        << st(s.downsample) << ',' << st(s.global) << ',' << st(s.icp) << ',' << st(s.distances) << ','
        << st(s.statistics) << ',' << st(s.coverage) << ',' << bench_number(r.validate_seconds, 6) << ','
        << bench_number(r.report_seconds, 6) << ',' << bench_number(r.heatmap_seconds, 6) << ','
        << bench_number(r.histogram_seconds, 6) << ',' << bench_number(r.total_seconds, 6) << ','
        << bench_number(r.total_cpu_seconds, 6) << ',' << bench_number(r.points_per_second, 6) << ','
        << bench_number(r.distance_points_per_second, 6) << ',' << bench_number(ratio(g.total, b.total), 6)
        << ',' << bench_number(ratio(g.per_point, b.per_point), 6) << ',' << bench_number(r.peak_rss_mb, 6)
        << ',' << bench_number(r.case_peak_rss_mb, 6) << ',' << bench_number(r.rss_before_mb, 6) << ','
        << bench_number(r.true_scale, 9) << ',' << bench_number(r.scale_error, 6) << ','
        << bench_number(r.rotation_error_deg, 6) << ',' << bench_number(r.pose_error_rel, 6) << ','
        << bench_number(r.rmse_mm, 6) << ',' << bench_number(r.rmse_rel, 6) << ','
        << bench_number(r.overlap, 6) << ',' << r.iterations << ',' << bench_number(r.mean_deviation_mm, 6)
        << ',' << bench_number(r.true_mean_deviation_mm, 6) << ',' << bench_number(r.mean_deviation_error, 6)
        << ',' << bench_number(r.coverage, 6) << ',' << r.points_trimmed << ','
        << bench_number(r.generate_seconds, 6) << ',' << bench_number(r.write_ply_seconds, 6) << ','
        << r.ply_bytes << ',' << r.heatmap_bytes << ',' << csv_quote(r.error) << '\n';
  }

  md << "# Scan validation benchmark: " << size_label(rows.front().points_requested) << " to "
     << size_label(rows.back().points_requested) << " points\n\n"
     << "`umbrella-fab bench validate` on " << md_escape(base.target) << " (bbox diagonal "
     << fixed(base.bbox_diagonal, 1) << " mm). Each scan is a `fab::synthetic_scan`: " << 100 * rc.coverage
     << " % of the surface, Gaussian noise σ = " << 100 * rc.noise_rel << " % of the diagonal, "
     << 100 * rc.outlier_share << " % outliers, a random similarity pose (scale " << rc.scale_min << ".."
     << rc.scale_max << " mm per scan unit), points shuffled; written once as a binary PLY (float x, y, z). "
     << "Then the code path of `validate scan.ply --target target.obj --report --heatmap --histogram` runs "
        "on the files, one thread, in this process, stages timed separately (wall clock, s): read = scan "
        "PLY + target OBJ; registration = input checks, target AABB tree, voxel downsampling to "
     << opt.validation.registration_points
     << " points, PCA candidates with coarse ICP, trimmed ICP refinement, final ICP stage on up to "
     << opt.validation.final_points
     << " scan points; distances = signed "
        "distance of every point to the target + statistics; coverage = target→scan coverage ("
     << opt.validation.coverage_samples
     << " samples); write = report JSON, heatmap PLY, histogram SVG; total = the whole path. "
        "Ratios: this row / the first row. Total CPU = user + system time over the path (below the wall "
        "time when other processes shared the cores). Peak RSS: this case's own peak (Linux VmHWM, reset "
        "before the "
        "path), MiB. Accuracy against the known truth: scale error = s/s_true − 1, rotation error = angle "
        "of R R_trueᵀ, RMSE = RMS distance of the final ICP stage's points, each capped at its outlier "
        "threshold (% of the diagonal), mean "
        "deviation error = reported mean |d| / true mean |noise| − 1.\n\n"
     << "| points | read (s) | registration (s) | distances (s) | coverage (s) | write (s) | total (s) | "
        "points/s | total × first | per point × first | peak RSS (MiB) | RMSE (% diag) | scale error | "
        "rotation error (°) | mean deviation error |\n"
     << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const Groups g = groups(r), b = groups(base);
    md << "| " << size_label(r.points_requested) << " | ";
    if (!r.ok()) {
      md << "failed: " << md_escape(r.error) << " | | | | | | | | | | | | | |\n";
      continue;
    }
    md << fixed(g.read, 2) << " | " << fixed(g.registration, 2) << " | " << fixed(g.distances, 2) << " | "
       << fixed(g.coverage, 2) << " | " << fixed(g.write, 2) << " | " << fixed(g.total, 2) << " | "
       << fixed(r.points_per_second, 0) << " | " << fixed(ratio(g.total, b.total), 2) << " | "
       << fixed(ratio(g.per_point, b.per_point), 2) << " | "
       << fixed(std::isfinite(r.case_peak_rss_mb) ? r.case_peak_rss_mb : r.peak_rss_mb, 0) << " | "
       << fixed(100 * r.rmse_rel, 3) << " | " << sci(r.scale_error) << " | " << fixed(r.rotation_error_deg, 3)
       << " | " << fixed(100 * r.mean_deviation_error, 2) << " % |\n";
  }
  md << "\n## Stages (s)\n\n"
     << "| points | read scan | read target | checks | AABB tree | downsample | global | ICP | distances | "
        "statistics | coverage | report | heatmap | histogram | total | total CPU | distances: points/s |\n"
     << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    if (!r.ok()) continue;
    const auto& s = r.stages;
    md << "| " << size_label(r.points_requested);
    for (double v : {r.read_seconds, r.target_read_seconds, s.input, s.target, s.downsample, s.global, s.icp,
                     s.distances, s.statistics, s.coverage, r.report_seconds, r.heatmap_seconds,
                     r.histogram_seconds, r.total_seconds, r.total_cpu_seconds})
      md << " | " << fixed(v, 3);
    md << " | " << fixed(r.distance_points_per_second, 0) << " |\n";
  }
  md << "\n## Scans, memory and accuracy\n\n"
     << "| points | inliers | outliers | trimmed | PLY (MB) | heatmap (MB) | generate (s) | write PLY (s) | "
        "RSS before (MiB) | peak RSS, case (MiB) | peak RSS, process (MiB) | true scale | pose error (% "
        "diag) | "
        "ICP iterations | overlap | mean deviation (mm) | truth (mm) | coverage |\n"
     << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows)
    md << "| " << size_label(r.points_requested) << " | " << r.inliers << " | " << r.outliers << " | "
       << r.points_trimmed << " | " << fixed(static_cast<double>(r.ply_bytes) / 1e6, 1) << " | "
       << fixed(static_cast<double>(r.heatmap_bytes) / 1e6, 1) << " | " << fixed(r.generate_seconds, 2)
       << " | " << fixed(r.write_ply_seconds, 2) << " | " << fixed(r.rss_before_mb, 0) << " | "
       << fixed(r.case_peak_rss_mb, 0) << " | " << fixed(r.peak_rss_mb, 0) << " | "
       << bench_number(r.true_scale, 4) << " | " << sci(100 * r.pose_error_rel) << " | " << r.iterations
       << (r.converged ? "" : " (not converged)") << " | " << fixed(100 * r.overlap, 1) << " % | "
       << fixed(r.mean_deviation_mm, 4) << " | " << fixed(r.true_mean_deviation_mm, 4) << " | "
       << fixed(100 * r.coverage, 1) << " % |\n";

  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : rows) list.push_back(row_json(r, base));
  const std::string stem = (fs::path(out) / "validate").string();
  core::write_file_atomically(stem + ".csv", [&](std::ostream& os) { os << csv.str(); });
  core::write_file_atomically(stem + ".md", [&](std::ostream& os) { os << md.str(); });
  io::write_json(stem + ".json", {{"format", "umbrella-fab/bench-validate"},
                                  {"version", 1},
                                  {"units",
                                   {{"length", "mm"},
                                    {"time", "s (wall clock, one thread)"},
                                    {"memory", "MiB"},
                                    {"*_rel", "fraction of the target bbox diagonal"},
                                    {"scale_error", "scale / true scale - 1"},
                                    {"rotation_error_deg", "degrees"},
                                    {"mean_deviation_error", "reported mean |d| / true mean |noise| - 1"},
                                    {"ratios_to_first", "this row / first row, same process"}}},
                                  {"recipe",
                                   {{"noise_rel", rc.noise_rel},
                                    {"outlier_share", rc.outlier_share},
                                    {"coverage", rc.coverage},
                                    {"scale_min", rc.scale_min},
                                    {"scale_max", rc.scale_max},
                                    {"seed", opt.seed}}},
                                  {"registration_points", opt.validation.registration_points},
                                  {"coverage_samples", opt.validation.coverage_samples},
                                  {"rows", list}});
  spdlog::info("wrote {}.csv/.md/.json", stem);
}

}  // namespace

StudyStatus run_validate_study(const ValidateStudyOptions& o, core::TriangleMesh target, std::string label) {
  UMBRELLA_REQUIRE(!o.sizes.empty(), "bench validate: no --sizes");
  std::vector<std::size_t> sizes = o.sizes;
  // Ascending, so that the process-wide peak RSS of a row is that of its own (largest) case.
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  if (target.empty()) {
    target = fab::analytic_saddle();
    label = "the analytic saddle of the tests (200 mm, 12 600 triangles)";
  }
  ScanBenchOptions opt;
  opt.seed = o.seed;
  opt.validation.registration_points = o.registration_points;
  opt.recipe.noise_rel = o.noise;
  opt.recipe.outlier_share = o.outliers;
  opt.recipe.coverage = o.coverage;
  opt.work_dir = o.work_dir;
  opt.keep_files = o.keep_files;
  opt.validate();
  fs::create_directories(o.out);

  std::vector<ScanBenchRow> rows;
  bool broken = false;
  for (std::size_t n : sizes) {
    spdlog::info("bench validate: {} points on {}", n, label);
    rows.push_back(bench_scan_validation(target, label, n, opt));
    const auto& r = rows.back();
    if (!r.ok()) {
      spdlog::warn("  failed: {}", r.error);
      broken = true;
      continue;
    }
    spdlog::info(
        "  total {:.2f} s ({:.3g} points/s): read {:.2f}, registration {:.2f}, distances {:.2f}, "
        "coverage "
        "{:.2f}, write {:.2f} s; peak RSS {:.0f} MiB; scale error {:.2e}, rotation error {:.3f} deg, "
        "mean deviation error {:.2f} %",
        r.total_seconds, r.points_per_second, r.read_seconds + r.target_read_seconds,
        r.stages.input + r.stages.target + r.registration_seconds(), r.stages.distances + r.stages.statistics,
        r.stages.coverage, r.write_seconds(),
        std::isfinite(r.case_peak_rss_mb) ? r.case_peak_rss_mb : r.peak_rss_mb, r.scale_error,
        r.rotation_error_deg, 100 * r.mean_deviation_error);
  }
  write_reports(o.out, rows, opt);
  return broken ? StudyStatus::Failed : StudyStatus::Ok;
}

}  // namespace umbrella::studies
