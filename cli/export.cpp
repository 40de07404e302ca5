// umbrella-fab export: a design -> fabrication files (STEP, STL, 3MF, DXF toolpaths, G-code, BOM).
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "deployed_input.hpp"
#include "plan_files.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/cnc/gcode.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::cli {

namespace {

// A design file, or a deployed state whose scene sets the separation the spacers hold.
core::Design read_design_for_export(const std::string& path) {
  const nlohmann::json j = io::read_json(path);
  if (!is_deployed_state(j)) return core::read_design(path);
  LoadedDeployment d = load_deployment(j, path);
  require_equilibrium(d, path, "its spacers");
  return design_for_scene(d, path, "export", /*allow_gravity=*/true);
}

void register_export(CLI::App& app, Action& action) {
  struct Opts {
    std::string design, process = "sls-pa12", report, dxf_version = "r12", gcode_dialect = "grbl", plan;
    fab::ExportOptions ex;
    double linear_deflection = -1, angular_deflection = -1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "export", "Write solids, CNC toolpaths and the BOM",
      "Turn a design's rest (fabrication) state into parts and write fabrication files, in millimetres. "
      "Parts: "
      "U###/plate-top, U###/plate-bottom, U###/spacer, X###/arm-pair (beams X###/beam-1, -2). Profiles: "
      "sls-pa12 "
      "(one-piece print with living hinges, design-rule checks) and cnc-pp-pmma (3 mm PP arm pairs with a "
      "milled "
      "X flexure, 6 mm PMMA plates, DXF toolpaths), or any profile FILE.json. DXF layers: CUT_OUTSIDE_T<t>, "
      "CUT_INSIDE_T<t>, POCKET_D<d>, ENGRAVE_LABEL, TOOLPATH_OUTSIDE_T<t>, TOOLPATH_INSIDE_T<t>, "
      "TOOLPATH_POCKET_D<d>, TABS_H<h>, SHEET (R12 ASCII, or R2000 with --dxf-version r2000). --gcode writes "
      "one program per sheet from the same tool-centre paths.",
      "  umbrella-fab export dome.json --process sls-pa12 --step dome.step --stl dome.stl --spacers "
      "spacers.stl\n"
      "  umbrella-fab export dome.json --process cnc-pp-pmma --dxf-dir sheets --bom bom.csv --step "
      "dome.step\n"
      "  umbrella-fab export saddle.json --process my-profile.json --stl parts.stl --split\n"
      "  umbrella-fab export dome.json --process cnc-pp-pmma --dxf-dir sheets --dxf-version r2000 --gcode nc "
      "--gcode-dialect linuxcnc\n"
      "  umbrella-fab export dome.json --process sls-pa12 --3mf dome.3mf\n"
      "  umbrella-fab export dome.json --process sls-pa12 --fuse --stl dome-fused.stl --step "
      "dome-fused.step\n");
  sub->add_option("design", o->design,
                  "design file (.json or .json.gz), or a deployed state: then the spacers hold the "
                  "separation of its scene")
      ->required();
  sub->add_option("--process", o->process, "process profile: sls-pa12, cnc-pp-pmma or FILE.json")
      ->capture_default_str();
  sub->add_option("--step", o->ex.step_path,
                  "STEP assembly (AP214, mm) of every part, one named product each");
  sub->add_option("--stl", o->ex.stl_path, "binary STL of plates and arm pairs (the printed piece)");
  sub->add_flag("--split", o->ex.split_stl,
                "one STL per part: <stem>-<part>.stl (and one 3MF object per part)");
  sub->add_option(
      "--3mf", o->ex.threemf_path,
      "3MF of the printed piece (unit mm; one object, or one named object per part with --split)");
  sub->add_flag("--fuse", o->ex.fuse,
                "SLS: write the printed piece as one Boolean union of its parts (STL/3MF: one closed solid; "
                "STEP: one product \"one-piece\") instead of the touching part shells");
  sub->add_option("--fuzzy", o->ex.one_piece.fuse.fuzzy_mm,
                  "--fuse: faces closer than this count as touching, mm")
      ->capture_default_str();
  sub->add_option("--spacers", o->ex.spacers_stl_path, "binary STL of the spacers");
  sub->add_option("--dxf-dir", o->ex.dxf_dir, "folder for CNC sheets (DXF, one per sheet; cnc profiles)");
  sub->add_option("--dxf-version", o->dxf_version,
                  "DXF version: r12 (ASCII AC1009) or r2000 (AC1015, LWPOLYLINE)")
      ->check(CLI::IsMember({"r12", "r2000"}, CLI::ignore_case))
      ->capture_default_str();
  sub->add_option("--gcode", o->ex.gcode_dir,
                  "folder for G-code, one <sheet>.nc per CNC sheet (tool-centre paths, step-downs, tabs)");
  sub->add_option("--gcode-dialect", o->gcode_dialect, "G-code dialect: grbl or linuxcnc")
      ->check(CLI::IsMember({"grbl", "linuxcnc"}, CLI::ignore_case))
      ->capture_default_str();
  sub->add_option("--bom", o->ex.bom_csv_path,
                  "bill of materials CSV (+ <stem>-assembly.csv and <stem>.json)");
  sub->add_option(
      "--plan", o->plan,
      "a deployment plan of this design (plan/plan.json from `plan` or `run`): with --bom, the "
      "support posts join the BOM and every spacer, in the BOM and the assembly map, gets the plan "
      "step it goes in at");
  sub->add_option("--report", o->report, "JSON report: files, design-rule checks, timings");
  sub->add_option("--schema", o->ex.step.schema, "STEP schema: AP214, AP203 or AP242")->capture_default_str();
  sub->add_option("--linear-deflection", o->linear_deflection, "STL chord tolerance, mm (default: profile)");
  sub->add_option("--angular-deflection", o->angular_deflection,
                  "STL angle tolerance, rad (default: profile)");
  sub->callback([o, &action] {
    action = [o] {
      io::silence_occt_messages();
      const core::Design d = read_design_for_export(o->design);
      fab::ProcessProfile prof = fab::load_profile(o->process);
      if (o->linear_deflection >= 0) prof.mesh.linear_deflection_mm = o->linear_deflection;
      if (o->angular_deflection >= 0) prof.mesh.angular_deflection_rad = o->angular_deflection;
      prof.validate();
      o->ex.dxf_version = io::parse_dxf_version(o->dxf_version);
      o->ex.gcode_dialect = fab::parse_gcode_dialect(o->gcode_dialect);
      if (!o->plan.empty()) {
        UMBRELLA_REQUIRE(!o->ex.bom_csv_path.empty(),
                         "export: --plan goes with --bom (the plan's order and posts "
                         "are written into the BOM and the assembly map)");
        o->ex.deployment = deployment_order_from_plan(io::read_json(o->plan), o->plan, d.umbrellas.size());
      }
      const fab::ExportReport rep = fab::export_design(d, prof, o->ex);
      for (const auto& f : rep.files) spdlog::info("wrote {}", f);
      if (!rep.rules.checks.empty()) {
        const int bad = rep.rules.failures();
        if (bad > 0) {
          for (const auto& c : rep.rules.checks)
            if (!c.pass)
              spdlog::warn("design rule {} failed for {}: {:.3f} mm (required {:.3f}..{:.3f}) {}", c.rule,
                           c.part, c.measured_mm, c.limit_lo_mm, c.limit_hi_mm, c.against);
        }
        spdlog::info("design rules ({}): {} checks, {} failed", prof.name, rep.rules.checks.size(), bad);
      }
      if (rep.toolpaths.gcode_skipped_back_pockets > 0)
        spdlog::warn(
            "G-code: {} pocket rings on the far face of parts need a second setup and are not in the "
            "programs",
            rep.toolpaths.gcode_skipped_back_pockets);
      if (rep.fused) {
        const fab::OnePiece& op = rep.one_piece;
        spdlog::info(
            "one-piece: {} parts fused into {} solid(s), {} shell(s); volume {:.3f} mm3 (parts {:.3f} mm3)",
            op.parts, op.bodies.size(),
            [&] {
              int n = 0;
              for (const auto& b : op.bodies) n += b.shells;
              return n;
            }(),
            op.volume_mm3, op.parts_volume_mm3);
        if (!op.connected_as_designed())
          spdlog::warn(
              "one-piece: {} solid(s) where the design has {} connected structure(s); {} designed "
              "join(s) not made by the geometry{}{}",
              op.bodies.size(), op.designed_bodies, op.unjoined.size(), op.unjoined.empty() ? "" : ", e.g. ",
              op.unjoined.empty() ? "" : op.unjoined.front());
      }
      spdlog::info(
          "export {} with {}: {} parts for {} umbrellas; solids {:.2f} s, {}STEP {:.2f} s, STL {:.2f} s, "
          "DXF {:.2f} s",
          d.name, prof.name, rep.parts, rep.umbrellas, rep.seconds_solids,
          rep.fused ? fmt::format("fuse {:.2f} s, ", rep.seconds_fuse) : std::string(), rep.seconds_step,
          rep.seconds_stl, rep.seconds_dxf);
      if (!o->report.empty()) io::write_json(o->report, rep.to_json());
      return static_cast<int>(kOk);
    };
  });
}
}  // namespace
UMBRELLA_CLI_COMMAND(60, register_export);

}  // namespace umbrella::cli
