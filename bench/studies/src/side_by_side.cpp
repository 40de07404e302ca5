#include "umbrella/studies/side_by_side.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#ifdef _OPENMP
#include <omp.h>
#endif

namespace umbrella::studies {
namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Captured {
  int exit_code = -1;
  int signal = 0;
  std::string out;
};

// Runs a shell command and captures its standard output (its stderr is discarded).
Captured capture(const std::string& command) {
  Captured c;
  FILE* p = popen((command + " 2>/dev/null").c_str(), "r");
  if (!p) return c;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) c.out.append(buf, n);
  const int status = pclose(p);
  if (WIFEXITED(status)) c.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) c.signal = WTERMSIG(status);
  // A shell that ran the program as its child reports a signal as 128 + its number.
  if (c.exit_code > 128) c.signal = c.exit_code - 128;
  return c;
}

std::string failure(const Captured& c, const std::string& what) {
  if (c.signal == SIGILL)
    return what + ": illegal instruction (the binary was built for another CPU, e.g. with AVX-512)";
  if (c.signal != 0) return str_cat(what, ": killed by signal ", c.signal);
  if (c.exit_code < 0) return what + ": could not be started";
  return str_cat(what, ": exit code ", c.exit_code);
}
}  // namespace

ExternalRun run_reference_binary(const std::string& binary, const std::string& design, int threads) {
  ExternalRun r;
  const Captured c = capture(str_cat(shell_quote(binary), " --design ", shell_quote(design),
                                     " --pipeline ablation --runs 1 --threads ", threads));
  if (c.exit_code != 0 || c.signal != 0) {
    r.error = failure(c, "the reference binary");
    return r;
  }
  try {
    // One JSON line (the last non-empty line of stdout).
    std::istringstream in(c.out);
    std::string line, last;
    while (std::getline(in, line))
      if (line.find('{') != std::string::npos) last = line;
    const auto j = nlohmann::json::parse(last);
    r.solve_s = j.at("solve_seconds").at("median").get<double>();
    r.newton_iterations = j.at("newton_iterations").at("total").get<int>();
    for (const auto& k : j.at("newton_iterations").at("per_round")) r.per_round.push_back(k.get<int>());
    r.ok = true;
  } catch (const std::exception& e) {
    r.error = std::string("the reference binary's output could not be read: ") + e.what();
  }
  return r;
}

ExternalRun run_baseline_binary(const std::string& binary, const std::string& design_json, int threads,
                                const std::string& scratch_dir) {
  ExternalRun r;
  std::filesystem::create_directories(scratch_dir);
  const std::string report = scratch_dir + "/baseline-report.json";
  const Captured c = capture(str_cat(
      "OMP_NUM_THREADS=", threads, " ", shell_quote(binary), " -q deploy ", shell_quote(design_json), " -o ",
      shell_quote(scratch_dir + "/baseline-deployed.json"), " --report ", shell_quote(report)));
  if (c.exit_code != 0 || c.signal != 0) {
    r.error = failure(c, "the baseline binary");
    return r;
  }
  try {
    const auto j = nlohmann::json::parse(core::read_file_maybe_gzip(report));
    r.solve_s = j.at("wall_time_s").get<double>();
    r.newton_iterations = j.at("newton_iterations").get<int>();
    r.ok = true;
  } catch (const std::exception& e) {
    r.error = std::string("the baseline's report could not be read: ") + e.what();
  }
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void set_threads(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(std::max(1, threads));
#else
  (void)threads;
#endif
}

}  // namespace umbrella::studies
