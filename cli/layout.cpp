// umbrella-fab layout: nest the flat parts of a design onto CNC stock sheets (issue #7).
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/layout.hpp"
#include "umbrella/fab/parts.hpp"
#include "umbrella/fab/process_profile.hpp"

namespace umbrella::cli {

namespace {
void register_layout(CLI::App& app, Action& action) {
  struct Opts {
    std::string design, process = "cnc-pp-pmma", sheet = "1000x600", rotations = "0,90,180,270", output;
    double margin = -1, spacing = -1, accuracy = 0.3;
    unsigned seed = 0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = add_command(
      app, "layout",
      "Nest every flat part (arm pairs, plates; tool-compensated outlines) onto CNC stock sheets with "
      "libnest2d, one set of sheets per material and thickness, and re-check the result (no overlap, "
      "spacing, "
      "margin, each part once). Writes <material>-T<t>-sheetNN.dxf and .svg per sheet and layout.json (mm).",
      "  umbrella-fab layout dome.json --process cnc-pp-pmma --sheet 1000x600 -o layout/\n"
      "  umbrella-fab layout dome.json --sheet 600x400 --margin 8 --spacing 4 --rotations free -o layout/\n");
  sub->add_option("design", o->design, "design file (.json or .json.gz)")->required();
  sub->add_option("--process", o->process, "process profile: cnc-pp-pmma or FILE.json (a cnc profile)")
      ->capture_default_str();
  sub->add_option("--sheet", o->sheet, "stock sheet size WxH, mm")->capture_default_str();
  sub->add_option("--margin", o->margin,
                  "gap between toolpath outlines and the sheet edge, mm (default: tool diameter + profile "
                  "part_spacing_mm)");
  sub->add_option("--spacing", o->spacing,
                  "gap between toolpath outlines of neighbouring parts, mm (default: tool diameter + profile "
                  "part_spacing_mm)");
  sub->add_option("--rotations", o->rotations,
                  "allowed rotations in degrees, comma-separated, or 'free' (15° steps)")
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "0: parts in area order; otherwise ties are shuffled by this seed")
      ->capture_default_str();
  sub->add_option("--accuracy", o->accuracy, "libnest2d search quality in (0, 1] (slower when higher)")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "output folder")->required();
  sub->callback([o, &action] {
    action = [o] {
      const fab::ProcessProfile prof = fab::load_profile(o->process);
      UMBRELLA_REQUIRE(prof.process == fab::Process::Cnc, "--process: ", prof.name,
                       " is not a cnc profile (SLS build-volume layouts are not implemented yet)");
      fab::LayoutOptions opt;
      const auto wh = fab::parse_dimensions(o->sheet, 2, "--sheet");
      opt.sheet_width_mm = wh[0];
      opt.sheet_height_mm = wh[1];
      opt.margin_mm = o->margin;
      opt.spacing_mm = o->spacing;
      opt.rotations_deg = fab::parse_rotations(o->rotations);
      opt.seed = o->seed;
      opt.accuracy = o->accuracy;
      opt.validate();
      const core::Design d = core::read_design(o->design);
      const fab::PartSet parts = fab::build_parts(d, prof);
      fab::LayoutReport rep = fab::nest_cnc_sheets(parts, prof, opt);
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
