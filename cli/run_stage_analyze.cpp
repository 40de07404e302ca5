// The analysis stage of `run` (run_stages.hpp).
#include "analysis_document.hpp"
#include "deployed_input.hpp"
#include "motion_document.hpp"
#include "progress.hpp"
#include "run_stages.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/optimization.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/simulate/analysis.hpp"
#include "umbrella/simulate/equilibria.hpp"
#include "umbrella/simulate/spacer_check.hpp"

namespace umbrella::cli::run {
using json = nlohmann::json;

namespace {

// validate/spacers.json: the spacer check (simulate/spacer_check.hpp) of the validated state, per
// spacer and overall; the post length is fab's (s − plate thickness + both sockets' depths).
json spacer_check_json(const simulate::SpacerCheck& c, const simulate::SpacerCheckOptions& o,
                       const fab::ProcessProfile& prof) {
  const double socket = prof.spacer_socket_depth_mm;
  json spacers = json::array(), lost = json::array();
  for (const auto& s : c.spacers) {
    spacers.push_back({{"umbrella", s.umbrella},
                       {"id", fab::umbrella_label(s.umbrella)},
                       {"spacing_mm", s.spacing_mm},
                       {"post_length_mm", s.spacing_mm - prof.plate_thickness_mm + 2 * socket},
                       {"actuator_force_n", s.actuator_force_n},
                       {"compression_n", s.compression_n},
                       {"opening_mm", s.opening_mm},
                       {"contact", s.contact},
                       {"lateral_n", s.lateral_n},
                       {"friction_ratio", s.friction_ratio},
                       {"plate_displacement_mm", s.plate_displacement_mm}});
    if (!s.contact) lost.push_back(fab::umbrella_label(s.umbrella));
  }
  return {{"format", "umbrella-fab/spacer-check"},
          {"version", 1},
          {"units", "mm"},
          {"force_units", "N"},
          {"holds", c.holds},
          {"converged", c.converged},
          {"reason", c.reason},
          {"newton_iterations", c.newton_iterations},
          {"spacer_count", c.spacers.size()},
          {"lost_contact", c.lost_contact},
          {"lost_contact_ids", lost},
          {"in_basin", c.in_basin},
          {"max_joint_displacement_mm", c.max_joint_displacement_mm},
          {"basin_limit_mm", c.basin_limit_mm},
          {"friction_coefficient", o.friction_coefficient},
          {"above_friction", c.above_friction},
          {"max_friction_ratio", c.max_friction_ratio},
          // The fab module's sockets locate both ends of every spacer (0: none, see the profile).
          {"socket_depth_mm", socket},
          // Checked only when the located spacers hold (empty otherwise).
          {"frictionless", c.frictionless_checked
                               ? json{{"converged", c.frictionless_converged},
                                      {"holds", c.frictionless_holds},
                                      {"lost_contact", c.frictionless_lost_contact},
                                      {"max_joint_displacement_mm", c.frictionless_max_joint_displacement_mm},
                                      {"deviation", design::deviation_to_json(c.frictionless_held)}}
                               : json::object()},
          {"deviation_actuated", design::deviation_to_json(c.actuated)},
          {"deviation_spacers", design::deviation_to_json(c.held)},
          {"settings",
           {{"normal_stiffness_n_per_mm", o.spacer.normal_stiffness_n_per_mm},
            {"lateral_stiffness_n_per_mm", o.spacer.lateral_stiffness_n_per_mm},
            {"width_mm", o.spacer.width_mm},
            {"contact_width_mm", o.spacer.contact_width_mm},
            {"contact_tolerance_mm", o.contact_tolerance_mm},
            {"basin_fraction", o.basin_fraction}}},
          {"spacers", spacers}};
}

}  // namespace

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
  // The spacer check first: the analysis below moves the model along the deployment path.
  bar.update(0, "spacer check");
  const fab::ProcessProfile prof = fab::load_profile(c["fabrication"]["process"]);
  simulate::SpacerCheckOptions so;
  so.spacer.width_mm = prof.spacer_width_mm;
  const simulate::SpacerCheck spacers = simulate::spacer_check(d.model, d.scene.options, so);
  io::write_json(p.path("validate/spacers.json"), spacer_check_json(spacers, so, prof));
  // The census (issue 18 item 1): the shapes a builder may end in from rest, the validated one
  // among them. It deploys the design by every standard procedure: the analysis's longest part.
  if (ac["equilibria"].get<bool>()) {
    bar.update(0.05, "equilibria from rest");
    simulate::CensusOptions co;
    co.same_tolerance = c["plan"]["same_tolerance"].get<double>();
    co.stages = c["plan"]["stages"].get<int>();
    const simulate::EquilibriumCensus census =
        simulate::equilibrium_census(d.model.design(), d.scene.options, d.model.state(), co);
    json cj = simulate::census_to_json(census);
    cj["given_state"] = "validate/deployed.json: the optimised design deployed from rest by the plan";
    io::write_json(p.path("validate/equilibria.json"), cj);
  }
  const AnalysisDocument a = analyse_deployment(
      d, eq, modes, intervals, [&bar](double f, const std::string& what) { bar.update(f, what); });
  const std::string svg = simulate::deployment_path_svg(a.path);
  core::write_file_atomically(p.path("validate/path.svg"), [&](std::ostream& os) { os << svg; });
  io::write_json(p.path("validate/analysis.json"), a.report);
  // The path's configurations and the mode shapes, for report.html's 3D view.
  io::write_json(p.path("validate/motion.json"), motion_to_json(d.model, a.path, a.modes));
  bar.finish(str_cat(a.tensile_plates, " of ", a.forces.size(), " plates in tension; ", a.modes.rigid_modes,
                     " rigid modes, lowest non-rigid stiffness ", a.modes.lowest_nontrivial,
                     a.path.has_interior_barrier ? "; bistable" : "", "; spacer check: ",
                     spacers.holds ? "holds"
                                   : str_cat(spacers.lost_contact, " of ", spacers.spacers.size(),
                                             " spacers lose contact")));
}

}  // namespace umbrella::cli::run
