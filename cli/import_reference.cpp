// umbrella-fab import-reference: a design from the authors' pipeline -> our design file.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/io/json_io.hpp"

namespace umbrella::cli {

namespace {
nlohmann::json summarize(const core::Design& d) {
  double smin = 1e300, smax = -1e300, hmin = 1e300, hmax = -1e300;
  for (const auto& u : d.umbrellas) {
    smin = std::min(smin, u.scale_factor);
    smax = std::max(smax, u.scale_factor);
    hmin = std::min({hmin, u.top_height, u.bottom_height});
    hmax = std::max({hmax, u.top_height, u.bottom_height});
  }
  return {{"units", "mm"},
          {"name", d.name},
          {"umbrellas", d.umbrellas.size()},
          {"joints", d.joints.size()},
          {"segments", d.segments.size()},
          {"x_joints", d.count(core::JointKind::XJoint)},
          {"t_joints", d.count(core::JointKind::TJoint)},
          {"arms", d.count(core::SegmentKind::Arm)},
          {"plate_rods", d.count(core::SegmentKind::Plate)},
          {"scale_factor", {{"min", smin}, {"max", smax}, {"ratio", smax / smin}}},
          {"height_mm", {{"min", hmin}, {"max", hmax}}},
          {"rest_bbox_diagonal_mm", d.rest_bbox_diagonal()},
          {"target_bbox_diagonal_mm", d.target_bbox_diagonal()},
          {"reference_scale_mm", d.source.reference_scale_mm},
          {"thickness_mm", d.params.thickness},
          {"width_mm", d.params.width},
          {"plate_edge_mm", d.params.plate_edge},
          {"target_spacing_mm", d.params.target_spacing()}};
}
}  // namespace

namespace {
void register_import_reference(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, output, summary;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "import-reference", "Convert one of the authors' designs to ours",
      "Convert a design made by the authors' original pipeline (JSON or JSON.gz, normalised units) into an "
      "umbrella-fab design file in millimetres. Joint i of the result is vertices[i] of the input.",
      "  umbrella-fab import-reference hemisphere_5t.json.gz -o dome.json\n"
      "  umbrella-fab import-reference saddle_5t.json.gz -o saddle.json --summary saddle-summary.json\n");
  sub->add_option("input", o->input, "reference design (.json or .json.gz)")->required();
  sub->add_option("-o,--output", o->output, "design file to write")->required();
  sub->add_option("--summary", o->summary, "also write a JSON summary (counts, scale factors, heights)");
  sub->callback([o, &action] {
    action = [o] {
      const core::Design d = design::import_reference_file(o->input);
      const nlohmann::json s = summarize(d);
      // Summary first, then the design: if the design cannot be written, the summary written for
      // it is removed again, so a failed run leaves no output behind.
      if (!o->summary.empty()) io::write_json(o->summary, s);
      try {
        core::write_design(d, o->output);
      } catch (...) {
        if (!o->summary.empty()) std::remove(o->summary.c_str());
        throw;
      }
      spdlog::info(
          "imported {}: {} umbrellas, {} joints, {} segments; scale factors {:.3f}..{:.3f}; heights "
          "{:.2f}..{:.2f} mm -> {}",
          d.name, d.umbrellas.size(), d.joints.size(), d.segments.size(),
          s["scale_factor"]["min"].get<double>(), s["scale_factor"]["max"].get<double>(),
          s["height_mm"]["min"].get<double>(), s["height_mm"]["max"].get<double>(), o->output);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(10, register_import_reference);

}  // namespace umbrella::cli
