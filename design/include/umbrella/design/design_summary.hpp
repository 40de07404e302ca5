#pragma once
// The summary of a design made from a target, as `design --summary`, `run` (design/summary.json)
// and the Python module write it (units mm): counts, grid, scale factors, flattening quality.
#include <nlohmann/json.hpp>

#include "umbrella/design/from_target.hpp"

namespace umbrella::design {

nlohmann::json design_summary_json(const DesignResult& r);

}  // namespace umbrella::design
