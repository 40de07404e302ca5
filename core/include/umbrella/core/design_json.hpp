#pragma once
// The design file: one versioned JSON document {"format": "umbrella-fab/design", "version": 1}.
// Reading checks the schema and names the bad field ("joints[12].position: expected 3 numbers").
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "umbrella/core/design.hpp"

namespace umbrella::core {

nlohmann::json design_to_json(const Design& d);
/// Throws InvalidInput naming the offending field.
Design design_from_json(const nlohmann::json& j);

/// Reads a design file (plain or gzip-compressed JSON).
Design read_design(const std::string& path);
/// Writes atomically (temporary file + rename).
void write_design(const Design& d, const std::string& path);

}  // namespace umbrella::core
