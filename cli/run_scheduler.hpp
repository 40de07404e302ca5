#pragma once
// Stage scheduling of `run` (run.hpp): a stage runs unless its stamp in <out>/.stages/ says its
// settings are unchanged and its outputs newer than its inputs; a failing stage is recorded with
// its exit code instead of ending the program.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "run.hpp"

namespace umbrella::cli::run {

struct Stage {
  std::string name;
  std::vector<std::string> inputs;   ///< absolute paths
  std::vector<std::string> outputs;  ///< relative to the output folder
  nlohmann::json settings;
  /// Returns "" or, for a stage whose result is information only, why it is incomplete (a
  /// preview that did not converge); throws when the stage failed.
  std::function<std::string()> body;
};

class StageRunner {
 public:
  StageRunner(RunPaths paths, bool force) : paths_(std::move(paths)), force_(force) {}

  StageRecord run(const Stage& s);

 private:
  std::string stamp_path(const std::string& stage) const;
  bool up_to_date(const Stage& s) const;

  RunPaths paths_;
  bool force_;
};

/// A stage's entry in run.json.
nlohmann::json stage_json(const StageRecord& r);

}  // namespace umbrella::cli::run
