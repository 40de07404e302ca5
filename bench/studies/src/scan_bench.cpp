// `bench validate` core (issue #8): one scan size through the `validate` code path, timed by stage.
// See scan_bench.hpp for the definitions of the reported figures.
#include "umbrella/studies/scan_bench.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/io/point_cloud_io.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

using fab::rotation_angle_deg;
using fab::ScanValidationReport;
using fab::Similarity;
using fab::SyntheticScan;
using fab::SyntheticScanRecipe;

namespace {
namespace fs = std::filesystem;
// Peak resident set size of the process so far, MiB (Linux and BSD report ru_maxrss in KiB).
double getrusage_peak_mb() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return ScanBenchRow::kNaN;
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// CPU time (user + system) of the process so far, s.
double cpu_seconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return ScanBenchRow::kNaN;
  const auto s = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return s(u.ru_utime) + s(u.ru_stime);
}

// A "VmHWM:"/"VmRSS:" line of /proc/self/status, MiB; NaN when there is none (not Linux).
double proc_status_mb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size(), key) == 0) {
      try {
        return std::stod(line.substr(key.size())) / 1024.0;  // "VmHWM:   123456 kB"
      } catch (const std::exception&) {
        return ScanBenchRow::kNaN;
      }
    }
  return ScanBenchRow::kNaN;
}

// Resets the process's peak RSS to its current RSS (Linux ≥ 4.0: "5" to /proc/self/clear_refs), so
// that VmHWM afterwards is the peak of what follows. Freed heap is first given back to the system
// where the C library allows it, so the generator's buffers do not count.
bool reset_peak_rss() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5" << std::flush;
  return static_cast<bool>(f);
}

// The scan as photogrammetry tools export it: binary little-endian PLY, float x, y, z (scan units).
void write_scan_ply(const std::string& path, const std::vector<core::Vec3>& pts) {
  core::write_file_atomically(path, [&](std::ostream& os) {
    os << "ply\nformat binary_little_endian 1.0\ncomment umbrella-fab bench validate: synthetic scan "
          "(scan units)\nelement vertex "
       << pts.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    std::vector<float> buf;
    constexpr std::size_t kChunk = 1 << 16;
    buf.reserve(3 * kChunk);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      for (int k = 0; k < 3; ++k) buf.push_back(static_cast<float>(pts[i][k]));
      if (buf.size() >= 3 * kChunk || i + 1 == pts.size()) {
        os.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size() * 4));
        buf.clear();
      }
    }
  });
}

// Removes the work folder (or only the files written into a caller's folder) on every exit path.
struct WorkFiles {
  fs::path dir;
  bool own_dir = false, keep = false;
  std::vector<fs::path> files;
  ~WorkFiles() {
    if (keep) return;
    std::error_code ec;
    if (own_dir) {
      fs::remove_all(dir, ec);
    } else {
      for (const auto& f : files) fs::remove(f, ec);
    }
  }
};

}  // namespace

void ScanBenchOptions::validate() const {
  recipe.validate();
  validation.validate();
}

ScanBenchRow bench_scan_validation(const core::TriangleMesh& target, const std::string& label,
                                   std::size_t points, const ScanBenchOptions& o) {
  o.validate();
  UMBRELLA_REQUIRE(points >= 100 && points <= 200000000, "bench validate: scan size ", points,
                   " out of range (100 .. 2e8 points)");
  ScanBenchRow row;
  row.target = label;
  row.points_requested = points;

  WorkFiles work;
  work.keep = o.keep_files;
  static std::atomic<int> counter{0};
  if (o.work_dir.empty()) {
    work.dir = fs::temp_directory_path() /
               ("umbrella-bench-validate-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(work.dir);
    work.own_dir = true;
  } else {
    work.dir = o.work_dir;
  }
  fs::create_directories(work.dir);
  const std::string tag = std::to_string(points);
  const auto file = [&](const std::string& stem, const std::string& ext) {
    work.files.push_back(work.dir / (stem + "-" + tag + ext));
    return work.files.back().string();
  };
  const std::string scan_path = file("scan", ".ply"), target_path = file("target", ".obj"),
                    report_path = file("report", ".json"), heatmap_path = file("heatmap", ".ply"),
                    histogram_path = file("histogram", ".svg");

  // Set-up (not timed as part of validate): the scan and the target files.
  SyntheticScanRecipe recipe = o.recipe;
  recipe.inliers = static_cast<int>(std::llround(static_cast<double>(points) * (1 - recipe.outlier_share)));
  Similarity truth;
  {
    auto t0 = Clock::now();
    SyntheticScan scan = synthetic_scan(target, recipe, o.seed);
    row.generate_seconds = seconds_since(t0);
    row.points = scan.points.size();
    row.outliers = scan.outliers;
    row.inliers = row.points - row.outliers;
    row.true_mean_deviation_mm = scan.mean_abs_noise;
    truth = scan.truth;
    t0 = Clock::now();
    write_scan_ply(scan_path, scan.points);
    row.write_ply_seconds = seconds_since(t0);
    row.ply_bytes = static_cast<std::size_t>(fs::file_size(scan_path));
  }  // the generated points are freed here: the path below starts from the files only
  io::write_triangle_mesh(target_path, target);
  row.true_scale = truth.scale;

  // The validate code path (cli/validate.cpp with --target, --report, --heatmap, --histogram).
  const bool reset = reset_peak_rss();
  row.rss_before_mb = proc_status_mb("VmRSS:");
  const auto t_total = Clock::now();
  const double cpu0 = cpu_seconds();
  try {
    auto t0 = Clock::now();
    const io::PointCloud cloud = io::read_point_cloud(scan_path);
    row.read_seconds = seconds_since(t0);
    t0 = Clock::now();
    const core::TriangleMesh reference = io::read_triangle_mesh(target_path);
    row.target_read_seconds = seconds_since(t0);
    t0 = Clock::now();
    const ScanValidationReport r = validate_scan(cloud.points, reference, o.validation);
    row.validate_seconds = seconds_since(t0);
    row.stages = r.timings;
    t0 = Clock::now();
    nlohmann::json j = to_json(r);
    j["scan"] = scan_path;
    j["target_source"] = target_path;
    j["reference_kind"] = "target";
    io::write_json(report_path, j);
    row.report_seconds = seconds_since(t0);
    t0 = Clock::now();
    write_heatmap(heatmap_path, r);
    row.heatmap_seconds = seconds_since(t0);
    t0 = Clock::now();
    write_histogram_svg(histogram_path, r);
    row.histogram_seconds = seconds_since(t0);
    row.total_seconds = seconds_since(t_total);
    row.total_cpu_seconds = cpu_seconds() - cpu0;

    // Figures (outside the timed path).
    row.heatmap_bytes = static_cast<std::size_t>(fs::file_size(heatmap_path));
    const double n = static_cast<double>(cloud.points.size());
    row.points_per_second = n / row.total_seconds;
    row.distance_points_per_second = r.timings.distances > 0 ? n / r.timings.distances : ScanBenchRow::kNaN;
    const Similarity& T = r.registration.transform;
    row.bbox_diagonal = r.bbox_diagonal;
    row.scale = T.scale;
    row.scale_error = T.scale / truth.scale - 1;
    row.rotation_error_deg = rotation_angle_deg(T.rotation, truth.rotation);
    // Pose error over (at most ~100 k of) the scan points as read back (float coordinates).
    const std::size_t stride = std::max<std::size_t>(1, cloud.points.size() / 100000);
    double sum2 = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < cloud.points.size(); i += stride, ++count)
      sum2 += (T.apply(cloud.points[i]) - truth.apply(cloud.points[i])).squaredNorm();
    row.pose_error_rel = std::sqrt(sum2 / static_cast<double>(count)) / r.bbox_diagonal;
    row.rmse_mm = r.registration.rmse_mm;
    row.rmse_rel = r.registration.rmse_rel;
    row.overlap = r.registration.overlap;
    row.iterations = r.registration.iterations;
    row.converged = r.registration.converged;
    row.mean_deviation_mm = r.deviation.mean;
    row.mean_deviation_error = r.deviation.mean / row.true_mean_deviation_mm - 1;
    row.max_deviation_mm = r.deviation.max;
    row.p95_deviation_mm = r.deviation.p95;
    row.coverage = r.coverage;
    row.points_trimmed = r.points_trimmed;
  } catch (const std::exception& e) {
    row.error = e.what();
  }
  row.peak_rss_mb = getrusage_peak_mb();
  if (reset) row.case_peak_rss_mb = proc_status_mb("VmHWM:");
  return row;
}

}  // namespace umbrella::studies
