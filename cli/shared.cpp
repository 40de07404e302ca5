// Pieces several subcommands share (see shared.hpp).
#include "shared.hpp"

#include <sstream>

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::cli {

core::Design read_design_or_reference(const std::string& path) {
  const nlohmann::json j = nlohmann::json::parse(core::read_file_maybe_gzip(path), nullptr, false);
  if (!j.is_discarded() && j.is_object() && j.value("format", "") == "umbrella-fab/design")
    return core::read_design(path);
  return design::import_reference_file(path);  // the authors' format (it says what is missing)
}

ObjectiveTerms parse_objective(const std::string& list) {
  ObjectiveTerms t;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "fit")
      t.fit = true;
    else if (item == "energy")
      t.energy = true;
    else if (item == "force")
      t.force = true;
    else
      throw InvalidInput(str_cat("--objective: \"", item, "\" is not one of fit, energy, force"));
  }
  UMBRELLA_REQUIRE(t.fit || t.energy || t.force, "--objective: no term selected");
  return t;
}

std::string ObjectiveTerms::str() const {
  std::string s;
  for (const auto& [on, name] :
       {std::pair{fit, "fit"}, std::pair{energy, "energy"}, std::pair{force, "force"}})
    if (on) s += (s.empty() ? "" : ",") + std::string(name);
  return s;
}

}  // namespace umbrella::cli
