#pragma once
// JSON reports and documents: every file we write states its units ("units": "mm").
#include <nlohmann/json.hpp>
#include <string>

namespace umbrella::io {

/// Writes `j` atomically (path "-": to stdout); refuses (InvalidInput) to write a document holding NaN or
/// Inf, so a non-finite number never reaches an output file. `indent` < 0 writes compact JSON.
void write_json(const std::string& path, const nlohmann::json& j, int indent = 1);
/// Reads plain or gzip JSON; throws IoError / InvalidInput with the file name.
nlohmann::json read_json(const std::string& path);
/// First path (e.g. "energy.rod") holding a non-finite number, or "" when all are finite.
std::string find_non_finite(const nlohmann::json& j);

}  // namespace umbrella::io
