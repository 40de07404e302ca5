#pragma once
// The `run` pipeline: target surface -> design -> preview deployment -> optimisation -> validation
// (pinned, no attraction) -> analysis -> fabrication files -> layout -> report.html. Each stage
// writes into its own folder of the output directory and records a stamp (its settings and
// outputs) in <out>/.stages/; a stage is skipped when its stamp matches the current settings and
// its outputs are newer than its inputs, so an interrupted run resumes where it stopped.
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace umbrella::cli::run {

/// The pipeline's settings: built-in defaults, then --config FILE (same keys; unknown keys and
/// wrong types are errors naming the key), then command-line flags.
nlohmann::json default_config();
/// Merges `user` over `base`; every key of `user` must exist in `base` with the same JSON type
/// (numbers: any number). Throws InvalidInput naming the path of the offending key.
nlohmann::json merge_config(const nlohmann::json& base, const nlohmann::json& user, const std::string& where);

/// Folder layout of one run.
struct RunPaths {
  std::string root;
  std::string path(const std::string& relative) const;
};

struct StageRecord {
  std::string name;
  bool skipped = false;
  double seconds = 0;
  std::vector<std::string> outputs;  ///< relative to the output folder
  /// "ran", "up to date", "not converged" (a preview: information, the run goes on), "failed"
  /// (the run stops after it) or "not run" (a stage after a failure).
  std::string status = "ran";
  std::string message;       ///< why it failed or did not converge
  int exit_code = 0;         ///< of a failed stage
  std::exception_ptr error;  ///< what a failed stage threw
  /// Its outputs are there and belong to this run (not left by an older one).
  bool usable() const { return status == "ran" || status == "up to date" || status == "not converged"; }
};

struct RunOptions {
  std::string input;   ///< target surface, design .json or authors' .json.gz
  std::string output;  ///< output folder
  nlohmann::json config;
  bool quick = false;
  bool force = false;
};

/// Runs (or resumes) the pipeline; returns the exit code: 0, or that of the first stage that
/// failed (2 bad input, 3 a solve that did not converge). A preview that does not converge is
/// recorded and the run goes on; a failing stage stops it, and report.html is written with what
/// ran. Writes <out>/run.json with the stages (status, times), key figures and the settings.
int run_pipeline(const RunOptions& options);

/// Writes <out>/report.html from the outputs of the stages that ran (run_summary["stages"] says
/// which; called by the last stage).
void write_report(const RunPaths& paths, const nlohmann::json& run_summary);
/// The run summary's validated deviation (the optimised design deployed from rest) is larger than
/// the preview's (the initial design): another equilibrium than the one the optimiser tracked.
bool optimized_worse_than_initial(const nlohmann::json& run_summary);

}  // namespace umbrella::cli::run
