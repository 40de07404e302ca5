// umbrella-fab layout: nest the flat parts of a design onto CNC stock sheets, or arrange copies of
// the one-piece print in an SLS build volume (issue #7).
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "fab_options.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/cnc/gcode.hpp"
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"

namespace umbrella::cli {

namespace {
void register_layout(CLI::App& app, Action& action) {
  struct Opts {
    std::string design, process = "cnc-pp-pmma", sheet = "1000x600", bed, rotations = "0,90,180,270", output;
    std::string gcode, gcode_dialect = "grbl";
    double margin = -1, spacing = -1, gap = -1, accuracy = 0.3;
    unsigned seed = 0;
    int copies = 1;
    bool keep_orientation = false, no_spacers = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "layout", "Nest the parts on CNC sheets or in an SLS bed",
      "CNC profiles: nest every flat part (arm pairs, plates; tool-compensated outlines) onto stock sheets "
      "with libnest2d, one set of sheets per material and thickness; writes <material>-T<t>-sheetNN.dxf and "
      ".svg per sheet and layout.json. SLS profiles: arrange --copies copies of the one-piece print and its "
      "spacers in the build volume (footprints nested per height band, bands stacked with the gap, more beds "
      "when needed); writes bedNN.stl, bedNN.3mf (one named object per body), bedNN.svg and bed.json. Every "
      "result is re-checked independently (no overlap, spacing or gap, inside the sheet or bed, each part "
      "once). All lengths mm.",
      "  umbrella-fab layout dome.json --process cnc-pp-pmma --sheet 1000x600 -o layout/\n"
      "  umbrella-fab layout dome.json --sheet 600x400 --margin 8 --spacing 4 --rotations free -o layout/\n"
      "  umbrella-fab layout dome.json --process sls-pa12 --bed 340x340x600 --copies 4 --gap 3 -o bed/\n");
  sub->add_option("design", o->design, "design file (.json or .json.gz)")->required();
  sub->add_option("--process", o->process, "process profile: cnc-pp-pmma, sls-pa12 or FILE.json")
      ->capture_default_str();
  CLI::Option* sheet =
      sub->add_option("--sheet", o->sheet, "CNC: stock sheet size WxH, mm")->capture_default_str();
  CLI::Option* bed =
      sub->add_option("--bed", o->bed, "SLS: build volume WxDxH, mm (default: the profile's bed)");
  sub->add_option(
      "--margin", o->margin,
      "CNC: gap between toolpath outlines and the sheet edge, mm (default: tool diameter + profile "
      "part_spacing_mm); SLS: distance of every body to the bed walls, floor and top (default 0)");
  CLI::Option* spacing = sub->add_option(
      "--spacing", o->spacing,
      "CNC: gap between toolpath outlines of neighbouring parts, mm (default: tool diameter + profile "
      "part_spacing_mm)");
  CLI::Option* gap = sub->add_option(
      "--gap", o->gap, "SLS: smallest distance between printed bodies, mm (default: profile bed_gap_mm)");
  CLI::Option* copies =
      sub->add_option("--copies", o->copies, "SLS: copies of the design to print")->capture_default_str();
  CLI::Option* keep =
      sub->add_flag("--keep-orientation", o->keep_orientation,
                    "SLS: print loose parts as built (default: on their largest face when lower)");
  CLI::Option* nosp = sub->add_flag("--no-spacers", o->no_spacers, "SLS: leave the spacers out");
  sub->add_option("--rotations", o->rotations,
                  "allowed rotations about the vertical in degrees, comma-separated, or 'free' (15° steps)")
      ->capture_default_str();
  CLI::Option* seed = sub->add_option("--seed", o->seed,
                                      "CNC: 0: parts in area order; otherwise ties are shuffled by this seed")
                          ->capture_default_str();
  sub->add_option("--accuracy", o->accuracy, "libnest2d search quality in (0, 1] (slower when higher)")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "output folder")->required();
  CLI::Option* gcode = sub->add_option(
      "--gcode", o->gcode, "CNC: folder for one G-code program per sheet (<sheet>.nc, the DXF's toolpaths)");
  sub->add_option("--gcode-dialect", o->gcode_dialect, "CNC: grbl or linuxcnc")->capture_default_str();
  sub->callback([o, &action, sheet, bed, spacing, gap, copies, keep, nosp, seed, gcode] {
    action = [o, sheet, bed, spacing, gap, copies, keep, nosp, seed, gcode] {
      const fab::ProcessProfile prof = fab::load_profile(o->process);
      const bool sls = prof.process == fab::Process::Sls;
      // Options of the other process are refused rather than silently ignored.
      for (CLI::Option* opt : sls ? std::vector<CLI::Option*>{sheet, spacing, seed, gcode}
                                  : std::vector<CLI::Option*>{bed, gap, copies, keep, nosp})
        UMBRELLA_REQUIRE(opt->count() == 0, opt->get_name(), ": only for ", sls ? "cnc" : "sls",
                         " profiles (--process ", prof.name, " is ", fab::to_string(prof.process), ")");
      const core::Design d = core::read_design(o->design);
      if (sls) {
        fab::BedOptions opt;
        set_bed_size(opt, o->bed, "--bed");
        opt.gap_mm = o->gap;
        opt.margin_mm = o->margin == -1 ? 0.0 : o->margin;  // -1: not given (the CNC default marker)
        opt.copies = o->copies;
        opt.rotations_deg = parse_rotations(o->rotations);
        opt.lay_flat = !o->keep_orientation;
        opt.spacers = !o->no_spacers;
        opt.accuracy = o->accuracy;
        opt.validate();
        const fab::PartSet parts = fab::build_parts(d, prof);
        fab::BedLayout bl = fab::arrange_sls_bed(parts, prof, opt);
        fab::write_bed_layout(parts, prof, bl, o->output);
        for (std::size_t b = 0; b < bl.beds.size(); ++b)
          spdlog::info(
              "bed {}: {} bands, used height {:.1f} mm, density {:.1f} % of the used volume, {:.1f} % "
              "of the bed -> {}, {}",
              b + 1, bl.beds[b].bands.size(), bl.beds[b].used_height_mm, 100 * bl.beds[b].density_used,
              100 * bl.beds[b].density_full, bl.beds[b].stl, bl.beds[b].threemf);
        return static_cast<int>(kOk);
      }
      fab::LayoutOptions opt;
      set_sheet_size(opt, o->sheet, "--sheet");
      opt.margin_mm = o->margin;
      opt.spacing_mm = o->spacing;
      opt.rotations_deg = parse_rotations(o->rotations);
      opt.seed = o->seed;
      opt.accuracy = o->accuracy;
      opt.validate();
      const fab::PartSet parts = fab::build_parts(d, prof);
      const fab::GcodeDialect dialect = fab::parse_gcode_dialect(o->gcode_dialect);
      fab::LayoutReport rep = fab::nest_cnc_sheets(parts, prof, opt);
      if (!o->gcode.empty()) fab::write_layout_gcode(parts, prof, rep, o->gcode, dialect);
      fab::write_layout(parts, prof, rep, o->output);
      for (std::size_t s = 0; s < rep.sheets.size(); ++s)
        spdlog::info(
            "sheet {}: {} {:.1f} mm, {} parts, utilisation {:.1f} %, pile {:.0f} x {:.0f} mm ({:.1f} %) -> "
            "{}",
            s + 1, rep.sheets[s].material, rep.sheets[s].thickness_mm, rep.sheets[s].parts.size(),
            100 * rep.sheets[s].utilisation, rep.sheets[s].pile_width_mm, rep.sheets[s].pile_height_mm,
            100 * rep.sheets[s].pile_utilisation, rep.sheets[s].dxf);
      return static_cast<int>(kOk);
    };
  });
}
}  // namespace
UMBRELLA_CLI_COMMAND(70, register_layout);

}  // namespace umbrella::cli
