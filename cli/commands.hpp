#pragma once
// Subcommand registration. Each subcommand lives in its own file and adds itself to the app;
// its action returns the process exit code (0 ok, 2 bad input, 3 solver did not converge).
// Exceptions are mapped by main(): InvalidInput/IoError -> 2, SolverError -> 3, others -> 4.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace umbrella::cli {

enum ExitCode { kOk = 0, kUsage = 1, kBadInput = 2, kNotConverged = 3, kInternal = 4 };

/// Global options shared by all subcommands.
struct GlobalOptions {
  std::string log_level = "info";
  bool quiet = false;
};

/// A subcommand's action; main() runs the one the user selected.
using Action = std::function<int()>;

/// Adds a subcommand with its help text and examples; returns it to add options.
CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description,
                      const std::string& examples);

void register_import_reference(CLI::App& app, Action& action);

}  // namespace umbrella::cli
