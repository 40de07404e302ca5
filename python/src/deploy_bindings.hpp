#pragma once
// The Python Deployment: a model at a deployed state, the scene it is an equilibrium of and,
// when it was deployed here, the report of that deployment.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "umbrella/simulate/deployed_input.hpp"

namespace umbrella::python {

struct PyDeployment {
  simulate::LoadedDeployment state;
  std::optional<simulate::DeploymentReport> report;  ///< none for a state read from a file
  nlohmann::json report_json;                        ///< the `deploy --report` document, or null
  std::string source = "the deployment";             ///< how messages name it (its file when read)
};

}  // namespace umbrella::python
