#pragma once
// The deployed-state reader lives in umbrella::simulate (the Python module uses it too); the
// subcommands keep their unqualified names.
#include "umbrella/simulate/deployed_input.hpp"

namespace umbrella::cli {
using simulate::check_equilibrium;
using simulate::design_for_scene;
using simulate::Equilibrium;
using simulate::is_deployed_state;
using simulate::load_deployment;
using simulate::LoadedDeployment;
using simulate::require_equilibrium;
}  // namespace umbrella::cli
