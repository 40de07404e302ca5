#pragma once
// The deployment report as `deploy --report` writes it and the Python module returns it:
// deployment_report_to_json, the scene the deployment modelled and the physical checks of its
// final state.
#include <nlohmann/json.hpp>

#include "umbrella/simulate/physical_checks.hpp"
#include "umbrella/simulate/scene.hpp"

namespace umbrella::simulate {

nlohmann::json deployment_report_document(const DeploymentReport& report, const Scene& scene,
                                          const PhysicalCheck& checks);

}  // namespace umbrella::simulate
