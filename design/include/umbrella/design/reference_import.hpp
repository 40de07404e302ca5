#pragma once
// Import of designs made by the authors' original pipeline (method-notes §1): a (gzipped) JSON
// dict with normalised lengths. The import keeps the reference's joint order (joint i of the
// result is vertices[i] of the file) and scales every length by `bbox_diagonal` to millimetres.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/core/design.hpp"

namespace umbrella::design {

/// Converts an already-parsed reference dict. `name` is used for messages and Design::name.
/// Throws InvalidInput with a one-line message naming the bad key / index.
core::Design import_reference(const nlohmann::json& ref, const std::string& name);

/// Reads REF.json or REF.json.gz (gzip detected from the bytes) and converts it.
core::Design import_reference_file(const std::string& path);

}  // namespace umbrella::design
