#include "umbrella/fab/scan/scan_validation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "scan_registration.hpp"
#include "scan_target_surface.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/point_cloud_io.hpp"

namespace umbrella::fab {
namespace {
using core::Vec3;

// Seconds since t0; t0 moves to now (consecutive stages).
double lap_seconds(std::chrono::steady_clock::time_point& t0) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t0).count();
  t0 = now;
  return s;
}

double scan_extent(const std::vector<Vec3>& pts) {
  return core::bounding_box(pts).diagonal();
}

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(
      std::min<double>(std::floor(q * static_cast<double>(v.size())), static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

DeviationStats statistics(const std::vector<double>& signed_d, const std::vector<Vec3>& at,
                          const std::vector<std::uint8_t>* trimmed, double tolerance) {
  DeviationStats s;
  s.max_signed = -std::numeric_limits<double>::infinity();
  s.min_signed = std::numeric_limits<double>::infinity();
  std::vector<double> a;
  a.reserve(signed_d.size());
  double sum = 0, sum2 = 0, sum_signed = 0;
  std::size_t beyond = 0;
  for (std::size_t i = 0; i < signed_d.size(); ++i) {
    if (trimmed && (*trimmed)[i]) continue;
    const double d = std::abs(signed_d[i]);
    a.push_back(d);
    sum += d;
    sum2 += d * d;
    sum_signed += signed_d[i];
    s.max = std::max(s.max, d);
    if (signed_d[i] > s.max_signed) {
      s.max_signed = signed_d[i];
      s.max_signed_index = i;
    }
    if (signed_d[i] < s.min_signed) {
      s.min_signed = signed_d[i];
      s.min_signed_index = i;
    }
    if (d > tolerance) ++beyond;
  }
  s.count = a.size();
  if (a.empty()) {
    s.max_signed = s.min_signed = 0;
    return s;
  }
  s.max_signed_at = at[s.max_signed_index];
  s.min_signed_at = at[s.min_signed_index];
  const double n = static_cast<double>(a.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum2 / n);
  s.mean_signed = sum_signed / n;
  s.share_beyond_tolerance = static_cast<double>(beyond) / n;
  s.p50 = percentile(a, 0.50);
  s.p95 = percentile(a, 0.95);
  s.p99 = percentile(a, 0.99);
  return s;
}

/// Share of target samples that have a scan point within `tol` in a part of the scan that is dense
/// enough (hash grid of cell size tol). Local density = scan points in the 3 × 3 × 3 cells around the
/// sample; a sample counts when that is at least `min_density` × the 90th percentile over the samples
/// (floor: 1 point). Without it, stray points near an unscanned part of the target (outliers within
/// the outlier threshold) cover it as soon as the scan is dense enough: their number grows with the
/// scan's size, and a 5 M point scan with 5 % outliers read 99 % coverage for 60 % seen. Scan and
/// stray densities differ by a factor independent of the size (about the inlier/outlier ratio × the
/// outlier box's height / 3 tol), so the figure no longer depends on the number of points.
double coverage_share(const std::vector<Vec3>& scan, const std::vector<Vec3>& samples, double tol,
                      double min_density) {
  if (samples.empty() || tol <= 0) return 0;
  core::BoundingBox box = core::bounding_box(samples);
  box.lo -= Vec3::Constant(2 * tol);
  const auto cell = [&](const Vec3& p, int k) {
    return static_cast<std::int64_t>(std::floor((p[k] - box.lo[k]) / tol));
  };
  const auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i) & 0x1FFFFF) | ((static_cast<std::uint64_t>(j) & 0x1FFFFF) << 21) |
           ((static_cast<std::uint64_t>(k) & 0x1FFFFF) << 42);
  };
  const Vec3 hi = box.hi + Vec3::Constant(2 * tol);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> cells;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Vec3& p = scan[i];
    if ((p.array() < box.lo.array()).any() || (p.array() > hi.array()).any()) continue;
    cells.emplace_back(key(cell(p, 0), cell(p, 1), cell(p, 2)), static_cast<std::uint32_t>(i));
  }
  std::sort(cells.begin(), cells.end());
  std::vector<std::size_t> density(samples.size(), 0);
  std::vector<std::uint8_t> near(samples.size(), 0);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const Vec3& x = samples[s];
    bool found = false;
    const std::int64_t ci = cell(x, 0), cj = cell(x, 1), ck = cell(x, 2);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const std::uint64_t kk = key(ci + di, cj + dj, ck + dk);
          auto it = std::lower_bound(cells.begin(), cells.end(), std::make_pair(kk, std::uint32_t{0}));
          const auto first = it;
          for (; it != cells.end() && it->first == kk && !found; ++it)
            found = (scan[it->second] - x).norm() <= tol;
          // The rest of the cell only counts (upper_bound instead of walking it).
          it = std::upper_bound(first, cells.end(),
                                std::make_pair(kk, std::numeric_limits<std::uint32_t>::max()));
          density[s] += static_cast<std::size_t>(it - first);
        }
    near[s] = found ? 1 : 0;
  }
  std::vector<std::size_t> sorted = density;
  const auto k90 = static_cast<std::size_t>(0.9 * static_cast<double>(sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k90), sorted.end());
  const double threshold = std::max(1.0, min_density * static_cast<double>(sorted[k90]));
  std::size_t covered = 0;
  for (std::size_t s = 0; s < samples.size(); ++s)
    if (near[s] && static_cast<double>(density[s]) >= threshold) ++covered;
  return static_cast<double>(covered) / static_cast<double>(samples.size());
}

}  // namespace

nlohmann::json pose_json(const Similarity& T) {
  nlohmann::json R = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) R.push_back({T.rotation(i, 0), T.rotation(i, 1), T.rotation(i, 2)});
  const Eigen::AngleAxisd aa(T.rotation);
  return {{"scale", T.scale},
          {"rotation", R},
          {"rotation_angle_deg", aa.angle() * 180 / M_PI},
          {"rotation_axis", {aa.axis().x(), aa.axis().y(), aa.axis().z()}},
          {"translation", {T.translation.x(), T.translation.y(), T.translation.z()}}};
}

std::string side_policy_name(SidePolicy p) {
  switch (p) {
    case SidePolicy::Auto:
      return "auto";
    case SidePolicy::Keep:
      return "keep";
    case SidePolicy::Flip:
      return "flip";
  }
  return "?";
}

nlohmann::json ambiguous_side_json(const AmbiguousSide& e) {
  nlohmann::json j;
  j["units"] = "mm";
  j["status"] = "ambiguous";
  j["reason"] =
      "two poses on opposite sides of the target surface fit equally well; every signed deviation changes "
      "sign between them. Choose one with --side keep or --side flip.";
  j["message"] = e.what();
  j["poses"] = nlohmann::json::array();
  const char* names[2] = {"keep", "flip"};
  for (int k = 0; k < 2; ++k) {
    nlohmann::json p = pose_json(e.poses[static_cast<std::size_t>(k)]);
    p["side"] = names[k];
    p["rmse"] = e.rmse[static_cast<std::size_t>(k)];
    j["poses"].push_back(p);
  }
  return j;
}

namespace {

nlohmann::json registration_json(const RegistrationReport& r) {
  nlohmann::json j = pose_json(r.transform);
  nlohmann::json side = {{"decision", r.side_decision}, {"opposite_fits", r.has_opposite}};
  if (r.has_opposite) {
    side["opposite_pose"] = pose_json(r.opposite);
    side["opposite_score_ratio"] = r.opposite_ratio;
  }
  j["side"] = side;
  if (r.symmetric_candidates > 0)
    j["symmetric_choice"] =
        str_cat("nearest the input pose (smallest rotation) among ", r.symmetric_candidates + 1,
                " equivalent poses related by symmetries of the target that keep its "
                "orientation",
                r.symmetric_choice_nearest_input ? " (not the best-scoring one)" : "");
  nlohmann::json rest = {{"rmse", r.rmse_mm},
                         {"noise_scale", r.noise_mm},
                         {"rmse_rel", r.rmse_rel},
                         {"overlap", r.overlap},
                         {"iterations", r.iterations},
                         {"converged", r.converged},
                         {"final_iterations", r.final_iterations},
                         {"final_points", r.final_points},
                         {"candidates", r.candidates},
                         {"symmetric_candidates", r.symmetric_candidates},
                         {"runner_up_ratio", r.runner_up_ratio},
                         {"tight_share", r.tight_share},
                         {"runner_up_tight_share", r.runner_up_tight_share}};
  j.update(rest);
  return j;
}

nlohmann::json deviation_json(const DeviationStats& s, double diag) {
  return {{"count", s.count},
          {"max", s.max},
          {"mean", s.mean},
          {"rms", s.rms},
          {"p50", s.p50},
          {"p95", s.p95},
          {"p99", s.p99},
          {"mean_signed", s.mean_signed},
          {"max_rel", s.max / diag},
          {"mean_rel", s.mean / diag},
          {"rms_rel", s.rms / diag},
          {"p50_rel", s.p50 / diag},
          {"p95_rel", s.p95 / diag},
          {"p99_rel", s.p99 / diag},
          {"share_beyond_tolerance", s.share_beyond_tolerance},
          {"max_signed", s.max_signed},
          {"max_signed_rel", s.max_signed / diag},
          {"max_signed_at", {s.max_signed_at.x(), s.max_signed_at.y(), s.max_signed_at.z()}},
          {"max_signed_point", s.max_signed_index},
          {"min_signed", s.min_signed},
          {"min_signed_rel", s.min_signed / diag},
          {"min_signed_at", {s.min_signed_at.x(), s.min_signed_at.y(), s.min_signed_at.z()}},
          {"min_signed_point", s.min_signed_index},
          {"bbox_diagonal", diag}};
}
}  // namespace

double ScaleSource::scale() const {
  switch (mode) {
    case ScaleMode::Automatic:
      return 0;
    case ScaleMode::Fixed:
      return 1;
    case ScaleMode::KnownDistance: {
      const double d = (point_b - point_a).norm();
      UMBRELLA_REQUIRE(point_a.allFinite() && point_b.allFinite() && d > 0,
                       "--known-distance: the two scan points must differ");
      UMBRELLA_REQUIRE(std::isfinite(true_distance_mm) && true_distance_mm > 0,
                       "--known-distance: the true distance must be > 0 mm");
      return true_distance_mm / d;
    }
    case ScaleMode::KnownDimension:
      UMBRELLA_REQUIRE(std::isfinite(scan_length) && scan_length > 0 && std::isfinite(model_length_mm) &&
                           model_length_mm > 0,
                       "--known-dimension: both lengths must be > 0");
      return model_length_mm / scan_length;
  }
  return 0;
}

std::string ScaleSource::name() const {
  switch (mode) {
    case ScaleMode::Automatic:
      return "automatic";
    case ScaleMode::Fixed:
      return "fixed";
    case ScaleMode::KnownDistance:
      return "known-distance";
    case ScaleMode::KnownDimension:
      return "known-dimension";
  }
  return "?";
}

void ScanValidationOptions::validate() const {
  const auto in01 = [](double v) { return std::isfinite(v) && v >= 0 && v < 1; };
  UMBRELLA_REQUIRE(
      std::isfinite(min_extent_ratio) && min_extent_ratio > 0 && max_extent_ratio > min_extent_ratio,
      "scale bounds: need 0 < min_extent_ratio < max_extent_ratio");
  UMBRELLA_REQUIRE(registration_points >= 50, "registration_points must be >= 50");
  UMBRELLA_REQUIRE(final_points >= 50, "final_points must be >= 50");
  UMBRELLA_REQUIRE(std::isfinite(final_outlier_sigma) && final_outlier_sigma > 0,
                   "final_outlier_sigma must be > 0");
  UMBRELLA_REQUIRE(in01(trim_fraction) && trim_fraction <= 0.5, "trim fraction must be in [0, 0.5]");
  UMBRELLA_REQUIRE(max_iterations >= 1 && point_to_point_iterations >= 0 && final_max_iterations >= 1,
                   "ICP iteration counts must be >= 1");
  UMBRELLA_REQUIRE(convergence_rel > 0, "convergence_rel must be > 0");
  UMBRELLA_REQUIRE(overlap_distance_rel > 0 && in01(min_overlap) && keep_distance_rel >= 0,
                   "overlap settings out of range");
  UMBRELLA_REQUIRE(max_rmse_rel > 0 && ambiguity_ratio >= 1,
                   "max_rmse_rel > 0 and ambiguity_ratio >= 1 needed");
  UMBRELLA_REQUIRE(outlier_sigma > 0, "outlier_sigma must be > 0");
  UMBRELLA_REQUIRE(tolerance_rel > 0 && coverage_tolerance_rel > 0, "tolerances must be > 0");
  UMBRELLA_REQUIRE(coverage_samples >= 100, "coverage_samples must be >= 100");
  UMBRELLA_REQUIRE(
      std::isfinite(coverage_min_density) && coverage_min_density >= 0 && coverage_min_density < 1,
      "coverage_min_density must be in [0, 1)");
  if (scale.mode != ScaleMode::Automatic) (void)scale.scale();  // checks its inputs
}

ScanValidationReport validate_scan(const std::vector<Vec3>& scan, const core::TriangleMesh& target,
                                   const ScanValidationOptions& o) {
  o.validate();
  auto t0 = std::chrono::steady_clock::now();
  UMBRELLA_REQUIRE(scan.size() >= 10, "scan: needs at least 10 points (has ", scan.size(), ")");
  for (std::size_t i = 0; i < scan.size(); ++i)
    UMBRELLA_REQUIRE(scan[i].allFinite(), "scan: point ", i, " has a non-finite coordinate");
  const double scan_size = scan_extent(scan);
  UMBRELLA_REQUIRE(scan_size > 0, "scan: all points coincide");
  ScanValidationReport r;
  r.timings.input = lap_seconds(t0);
  const detail::TargetSurface surface(target);
  const double diag = surface.diagonal();
  r.timings.target = lap_seconds(t0);

  r.scale_source = o.scale.name();
  r.side_policy = side_policy_name(o.side);
  r.bbox_diagonal = diag;
  r.points_total = scan.size();
  const double s_min = o.min_extent_ratio * diag / scan_size, s_max = o.max_extent_ratio * diag / scan_size;

  const detail::WeightedPoints sample = detail::voxel_downsample(scan, o.registration_points);
  r.registration_points = sample.points.size();
  const detail::WeightedPoints final_sample =
      detail::every_kth_point(scan, static_cast<std::size_t>(o.final_points));
  r.timings.downsample = lap_seconds(t0);
  // The noise of the scan from its own local scatter (pose-free): the robust final stage's scale.
  double sigma_scan = detail::scan_noise_scale(final_sample.points);  // register_scan may raise it
  const detail::WeightedPoints polish = detail::every_kth_point(final_sample.points, 3000);
  // The final stage on scan points, from the pose register_scan chose after its robust fits on
  // `polish` (which made the patch restarts already: not repeated on the larger sample).
  const auto finish = [&](RegistrationReport& rep, bool fixed_scale) {
    const detail::PoseFit fit = detail::final_icp(final_sample, surface, o, fixed_scale, s_min, s_max,
                                                  rep.transform, sigma_scan, false);
    rep.rmse_mm = fit.rmse;
    rep.rmse_rel = fit.rmse / diag;
    rep.converged = fit.converged;
    rep.final_iterations = fit.iterations;
    rep.final_points = final_sample.points.size();
    rep.noise_mm = sigma_scan * rep.transform.scale;
  };
  if (o.scale.mode == ScaleMode::Automatic) {
    r.registration = detail::register_scan(sample, surface, o, std::nullopt, s_min, s_max, &r.timings,
                                           &polish, &sigma_scan);
    finish(r.registration, false);
    r.similarity = r.registration;
  } else {
    const double s = o.scale.scale();
    UMBRELLA_REQUIRE(s >= s_min && s <= s_max, "scale ", s, " from ", r.scale_source, " makes the scan ",
                     s * scan_size / diag, " times the target's size (allowed ", o.min_extent_ratio, "..",
                     o.max_extent_ratio, "): check the scan units or the known length");
    r.registration =
        detail::register_scan(sample, surface, o, s, s_min, s_max, &r.timings, &polish, &sigma_scan);
    finish(r.registration, true);
    // Free similarity fit from the rigid pose: shows whether the structure is uniformly smaller
    // or larger than the target (a free scale alone would hide an under-deployed model). Same
    // noise scale as the rigid fit, so that the two residuals compare.
    r.similarity = r.registration;
    finish(r.similarity, false);
  }
  // register_scan timed its global stage; the rest of the registration is the ICP refinement.
  r.timings.icp = lap_seconds(t0) - r.timings.global;

  // Distances of every scan point (not only the registration sample).
  const Similarity& T = r.registration.transform;
  r.aligned_points.resize(scan.size());
  r.signed_distance.resize(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    r.aligned_points[i] = T.apply(scan[i]);
    r.signed_distance[i] = surface.closest(r.aligned_points[i]).signed_distance;
  }
  r.timings.distances = lap_seconds(t0);
  // Outliers: beyond outlier_sigma robust standard deviations (σ ≈ 1.4826·median|d| for Gaussian
  // noise). They are flagged and counted, and the statistics of all points are reported beside
  // those of the used points (never silently dropped).
  std::vector<double> abs_d(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) abs_d[i] = std::abs(r.signed_distance[i]);
  const double median = percentile(abs_d, 0.5);
  r.tolerance_mm = o.tolerance_rel * diag;
  r.outlier_threshold_mm = std::max(o.outlier_sigma * 1.4826 * median, 1e-9 * diag);
  r.trimmed.assign(scan.size(), 0);
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (std::abs(r.signed_distance[i]) > r.outlier_threshold_mm) {
      r.trimmed[i] = 1;
      ++r.points_trimmed;
    }
  r.points_used = scan.size() - r.points_trimmed;
  r.deviation = statistics(r.signed_distance, r.aligned_points, &r.trimmed, r.tolerance_mm);
  r.deviation_all = statistics(r.signed_distance, r.aligned_points, nullptr, r.tolerance_mm);
  r.color_range_mm = std::max(r.deviation.p99, 1e-9 * diag);
  r.timings.statistics = lap_seconds(t0);

  r.coverage_tolerance_mm = o.coverage_tolerance_rel * diag;
  r.coverage_min_density = o.coverage_min_density;
  std::vector<Vec3> used;
  used.reserve(r.points_used);
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (!r.trimmed[i]) used.push_back(r.aligned_points[i]);
  r.coverage = coverage_share(used, surface.sample(o.coverage_samples, o.seed), r.coverage_tolerance_mm,
                              o.coverage_min_density);
  r.timings.coverage = lap_seconds(t0);
  return r;
}

nlohmann::json to_json(const ScanValidationReport& r) {
  const double diag = r.bbox_diagonal;
  nlohmann::json j;
  j["units"] = "mm";
  j["status"] = "ok";
  j["scale_source"] = r.scale_source;
  j["side_policy"] = r.side_policy;
  j["registration"] = registration_json(r.registration);
  j["similarity_fit"] = registration_json(r.similarity);
  j["scale_ratio_free_to_chosen"] = r.similarity.transform.scale / r.registration.transform.scale;
  j["deviation"] = deviation_json(r.deviation, diag);
  j["deviation_all_points"] = deviation_json(r.deviation_all, diag);
  j["tolerance"] = r.tolerance_mm;
  j["outlier_threshold"] = r.outlier_threshold_mm;
  j["coverage"] = {{"share_of_target_area", r.coverage},
                   {"tolerance", r.coverage_tolerance_mm},
                   {"min_density", r.coverage_min_density}};
  j["points_total"] = r.points_total;
  j["points_used"] = r.points_used;
  j["points_trimmed"] = r.points_trimmed;
  j["registration_points"] = r.registration_points;
  j["heatmap_color_range"] = {{"min", -r.color_range_mm}, {"max", r.color_range_mm}};
  return j;
}

std::array<std::uint8_t, 3> deviation_color(double distance, double range) {
  const double t = std::clamp(distance / std::max(range, 1e-300), -1.0, 1.0);
  const auto u8 = [](double v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255));
  };
  // Diverging blue (−range) – white (0) – red (+range): the sign says on which side of the target.
  if (t >= 0) return {u8(1.0), u8(1.0 - t), u8(1.0 - t)};
  return {u8(1.0 + t), u8(1.0 + t), u8(1.0)};
}

void write_heatmap(const std::string& path, const ScanValidationReport& r) {
  std::vector<io::Rgb> colors(r.aligned_points.size());
  for (std::size_t i = 0; i < colors.size(); ++i)
    colors[i] = deviation_color(r.signed_distance[i], r.color_range_mm);
  std::ostringstream range;
  range << std::setprecision(9) << "colour range " << -r.color_range_mm << " " << r.color_range_mm
        << " mm (blue below, red above the target)";
  io::write_deviation_ply(
      path, r.aligned_points, colors, r.signed_distance, r.trimmed,
      {"umbrella-fab validate: scan in the target frame, distance = signed deviation (mm)", range.str()});
}

void write_histogram_svg(const std::string& path, const ScanValidationReport& r, int bins) {
  UMBRELLA_REQUIRE(bins >= 2, "histogram needs at least 2 bins");
  const double lim = std::max(r.outlier_threshold_mm, 1e-12);
  std::vector<std::size_t> count(static_cast<std::size_t>(bins), 0);
  for (std::size_t i = 0; i < r.signed_distance.size(); ++i) {
    if (r.trimmed[i]) continue;
    const double t = (r.signed_distance[i] + lim) / (2 * lim);
    const int b = std::clamp(static_cast<int>(t * bins), 0, bins - 1);
    ++count[static_cast<std::size_t>(b)];
  }
  const std::size_t peak = std::max<std::size_t>(1, *std::max_element(count.begin(), count.end()));
  const double W = 640, H = 360, left = 60, right = 20, top = 30, bottom = 50;
  const double pw = W - left - right, ph = H - top - bottom;
  core::write_file_atomically(path, [&](std::ostream& os) {
    os << std::setprecision(6);
    os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       << "<!-- umbrella-fab validate: histogram of signed scan-to-target deviations; units: mm -->\n"
       << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
       << "\" viewBox=\"0 0 " << W << " " << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
       << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
       << "<text x=\"" << left << "\" y=\"18\">Deviation (mm), " << r.points_used << " points, mean |d| "
       << r.deviation.mean << " mm, " << r.points_trimmed << " outliers not shown</text>\n";
    for (int b = 0; b < bins; ++b) {
      const double h =
          ph * static_cast<double>(count[static_cast<std::size_t>(b)]) / static_cast<double>(peak);
      const double x = left + pw * b / bins;
      const double centre = -lim + (b + 0.5) * 2 * lim / bins;
      const auto c = deviation_color(centre, r.color_range_mm);
      os << "<rect x=\"" << x << "\" y=\"" << top + ph - h << "\" width=\"" << pw / bins << "\" height=\""
         << h << "\" fill=\"rgb(" << int(c[0]) << "," << int(c[1]) << "," << int(c[2])
         << ")\" stroke=\"#555\" stroke-width=\"0.5\"><title>" << count[static_cast<std::size_t>(b)]
         << "</title></rect>\n";
    }
    os << "<line x1=\"" << left << "\" y1=\"" << top + ph << "\" x2=\"" << left + pw << "\" y2=\"" << top + ph
       << "\" stroke=\"black\"/>\n";
    for (int k = 0; k <= 4; ++k) {
      const double x = left + pw * k / 4;
      os << "<text x=\"" << x << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\">"
         << -lim + k * lim / 2 << "</text>\n";
    }
    os << "<text x=\"" << left + pw / 2 << "\" y=\"" << H - 10
       << "\" text-anchor=\"middle\">signed distance to target (mm)</text>\n"
       << "<text x=\"14\" y=\"" << top + ph / 2 << "\" transform=\"rotate(-90 14 " << top + ph / 2
       << ")\" text-anchor=\"middle\">points (peak " << peak << ")</text>\n</svg>\n";
  });
}

}  // namespace umbrella::fab
