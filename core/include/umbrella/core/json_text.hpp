#pragma once
// Reading JSON documents so that every defect of the text is the user's input error, named: the
// one helper behind every reader (design, scene, run config, process profiles, reference
// import, deployed state, reports).
#include <nlohmann/json.hpp>
#include <string>

namespace umbrella::core {

/// Parses JSON `text` read from `file`. A syntax error throws nlohmann::json::parse_error as the
/// library does (callers word it); a number out of the range of a double (1e999999, which the
/// library reports as out_of_range.406) throws InvalidInput naming the file, the field
/// ("params.thickness_mm", "joints[3].position[1]"), the number and its line and column.
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

/// Reads a plain or gzip JSON file: read_file_maybe_gzip, then parse_json_text; a syntax error
/// becomes InvalidInput "<file>: not valid JSON (...)".
nlohmann::json read_json_file(const std::string& path);

}  // namespace umbrella::core
