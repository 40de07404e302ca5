#pragma once
// Runs a shell command for the CLI tests: standard output and error captured together, the exit
// code returned (−1 when the command could not start or did not exit normally).
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace umbrella::test {

inline int run_command(const std::string& cmd, std::string* output) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  if (output) *output = out;
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace umbrella::test
