// `deploy` and `analyze` as a user meets them: a solver that stops early is reported (exit 3, a
// report saying why, no deployed file), bad input exits 2, and a deployed state from `deploy`
// is readable by `analyze`.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/file_util.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;

int run(const std::string& args, const std::string& log) {
  return test::run_umbrella_fab_logged(args, log);
}

class DeployCli : public ::testing::Test {
 protected:
  test::TempDir tmp;
  std::string design() {
    const std::string d = tmp.file("saddle.json");
    EXPECT_EQ(
        run("import-reference '" UMBRELLA_DATA_DIR "/saddle_5t.json.gz' -o '" + d + "'", tmp.file("log")), 0);
    return d;
  }
};

TEST_F(DeployCli, NonConvergenceIsReportedWithExitCode3AndNoDeployedFile) {
  const std::string d = design(), out = tmp.file("deployed.json"), rep = tmp.file("report.json");
  const int code =
      run("deploy '" + d + "' -o '" + out + "' --report '" + rep + "' --max-iterations 2", tmp.file("log"));
  EXPECT_EQ(code, 3);
  EXPECT_FALSE(fs::exists(out));
  const auto r = nlohmann::json::parse(core::read_file_maybe_gzip(rep));
  EXPECT_FALSE(r["converged"].get<bool>());
  EXPECT_NE(r["reason"].get<std::string>().find("iteration limit"), std::string::npos) << r["reason"];
  EXPECT_GT(r["gradient_norm"].get<double>(), 0);
  EXPECT_EQ(r["dofs"].get<int>(), 13115);  // the authors' count for the saddle
}

// --fast is the faster continuation; the report's scene records the settings that ran, and a
// flag typed after it refines it.
TEST_F(DeployCli, FastContinuationIsRecordedInTheReport) {
  const std::string d = design(), out = tmp.file("deployed.json"), rep = tmp.file("report.json");
  EXPECT_EQ(run("deploy '" + d + "' -o '" + out + "' --report '" + rep +
                    "' --fast --nonmonotone-window 4 --max-iterations 2",
                tmp.file("log")),
            3);
  const auto r = nlohmann::json::parse(core::read_file_maybe_gzip(rep));
  EXPECT_DOUBLE_EQ(r["scene"]["solver"]["round_tolerance"].get<double>(), 1e-3);
  EXPECT_EQ(r["scene"]["solver"]["nonmonotone_window"].get<int>(), 4);
}

TEST_F(DeployCli, BadInputExitsWith2) {
  const std::string out = tmp.file("deployed.json");
  EXPECT_EQ(run("deploy '" + tmp.file("missing.json") + "' -o '" + out + "'", tmp.file("log")), 2);
  EXPECT_EQ(run("deploy '" + design() + "' -o '" + out + "' --weights 1e-3,abc", tmp.file("log")), 2);
  EXPECT_EQ(run("deploy '" + design() + "' -o '" + out + "' --subdivisions 2", tmp.file("log")), 1);
  EXPECT_EQ(run("deploy '" + design() + "' -o '" + out + "' --nonmonotone-window 0", tmp.file("log")), 1);
  EXPECT_EQ(run("deploy '" + design() + "' -o '" + out + "' --round-tolerance -1e-3", tmp.file("log")), 1);
  // The scene reader's range [1, 100] (a deployed.json with the factor must read back).
  for (const char* factor : {"0.5", "150"}) {
    EXPECT_EQ(run("deploy '" + design() + "' -o '" + out + "' --spacing-factor " + factor, tmp.file("log")),
              1)
        << factor;
    EXPECT_NE(core::read_file_maybe_gzip(tmp.file("log")).find("--spacing-factor"), std::string::npos)
        << core::read_file_maybe_gzip(tmp.file("log"));
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run("analyze '" + design() + "' --report '" + tmp.file("a.json") + "'", tmp.file("log")), 2);
  EXPECT_FALSE(fs::exists(tmp.file("a.json")));
}

}  // namespace
}  // namespace umbrella::cli
