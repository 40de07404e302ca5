// optimize --reachable (issue 18, item 3) as a user meets it: bad round settings are clear errors
// (exit 2) before any solve, for `optimize` and for `run`'s optimize.reachable_* settings.
#include <gtest/gtest.h>
#include <fstream>
#include <string>

#include "umbrella/core/file_util.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {

using test::run_umbrella_fab_logged;

const std::string kReleasedSaddle =
    UMBRELLA_SOURCE_DIR "/tests/simulate/data/saddle_optimized_released.json.gz";

class ReachableCli : public ::testing::Test {
 protected:
  test::TempDir tmp;
  // Exit code and log of `optimize` on the saddle fixture with `flags`.
  int optimize(const std::string& flags, std::string& log) {
    const std::string out = tmp.file("opt.json"), log_file = tmp.file("log");
    const int rc =
        run_umbrella_fab_logged("optimize '" + kReleasedSaddle + "' -o '" + out + "' " + flags, log_file);
    log = core::read_file_maybe_gzip(log_file);
    return rc;
  }
};

TEST_F(ReachableCli, BadRoundSettingsExitTwoBeforeAnySolve) {
  struct Case {
    std::string flags, says;
  };
  const Case cases[] = {
      {"--reachable-every 5", "--reachable-every needs --reachable"},
      {"--reachable-supports 3", "--reachable-supports needs --reachable"},
      {"--reachable --reachable-every 0", "every 0 is not in 1..100000"},
      {"--reachable --reachable-rounds 0", "max_rounds 0 is not in 1..1000"},
      {"--reachable --reachable-supports 2", "2 is not a number of supports in 3..1000"},
      {"--reachable --reachable-supports three", "\"three\" is not a number of supports (or none)"},
      {"--reachable --reachable-algorithm bfgs", "bfgs"},
      {"--reachable --reachable-min-stiffness 2", "min_stiffness_ratio 2 is not in [0, 1]"},
  };
  for (const Case& c : cases) {
    std::string log;
    EXPECT_EQ(optimize(c.flags, log), 2) << c.flags << "\n" << log;
    EXPECT_NE(log.find(c.says), std::string::npos) << c.flags << "\n" << log;
    EXPECT_EQ(log.find("optimising"), std::string::npos) << c.flags << ": a solve started\n" << log;
  }
}

TEST_F(ReachableCli, RunConfigTypesAreChecked) {
  const std::string config = tmp.file("config.json");
  std::ofstream(config) << R"({"optimize": {"reachable": "yes"}})";
  EXPECT_EQ(run_umbrella_fab_logged(
                "run '" + kReleasedSaddle + "' -o '" + tmp.file("out") + "' --config '" + config + "'",
                tmp.file("log")),
            2);
  const std::string log = core::read_file_maybe_gzip(tmp.file("log"));
  EXPECT_NE(log.find("optimize.reachable"), std::string::npos) << log;
}

}  // namespace
}  // namespace umbrella::cli
