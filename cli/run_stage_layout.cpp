// The layout stage of `run` (run_stages.hpp).
#include "fab_options.hpp"
#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/fab/parts/parts.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

void stage_layout(const RunPaths& p, const fab::ProcessProfile& prof, const json& c) {
  const core::Design d = core::read_design(p.path("optimize/design.json"));
  const fab::PartSet parts = fab::build_parts(d, prof);
  const json& fc = c["fabrication"];
  if (prof.process == fab::Process::Cnc) {
    fab::LayoutOptions opt;
    set_sheet_size(opt, fc["sheet"], "fabrication.sheet");
    opt.rotations_deg = parse_rotations(fc["rotations"]);
    opt.validate();
    Progress bar("layout");
    bar.update(0.05, "nesting");
    fab::LayoutReport rep = fab::nest_cnc_sheets(parts, prof, opt);
    // One program per nested sheet (grbl), listed in layout.json.
    fab::write_layout_gcode(parts, prof, rep, p.path("layout"));
    fab::write_layout(parts, prof, rep, p.path("layout"));
    bar.finish(str_cat(rep.sheets.size(), " sheet(s), utilisation ", 100 * rep.utilisation, " %"));
  } else {
    // SLS: copies of the one-piece print and its spacers packed in height bands of the build
    // volume (fab/bed_layout.hpp), re-checked by its validator.
    fab::BedOptions opt;
    set_bed_size(opt, fc["bed"], "fabrication.bed");
    opt.copies = fc["copies"].get<int>();
    UMBRELLA_REQUIRE(opt.copies >= 1 && opt.copies <= 1000, "fabrication.copies must be in 1..1000");
    opt.validate();
    Progress bar("layout");
    bar.update(0.05, str_cat("packing ", opt.copies, " cop", opt.copies == 1 ? "y" : "ies"));
    fab::BedLayout L = fab::arrange_sls_bed(parts, prof, opt);
    fab::write_bed_layout(parts, prof, L, p.path("layout"));
    bar.finish(str_cat(L.beds.size(), " bed(s), density ", 100 * L.density_used, " % of the used volume"));
  }
}

std::string layout_output(const fab::ProcessProfile& prof) {
  return prof.process == fab::Process::Cnc ? "layout/layout.json" : "layout/bed.json";
}

}  // namespace umbrella::cli::run
