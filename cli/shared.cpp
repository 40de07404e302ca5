// Pieces several subcommands share (see shared.hpp).
#include "shared.hpp"

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::cli {

core::Design read_design_or_reference(const std::string& path) {
  const nlohmann::json j = nlohmann::json::parse(core::read_file_maybe_gzip(path), nullptr, false);
  if (!j.is_discarded() && j.is_object() && j.value("format", "") == "umbrella-fab/design")
    return core::read_design(path);
  return design::import_reference_file(path);  // the authors' format (it says what is missing)
}

}  // namespace umbrella::cli
