#pragma once
// Small pieces several subcommands share (the `run` pipeline reuses what the single-stage
// commands write, so both produce the same files).
#include <nlohmann/json.hpp>
#include <string>

#include "umbrella/design/design_summary.hpp"

namespace umbrella::cli {

inline bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// A design from a file: our design format (umbrella-fab/design) or one of the authors' designs
/// (their JSON, optionally gzipped). Throws InvalidInput/IoError naming the file.
core::Design read_design_or_reference(const std::string& path);

/// The terms of the height optimisation an `--objective` list switches on ("fit,energy,force";
/// `optimize` and `run` share the syntax). Throws InvalidInput for an unknown or empty list.
struct ObjectiveTerms {
  bool fit = false, energy = false, force = false;
  /// The canonical list ("fit,energy,force" order) of the terms that are on.
  std::string str() const;
};
ObjectiveTerms parse_objective(const std::string& list);

/// The `design --summary` document (now in umbrella::design, the Python module writes it too).
using design::design_summary_json;

}  // namespace umbrella::cli
