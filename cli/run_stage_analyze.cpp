// The analysis stage of `run` (run_stages.hpp).
#include "analysis_document.hpp"
#include "deployed_input.hpp"
#include "motion_document.hpp"
#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/analysis.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

void stage_analyze(const RunPaths& p, const RunOptions& o, const json& c) {
  const json& ac = c["analysis"];
  const int modes = ac[o.quick ? "quick_modes" : "modes"].get<int>();
  const int intervals = ac[o.quick ? "quick_path_intervals" : "path_intervals"].get<int>();
  UMBRELLA_REQUIRE(modes >= 1 && modes <= 200, "analysis.modes must be in 1..200");
  UMBRELLA_REQUIRE(intervals >= 2 && intervals <= 1000, "analysis.path_intervals must be in 2..1000");
  const std::string state = p.path("validate/deployed.json");
  LoadedDeployment d = load_deployment(state);
  const Equilibrium eq = require_equilibrium(d, state, "the analysis");
  Progress bar("analyze");
  const AnalysisDocument a = analyse_deployment(
      d, eq, modes, intervals, [&bar](double f, const std::string& what) { bar.update(f, what); });
  const std::string svg = simulate::deployment_path_svg(a.path);
  core::write_file_atomically(p.path("validate/path.svg"), [&](std::ostream& os) { os << svg; });
  io::write_json(p.path("validate/analysis.json"), a.report);
  // The path's configurations and the mode shapes, for report.html's 3D view.
  io::write_json(p.path("validate/motion.json"), motion_to_json(d.model, a.path, a.modes));
  bar.finish(str_cat(a.tensile_plates, " of ", a.forces.size(), " plates in tension; ", a.modes.rigid_modes,
                     " rigid modes, lowest non-rigid stiffness ", a.modes.lowest_nontrivial,
                     a.path.has_interior_barrier ? "; bistable" : ""));
}

}  // namespace umbrella::cli::run
