// The deployment report document (see deployment_report.hpp).
#include "umbrella/simulate/deployment_report.hpp"

#include "umbrella/simulate/deployed_state.hpp"

namespace umbrella::simulate {

nlohmann::json deployment_report_document(const DeploymentReport& report, const Scene& scene,
                                          const PhysicalCheck& checks) {
  nlohmann::json rj = deployment_report_to_json(report);
  rj["scene"] = scene_to_json(scene);
  rj["checks"] = {{"ok", checks.ok},
                  {"failures", checks.failures},
                  {"min_edge_ratio", checks.min_edge_ratio},
                  {"max_edge_ratio", checks.max_edge_ratio},
                  {"max_hinge_bound_excursion_rad", checks.max_bound_violation},
                  {"inverted_umbrellas", checks.inverted_umbrellas},
                  {"min_plate_separation_mm", checks.min_plate_separation_mm}};
  return rj;
}

}  // namespace umbrella::simulate
