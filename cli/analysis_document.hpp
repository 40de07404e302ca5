#pragma once
// The analysis document lives in umbrella::simulate (the Python module uses it too); the
// subcommands keep their unqualified names.
#include "deployed_input.hpp"
#include "umbrella/simulate/analysis_document.hpp"

namespace umbrella::cli {
using simulate::analyse_deployment;
using simulate::AnalysisDocument;
using simulate::deployment_path_csv;
}  // namespace umbrella::cli
