// The export stage of `run` (run_stages.hpp).
#include "plan_files.hpp"
#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella::cli::run {

std::vector<std::string> export_outputs(const fab::ProcessProfile& prof) {
  std::vector<std::string> out{"fab/umbrella.step", "fab/bom.csv", "fab/bom.json", "fab/export.json"};
  if (prof.process == fab::Process::Sls) {
    out.push_back("fab/umbrella.stl");
    out.push_back("fab/spacers.stl");
  }
  return out;
}

void stage_export(const RunPaths& p, const fab::ProcessProfile& prof, const std::string& plan_file) {
  io::silence_occt_messages();
  const core::Design d = core::read_design(p.path("optimize/design.json"));
  fab::ExportOptions ex;
  ex.step_path = p.path("fab/umbrella.step");
  ex.bom_csv_path = p.path("fab/bom.csv");
  if (prof.process == fab::Process::Sls) {
    ex.stl_path = p.path("fab/umbrella.stl");
    ex.spacers_stl_path = p.path("fab/spacers.stl");
  } else {
    ex.dxf_dir = p.path("fab/dxf");
  }
  ex.deployment = deployment_order_from_plan(io::read_json(p.path(plan_file)), plan_file, d.umbrellas.size());
  Progress bar("export");
  bar.update(0.05, str_cat(d.umbrellas.size(), " umbrellas with ", prof.name));
  const fab::ExportReport rep = fab::export_design(d, prof, ex);
  io::write_json(p.path("fab/export.json"), rep.to_json());
  bar.finish(str_cat(rep.parts, " parts; design rules: ", rep.rules.checks.size(), " checks, ",
                     rep.rules.failures(), " failed"));
}

}  // namespace umbrella::cli::run
