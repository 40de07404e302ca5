// umbrella-fab bench layout: the flags of the layout study (studies/layout_study.hpp); the designs
// are read here.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bench.hpp"
#include "fab_options.hpp"
#include "shared.hpp"
#include "umbrella/studies/layout_study.hpp"

namespace umbrella::cli {
namespace {

namespace fs = std::filesystem;

// "hemisphere_5t" for data/reference/hemisphere_5t.json.gz.
std::string design_label(const std::string& path) {
  std::string name = fs::path(path).filename().string();
  for (const char* ext : {".gz", ".json"})
    if (ends_with(name, ext)) name.resize(name.size() - std::string(ext).size());
  return name;
}

void register_bench_layout(CLI::App& bench, Action& action) {
  auto o = std::make_shared<studies::LayoutStudyOptions>();
  auto design_paths = std::make_shared<std::vector<std::string>>();
  auto sheet = std::make_shared<std::string>("1000x600");
  auto rotations = std::make_shared<std::string>("0,90,180,270");
  CLI::App* sub = bench.add_subcommand(
      "layout",
      "Time and utilisation of the CNC sheet nesting and the SLS bed arrangement on each design (plus a "
      "generated 300+ umbrella hemisphere), each against a shelf-packing baseline of the same parts run in "
      "the same process. Writes layout.csv, layout.md and layout.json (mm, s, ratios layout / baseline). "
      "Exit code 4 when a layout or baseline fails other than by a part that does not fit.");
  sub->footer(
      "Examples:\n  umbrella-fab bench layout data/reference/hemisphere_5t.json.gz "
      "data/reference/saddle_5t.json.gz -o study/\n"
      "  umbrella-fab bench layout dome.json --no-large --process cnc-pp-pmma --sheet 600x400 -o study/\n");
  sub->add_option("designs", *design_paths, "design files (.json, or the authors' .json.gz)");
  sub->add_option("-o,--output", o->out, "folder for layout.csv, layout.md and layout.json")->required();
  sub->add_option("--process", o->processes, "process profiles (names or FILE.json), comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--sheet", *sheet, "CNC stock sheet WxH, mm (the `layout` default)")->capture_default_str();
  sub->add_option("--rotations", *rotations, "allowed rotations in degrees, or 'free'")
      ->capture_default_str();
  sub->add_option("--copies", o->copies,
                  "SLS: copies of each design in the bed, comma-separated (one run each)")
      ->delimiter(',')
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  sub->add_flag("--no-large", o->no_large,
                "skip the generated 300+ umbrella design (the 600 mm hemisphere, 15 cells across)");
  sub->callback([o, design_paths, sheet, rotations, &action] {
    action = [o, design_paths, sheet, rotations] {
      const auto wh = parse_dimensions(*sheet, 2, "--sheet");
      o->sheet_width_mm = wh[0];
      o->sheet_height_mm = wh[1];
      o->rotations_deg = parse_rotations(*rotations);
      std::vector<std::pair<std::string, core::Design>> designs;
      for (const auto& path : *design_paths)
        designs.emplace_back(design_label(path), read_design_or_reference(path));
      return exit_code(studies::run_layout_study(*o, std::move(designs)));
    };
  });
}

}  // namespace
UMBRELLA_BENCH_COMMAND(40, register_bench_layout);

}  // namespace umbrella::cli
