// umbrella-fab design: target surface -> umbrella design (paper §5.1, Fig. 9 first half).
#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

#include "commands.hpp"
#include "shared.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/flat_svg.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/mesh_io.hpp"

namespace umbrella::cli {
namespace {

core::Vec2 parse_offset(const std::string& s) {
  std::istringstream is(s);
  double x = 0, y = 0;
  char comma = 0;
  if (!(is >> x >> comma >> y) || comma != ',' || !(is >> std::ws).eof())
    throw InvalidInput(str_cat("--offset \"", s, "\": expected X,Y in mm, e.g. 5,-2.5"));
  return {x, y};
}

void register_design(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, output, units, svg, summary,
        boundary_arms = "drop", offset, scale_policy = "fit-min-height", anchor = "vertex", clip = "corners",
        flatten = "bff";
    int cells = 0;
    double cell_size = 0, rotation = 0, plate_edge = 30, thickness = 3, width = 5, spacing_factor = 5,
           min_height = 32;
    bool no_pivots = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "design", "Design an umbrella mesh for a target surface",
      "Design an umbrella mesh for a target surface (paper §5.1): check the surface, flatten it conformally "
      "(free boundary), overlay an equilateral grid (one umbrella per cell; a cell is kept when its three "
      "corners "
      "lie inside the flattened surface), set each umbrella's height from its conformal scale factor and "
      "build the "
      "rest geometry. By default the target is scaled uniformly so the smallest umbrella gets the minimum "
      "height "
      "(the authors' convention); --scale-policy keep-target-size keeps the target's size and clamps low "
      "cells. "
      "A .json/.json.gz input is read as a design file and its target is used.",
      "  umbrella-fab design samples/targets/cap_0.5.obj -o cap.json --cells 7 --svg cap-flat.svg\n"
      "  umbrella-fab design scan.stl --units m -o d.json --cell-size 60 --rotation 15 --boundary-arms keep\n"
      "  umbrella-fab design dome.json -o redesigned.json --cells 7 --summary summary.json\n"
      "  umbrella-fab design dome.json -o dome37.json --cell-size 190 --anchor cell --clip centroid   # 37 "
      "cells\n");
  sub->add_option("input", o->input, "target surface (OBJ, PLY, STL, OFF, glTF, ...) or a design .json(.gz)")
      ->required();
  sub->add_option("-o,--output", o->output, "design file to write")->required();
  sub->add_option(
      "--units", o->units,
      "units of the target file: mm, cm, m or in (default: mm, or m for glTF as its specification says)");
  sub->add_option("--cells", o->cells, "number of grid edges across the flattened surface (default 6)");
  sub->add_option("--cell-size", o->cell_size,
                  "grid edge in the flattened surface, mm (flat map normalised to the "
                  "target's area); overrides --cells");
  sub->add_option("--rotation", o->rotation, "grid rotation, degrees (default 0)");
  sub->add_option("--offset", o->offset,
                  "grid shift X,Y in flat mm (default 0,0: a grid vertex at the centroid)");
  sub->add_option("--anchor", o->anchor,
                  "vertex (default): a grid vertex at the flat centroid; cell: a cell centre there");
  sub->add_option("--clip", o->clip,
                  "corners (default): keep a cell when its 3 corners lie inside the flattened "
                  "surface; centroid: when its centre does (reaches the rim)");
  sub->add_option("--boundary-arms", o->boundary_arms, "keep or drop arms on open cell edges (default drop)");
  sub->add_option("--plate-edge", o->plate_edge, "plate edge m, mm (default 30)");
  sub->add_option("--thickness", o->thickness, "beam thickness t, mm (default 3)");
  sub->add_option("--width", o->width, "beam width w, mm (default 5)");
  sub->add_option("--spacing-factor", o->spacing_factor, "target plate separation s / t (default 5)");
  sub->add_option("--min-height", o->min_height,
                  "minimum height per arm side, mm (default 32: full height 64)");
  sub->add_flag("--no-pivots", o->no_pivots,
                "hinge axes on the rod centre line (3D printing) instead of pivots");
  sub->add_option("--scale-policy", o->scale_policy, "fit-min-height (default) or keep-target-size");
  sub->add_option("--flatten", o->flatten,
                  "conformal flattening: bff (default; boundary first flattening, least "
                  "area distortion) or lscm (CGAL least-squares conformal map)");
  sub->add_option("--svg", o->svg, "also plot the flattened surface, grid and scale factors (SVG, mm)");
  sub->add_option("--summary", o->summary, "also write the summary as JSON");
  sub->callback([o, &action] {
    action = [o] {
      design::DesignOptions opt;
      opt.name = std::filesystem::path(o->output).stem().string();
      opt.params.plate_edge = o->plate_edge;
      opt.params.thickness = o->thickness;
      opt.params.width = o->width;
      opt.params.target_spacing_factor = o->spacing_factor;
      opt.params.min_height = o->min_height;
      opt.params.pivots = !o->no_pivots;
      if (o->cells > 0) opt.grid.cells_across = o->cells;
      if (o->cell_size != 0) opt.grid.cell_size = o->cell_size;
      opt.grid.rotation_deg = o->rotation;
      if (!o->offset.empty()) opt.grid.offset = parse_offset(o->offset);
      if (o->anchor == "cell")
        opt.grid.anchor = design::GridOptions::Anchor::Cell;
      else if (o->anchor != "vertex")
        throw InvalidInput(str_cat("--anchor \"", o->anchor, "\": expected vertex or cell"));
      if (o->clip == "centroid")
        opt.grid.clip = design::GridOptions::Clip::Centroid;
      else if (o->clip != "corners")
        throw InvalidInput(str_cat("--clip \"", o->clip, "\": expected corners or centroid"));
      opt.flatten.method = design::flatten_method_from_string(o->flatten);
      opt.boundary_arms = design::boundary_arms_from_string(o->boundary_arms);
      opt.scale_policy = design::scale_policy_from_string(o->scale_policy);

      core::TriangleMesh target;
      if (ends_with(o->input, ".json") || ends_with(o->input, ".json.gz")) {
        target = core::read_design(o->input).target;
        UMBRELLA_REQUIRE(!target.empty(), o->input, ": the design has no target surface");
      } else {
        target =
            io::read_triangle_mesh(o->input, o->units.empty() ? io::kAutoUnits : io::units_to_mm(o->units));
      }
      design::DesignResult r;
      try {
        r = design::design_from_target(target, opt);
      } catch (const GeometryError& e) {
        throw GeometryError(str_cat(o->input, ": ", e.what()));
      }
      r.design.source.file = std::filesystem::path(o->input).filename().string();
      core::write_design(r.design, o->output);
      if (!o->svg.empty()) design::write_flat_svg(o->svg, r);
      const nlohmann::json s = design_summary_json(r);
      if (!o->summary.empty()) io::write_json(o->summary, s);
      for (const auto& w : r.report.warnings) spdlog::warn("{}", w);
      const auto& rep = r.report;
      spdlog::info("{}: {} umbrellas ({} joints, {} segments), grid edge {:.2f} mm flat / {:.3f} mm rest",
                   o->output, rep.cells, r.design.joints.size(), r.design.segments.size(), rep.cell_size_flat,
                   rep.rest_edge);
      spdlog::info(
          "scale factors {:.3f}..{:.3f} (max/min {:.3f}); {} clamped cell(s); target scaled by {:.4f}",
          rep.sigma_min, rep.sigma_max, rep.sigma_ratio(), rep.clamped_cells.size(), rep.target_scale);
      spdlog::info(
          "flattening {}: {} flipped triangles, quasi-conformal distortion max {:.4f} mean {:.4f}, area "
          "distortion max/min {:.3f}",
          rep.flatten.method, rep.flatten.flipped_triangles, rep.flatten.qc_max, rep.flatten.qc_mean,
          rep.flatten.area_distortion_ratio);
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace
UMBRELLA_CLI_COMMAND(20, register_design);

}  // namespace umbrella::cli
