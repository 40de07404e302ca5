// The umbrella-fab program as a user meets it: exit codes (0 ok, 1 usage, 2 bad input), help with
// examples, --version, --quiet, and no output file created or damaged when a run fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "umbrella/core/design_json.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;

const std::string kDome = std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz";
const std::string kSaddle = std::string(UMBRELLA_DATA_DIR) + "/saddle_5t.json.gz";

using Outcome = test::CliOutcome;

class Cli : public ::testing::Test {
 protected:
  test::TempDir tmp;

  /// Runs `umbrella-fab <args>` through the shell; stdout and stderr are kept apart.
  Outcome run(const std::string& args) { return test::run_umbrella_fab(tmp, args); }
  std::string q(const std::string& path) const { return "'" + path + "'"; }
  /// The command's output is everything it printed (spdlog and CLI11 use both streams).
  static std::string all(const Outcome& r) { return r.out + r.err; }
};

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

/// Subcommand names listed by `umbrella-fab --help` (so that every future command is covered).
std::vector<std::string> listed_subcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool in_list = false;
  while (std::getline(in, line)) {
    if (line.rfind("Subcommands:", 0) == 0 || line.rfind("SUBCOMMANDS:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list) continue;
    if (line.size() < 3 || line[0] != ' ' || line[2] == ' ') break;
    names.push_back(line.substr(2, line.find(' ', 2) - 2));
  }
  return names;
}

TEST_F(Cli, VersionPrintsNameAndVersion) {
  const Outcome r = run("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_CONTAINS(all(r), "umbrella-fab 0.");
}

TEST_F(Cli, HelpListsImportReference) {
  const Outcome r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_CONTAINS(all(r), "import-reference");
  EXPECT_CONTAINS(all(r), "--quiet");
  EXPECT_CONTAINS(all(r), "--log-level");
}

TEST_F(Cli, EverySubcommandHelpHasExamples) {
  const auto names = listed_subcommands(all(run("--help")));
  ASSERT_FALSE(names.empty());
  EXPECT_NE(std::find(names.begin(), names.end(), "import-reference"), names.end());
  for (const auto& name : names) {
    const Outcome r = run(name + " --help");
    EXPECT_EQ(r.code, 0) << name;
    EXPECT_CONTAINS(all(r), "Examples");
    EXPECT_CONTAINS(all(r), "umbrella-fab " + name);
  }
}

TEST_F(Cli, UsageErrorsExitWithOne) {
  for (const std::string& args : std::vector<std::string>{
           "", "--no-such-option import-reference " + q(kDome) + " -o " + q(tmp.file("x.json")),
           "no-such-command", "import-reference " + q(kDome), "import-reference -o " + q(tmp.file("x.json")),
           "import-reference " + q(kDome) + " -o " + q(tmp.file("x.json")) + " --bogus",
           "--log-level loud import-reference " + q(kDome) + " -o " + q(tmp.file("x.json"))}) {
    const Outcome r = run(args);
    EXPECT_EQ(r.code, 1) << "umbrella-fab " << args << "\n" << all(r);
    EXPECT_FALSE(all(r).empty()) << "a usage error must say what is wrong: " << args;
  }
  EXPECT_TRUE(tmp.entries().empty()) << "a usage error wrote a file";
}

TEST_F(Cli, ImportWritesDesignAndSummary) {
  const std::string design = tmp.file("out/dome/design.json"), summary = tmp.file("out/dome/summary.json");
  const Outcome r = run("import-reference " + q(kDome) + " -o " + q(design) + " --summary " + q(summary));
  ASSERT_EQ(r.code, 0) << all(r);
  EXPECT_CONTAINS(all(r), "37 umbrellas, 344 joints, 414 segments");
  const core::Design d = core::read_design(design);
  EXPECT_EQ(d.umbrellas.size(), 37u);
  EXPECT_EQ(d.joints.size(), 344u);
  EXPECT_EQ(d.segments.size(), 414u);
  const auto s = nlohmann::json::parse(test::read_text(summary));
  EXPECT_EQ(s.at("units"), "mm");
  EXPECT_EQ(s.at("umbrellas"), 37);
  EXPECT_EQ(s.at("joints"), 344);
  EXPECT_EQ(s.at("segments"), 414);
  EXPECT_NEAR(s.at("thickness_mm").get<double>(), 3.0, 1e-9);
  EXPECT_EQ(std::vector<std::string>{"out"}, tmp.entries());
}

TEST_F(Cli, ImportSaddle) {
  const std::string design = tmp.file("saddle.json");
  const Outcome r = run("import-reference " + q(kSaddle) + " -o " + q(design));
  ASSERT_EQ(r.code, 0) << all(r);
  const core::Design d = core::read_design(design);
  EXPECT_EQ(d.umbrellas.size(), 32u);
  EXPECT_EQ(d.joints.size(), 297u);
  EXPECT_EQ(d.segments.size(), 356u);
}

TEST_F(Cli, QuietPrintsNothingOnSuccessButStillReportsErrors) {
  const Outcome loud = run("import-reference " + q(kDome) + " -o " + q(tmp.file("a.json")));
  ASSERT_EQ(loud.code, 0);
  EXPECT_CONTAINS(all(loud), "imported");
  const Outcome quiet = run("--quiet import-reference " + q(kDome) + " -o " + q(tmp.file("b.json")));
  ASSERT_EQ(quiet.code, 0);
  EXPECT_EQ(all(quiet), "");
  EXPECT_TRUE(fs::exists(tmp.file("b.json")));
  const Outcome quiet_fail =
      run("-q import-reference " + q(tmp.file("missing.json")) + " -o " + q(tmp.file("c.json")));
  EXPECT_EQ(quiet_fail.code, 2);
  EXPECT_CONTAINS(all(quiet_fail), "missing.json");
}

TEST_F(Cli, LogLevelWarnHidesInfo) {
  const Outcome r = run("--log-level warn import-reference " + q(kDome) + " -o " + q(tmp.file("a.json")));
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(all(r), "");
}

// ---- failures: exit code 2, a one-line message, and no output written -----------------------
struct BadCase {
  std::string name, content, expected;  ///< file name, bytes written to it, part of the message
};

std::vector<BadCase> bad_cases() {
  const std::string dome_gz = test::read_text(kDome);
  return {{"notes.json", "not json at all", "not valid JSON"},
          {"plain.json.gz", "{\"vertices\": []}", "not a gzip file"},
          {"cut.json.gz", dome_gz.substr(0, dome_gz.size() / 3), "truncated gzip file"},
          {"array.json", "[1, 2, 3]", "not a JSON object"},
          {"nan.json", "{\"bbox_diagonal\": NaN}", "non-finite number (NaN)"},
          {"empty.json", "{}", "missing key \"bbox_diagonal\""}};
}

TEST_F(Cli, BadInputExitsWithTwoAndCreatesNothing) {
  for (const auto& c : bad_cases()) {
    const std::string in = tmp.file(c.name);
    test::write_text(in, c.content);
    const std::string design = tmp.file("design.json"), summary = tmp.file("summary.json");
    const Outcome r = run("import-reference " + q(in) + " -o " + q(design) + " --summary " + q(summary));
    EXPECT_EQ(r.code, 2) << c.name << ": " << all(r);
    EXPECT_CONTAINS(all(r), c.expected);
    EXPECT_CONTAINS(all(r), in);
    const std::string msg = all(r);
    EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << "not one line: " << msg;
    EXPECT_FALSE(fs::exists(design)) << c.name;
    EXPECT_FALSE(fs::exists(summary)) << c.name;
    fs::remove(in);
    EXPECT_TRUE(tmp.entries().empty()) << c.name << ": stray files left behind";
  }
}

TEST_F(Cli, MissingInputExitsWithTwo) {
  const Outcome r = run("import-reference " + q(tmp.file("nope.json.gz")) + " -o " + q(tmp.file("d.json")));
  EXPECT_EQ(r.code, 2);
  EXPECT_CONTAINS(all(r), "no such file");
  EXPECT_TRUE(tmp.entries().empty());
}

TEST_F(Cli, ExistingOutputIsLeftUntouchedOnFailure) {
  const std::string design = tmp.file("design.json"), summary = tmp.file("summary.json");
  test::write_text(design, "previous design");
  test::write_text(summary, "previous summary");
  const std::string in = tmp.file("bad.json");
  test::write_text(in, "{\"bbox_diagonal\": 10, \"vertices\": [[0, 0]]}");
  const Outcome r = run("import-reference " + q(in) + " -o " + q(design) + " --summary " + q(summary));
  EXPECT_EQ(r.code, 2) << all(r);
  EXPECT_EQ(test::read_text(design), "previous design");
  EXPECT_EQ(test::read_text(summary), "previous summary");
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"bad.json", "design.json", "summary.json"}));
}

TEST_F(Cli, ExistingOutputIsReplacedOnSuccess) {
  const std::string design = tmp.file("design.json");
  test::write_text(design, "previous design");
  ASSERT_EQ(run("-q import-reference " + q(kDome) + " -o " + q(design)).code, 0);
  EXPECT_EQ(core::read_design(design).umbrellas.size(), 37u);
}

}  // namespace
}  // namespace umbrella::cli
