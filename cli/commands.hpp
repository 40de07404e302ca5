#pragma once
// Subcommand registration. Each subcommand lives in its own cli/<name>.cpp file and registers
// itself with UMBRELLA_CLI_COMMAND(order, function); main() adds them in `order` (the order of
// the pipeline in --help). A subcommand's callback stores the action to run in `action`; the
// action returns the exit code: 0 ok, 2 bad input, 3 solver did not converge. Exceptions are
// mapped by main(): InvalidInput/IoError -> 2, SolverError -> 3, anything else -> 4.
#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <string>

namespace umbrella::cli {

enum ExitCode { kOk = 0, kUsage = 1, kBadInput = 2, kNotConverged = 3, kInternal = 4 };

using Action = std::function<int()>;
using Registrar = void (*)(CLI::App& app, Action& action);

/// Adds a subcommand: `summary` is its line in the parent's list (at most ~48 characters, what it
/// does), `description` the full text of `NAME --help`, `examples` an "Examples:" footer.
CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& summary,
                      const std::string& description, const std::string& examples);

/// The exit code of a failure: InvalidInput/IoError -> 2, SolverError -> 3, anything else -> 4.
int exit_code_for(const std::exception& e);

/// Called by UMBRELLA_CLI_COMMAND at static-initialisation time.
bool register_command(int order, Registrar r);

}  // namespace umbrella::cli

#define UMBRELLA_CLI_COMMAND(order, fn) \
  static const bool fn##_registered_ = ::umbrella::cli::register_command(order, fn)
