// umbrella-fab validate: compare a scan of the built model with the target surface.
#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

#include "commands.hpp"
#include "deployed_input.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/io/point_cloud_io.hpp"
#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::cli {
namespace {

std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      UMBRELLA_REQUIRE(used == item.size(), option, ": '", item, "' is not a number");
    } catch (const std::logic_error&) {
      throw InvalidInput(str_cat(option, ": '", item, "' is not a number"));
    }
  }
  UMBRELLA_REQUIRE(v.size() == count, option, ": expected ", count, " comma-separated numbers, got ",
                   v.size());
  return v;
}

// What a scan is measured against: the design's target surface, or the simulated deployed
// structure (beams and plates of a deployed.json), so that fabrication error (scan vs simulation)
// can be told apart from simulation error (simulation vs target).
struct Reference {
  std::string source, kind;  ///< file; "target" or "deployed"
  core::TriangleMesh mesh;
};

Reference reference_from_design_file(const std::string& path) {
  const nlohmann::json j = io::read_json(path);
  if (is_deployed_state(j)) {
    // The simulated shape is the reference only if it is the equilibrium its scene says it is.
    LoadedDeployment d = load_deployment(j, path);
    require_equilibrium(d, path, "the comparison with the simulated shape");
    return {path, "deployed", simulate::deployed_mesh(d.model)};
  }
  core::TriangleMesh t = core::read_design(path).target;
  UMBRELLA_REQUIRE(!t.empty(), path, ": the design has no target surface");
  return {path, "target", std::move(t)};
}

void log_result(const Reference& ref, const fab::ScanValidationReport& r) {
  const auto& reg = r.registration;
  spdlog::info(
      "against the {} ({}): registration ({} scale): scale {:.6g} (free fit {:.6g}, ratio {:.4f}), RMSE "
      "{:.3f} mm ({:.3f} %), overlap {:.1f} %, {} iterations",
      ref.kind == "deployed" ? "simulated deployed shape" : "target surface", ref.source, r.scale_source,
      reg.transform.scale, r.similarity.transform.scale, r.similarity.transform.scale / reg.transform.scale,
      reg.rmse_mm, 100 * reg.rmse_rel, 100 * reg.overlap, reg.iterations);
  spdlog::info(
      "deviation of {} points ({} outliers trimmed): max {:.3f} mm ({:.2f} %), mean {:.3f} mm "
      "({:.2f} %), RMS {:.3f} mm, p95 {:.3f} mm; coverage {:.1f} % of the reference",
      r.points_used, r.points_trimmed, r.deviation.max, 100 * r.deviation.max / r.bbox_diagonal,
      r.deviation.mean, 100 * r.deviation.mean / r.bbox_diagonal, r.deviation.rms, r.deviation.p95,
      100 * r.coverage);
  const auto& d = r.deviation_all;
  spdlog::info(
      "signed deviation (all points): max {:+.3f} mm at ({:.1f}, {:.1f}, {:.1f}), min {:+.3f} mm at ({:.1f}, "
      "{:.1f}, {:.1f}) in the target frame; side of the surface: {}{}",
      d.max_signed, d.max_signed_at.x(), d.max_signed_at.y(), d.max_signed_at.z(), d.min_signed,
      d.min_signed_at.x(), d.min_signed_at.y(), d.min_signed_at.z(),
      reg.side_decision == "data" ? "from the data" : "--side " + reg.side_decision,
      reg.symmetric_candidates > 0
          ? fmt::format(" ({} symmetric equivalent poses; the one nearest the input pose "
                        "taken)",
                        reg.symmetric_candidates + 1)
          : std::string());
}

void register_validate(CLI::App& app, Action& action) {
  struct Opts {
    std::string scan, target, design, report, heatmap, histogram, scale = "auto", known_distance,
                                                                  known_dimension, side = "auto";
    double trim = 0.10, tolerance = 0.01, min_overlap = 0.5;
    int registration_points = 2000;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "validate", "Compare a scan of the built model to the target",
      "Register a scan of the built model (PLY ASCII/binary, OBJ, STL; point cloud or mesh) onto the target "
      "surface with a similarity transform (PCA initial poses + trimmed ICP with scale), then measure the "
      "signed "
      "distance of every scan point to the target and the share of the target the scan covers. Figures are "
      "in mm and relative to the target's bounding-box diagonal. The final fit is robust (Tukey biweight, "
      "noise scale from the data): a coherent defect well beyond the noise does not move the pose. Exit 3 "
      "when registration fails or is ambiguous, including when two poses on opposite sides of the "
      "surface fit equally well (a symmetric target: the signs of all deviations depend on the side); "
      "then --report gets status \"ambiguous\" with both poses, and --side decides.",
      "  umbrella-fab validate scan.ply --target saddle_target.obj --report report.json --heatmap heat.ply\n"
      "  umbrella-fab validate scan.ply --design saddle.json --histogram hist.svg\n"
      "  umbrella-fab validate metric_scan.ply --design dome.json --scale fixed --report r.json\n"
      "  umbrella-fab validate scan.ply --design dome.json --known-distance 0.1,0.2,0.3,1.1,0.2,0.3,250\n"
      "  umbrella-fab validate scan.ply --design saddle.json --side keep --report r.json\n");
  sub->add_option("scan", o->scan, "scan file (.ply, .obj, .stl)")->required();
  sub->add_option("--target", o->target, "target surface mesh (mm; any format io::read_triangle_mesh reads)");
  sub->add_option(
      "--design", o->design,
      "design file (its target surface is used) or a deployed.json from deploy/run (the simulated "
      "deployed beams and plates are used; with --target as well, both are reported)");
  sub->add_option("--report", o->report,
                  "write the JSON report (units mm; *_rel = fraction of bbox diagonal)");
  sub->add_option("--heatmap", o->heatmap,
                  "write the scan coloured by deviation (PLY with a 'distance' property)");
  sub->add_option("--histogram", o->histogram, "write a histogram of the deviations (SVG)");
  sub->add_option("--scale", o->scale, "auto (fit the scale) or fixed (metric scan, scale 1)")
      ->check(CLI::IsMember({"auto", "fixed"}));
  sub->add_option("--side", o->side,
                  "which side of the surface when two poses on opposite sides fit equally well: auto "
                  "(default: decide from the data, the side that fits better; exit 3 'ambiguous' when "
                  "both fit equally well), keep (the side nearest the scan's input orientation: the pose "
                  "that turns the surface's mean normal least, i.e. the scan's coordinates are the right "
                  "way up), flip (the other side). keep/flip only break that tie: when the data tells "
                  "the sides apart, the better fit is used")
      ->check(CLI::IsMember({"auto", "keep", "flip"}));
  sub->add_option("--known-distance", o->known_distance,
                  "x1,y1,z1,x2,y2,z2,D: two scan points (scan units) whose true distance is D mm");
  sub->add_option("--known-dimension", o->known_dimension,
                  "L,D: a length L measured in the scan (scan units) that is D mm on the model");
  sub->add_option("--trim", o->trim, "fraction of worst correspondences ignored by ICP (default 0.1)");
  sub->add_option("--tolerance", o->tolerance, "tolerance as a fraction of the bbox diagonal (default 0.01)");
  sub->add_option("--min-overlap", o->min_overlap, "registration fails below this overlap (default 0.5)");
  sub->add_option("--registration-points", o->registration_points,
                  "voxel-grid points for ICP (default 2000)");
  sub->callback([o, &action] {
    action = [o] {
      UMBRELLA_REQUIRE(!o->target.empty() || !o->design.empty(), "validate: give --target or --design");
      std::vector<Reference> refs;
      if (!o->target.empty()) refs.push_back({o->target, "target", io::read_triangle_mesh(o->target)});
      if (!o->design.empty()) {
        Reference r = reference_from_design_file(o->design);
        if (refs.empty() || r.kind == "deployed")
          refs.push_back(std::move(r));
        else
          spdlog::warn("both --target and a design's target given: measuring against --target");
      }
      fab::ScanValidationOptions opt;
      opt.trim_fraction = o->trim;
      opt.tolerance_rel = o->tolerance;
      opt.min_overlap = o->min_overlap;
      opt.registration_points = o->registration_points;
      opt.side = o->side == "keep"   ? fab::SidePolicy::Keep
                 : o->side == "flip" ? fab::SidePolicy::Flip
                                     : fab::SidePolicy::Auto;
      int sources = 0;
      if (o->scale == "fixed") {
        opt.scale.mode = fab::ScaleMode::Fixed;
        ++sources;
      }
      if (!o->known_distance.empty()) {
        const auto v = parse_numbers(o->known_distance, 7, "--known-distance");
        opt.scale.mode = fab::ScaleMode::KnownDistance;
        opt.scale.point_a = core::Vec3(v[0], v[1], v[2]);
        opt.scale.point_b = core::Vec3(v[3], v[4], v[5]);
        opt.scale.true_distance_mm = v[6];
        ++sources;
      }
      if (!o->known_dimension.empty()) {
        const auto v = parse_numbers(o->known_dimension, 2, "--known-dimension");
        opt.scale.mode = fab::ScaleMode::KnownDimension;
        opt.scale.scan_length = v[0];
        opt.scale.model_length_mm = v[1];
        ++sources;
      }
      UMBRELLA_REQUIRE(sources <= 1,
                       "validate: choose one of --scale fixed, --known-distance, --known-dimension");
      opt.validate();

      const io::PointCloud scan = io::read_point_cloud(o->scan);
      spdlog::info("scan {}: {} points", o->scan, scan.points.size());
      // The first reference is the primary one (report keys, heatmap, histogram); a second one
      // (the simulated deployed shape next to --target) is reported under "against_deployed".
      std::vector<fab::ScanValidationReport> results;
      for (const auto& ref : refs) {
        try {
          results.push_back(fab::validate_scan(scan.points, ref.mesh, opt));
        } catch (const fab::AmbiguousSide& e) {
          // The one failure with a report: both candidate poses, so that the user can pick a side.
          if (!o->report.empty()) {
            nlohmann::json j = fab::ambiguous_side_json(e);
            j["scan"] = o->scan;
            j["target_source"] = ref.source;
            j["reference_kind"] = ref.kind;
            io::write_json(o->report, j);
          }
          throw;
        }
        log_result(ref, results.back());
      }
      if (!o->report.empty()) {
        nlohmann::json j = fab::to_json(results.front());
        j["scan"] = o->scan;
        j["target_source"] = refs.front().source;
        j["reference_kind"] = refs.front().kind;
        if (results.size() > 1) {
          j["against_deployed"] = fab::to_json(results[1]);
          j["against_deployed"]["source"] = refs[1].source;
        }
        io::write_json(o->report, j);
      }
      if (!o->heatmap.empty()) fab::write_heatmap(o->heatmap, results.front());
      if (!o->histogram.empty()) fab::write_histogram_svg(o->histogram, results.front());
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(80, register_validate);

}  // namespace umbrella::cli
