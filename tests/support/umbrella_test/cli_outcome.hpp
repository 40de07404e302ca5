#pragma once
// Runs the built umbrella-fab (UMBRELLA_CLI) for the CLI tests with its two streams kept apart, so
// that a test can tell the data a command prints (stdout) from its messages (stderr).
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "umbrella_test/temp_dir.hpp"

namespace umbrella::test {

struct CliOutcome {
  int code = -1;  ///< exit code; −1 when the program did not exit normally
  std::string out, err;
};

inline std::string shell_quoted(const std::string& s) {
  return "'" + s + "'";
}

/// `env umbrella-fab args` through the shell; stdout and stderr go to files in `tmp`, which are
/// read and removed.
inline CliOutcome run_umbrella_fab(const TempDir& tmp, const std::string& args, const std::string& env = "") {
  const std::string out = tmp.file(".stdout"), err = tmp.file(".stderr");
  const std::string cmd = env + " " + shell_quoted(UMBRELLA_CLI) + " " + args + " >" + shell_quoted(out) +
                          " 2>" + shell_quoted(err);
  const int status = std::system(cmd.c_str());
  CliOutcome r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// `umbrella-fab args` through the shell with both streams written to the file `log` (what a
/// failing test prints); returns the exit code (−1 when the program did not exit normally).
inline int run_umbrella_fab_logged(const std::string& args, const std::string& log) {
  const std::string cmd = shell_quoted(UMBRELLA_CLI) + " " + args + " >" + shell_quoted(log) + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace umbrella::test
