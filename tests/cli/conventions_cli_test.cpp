// The program's conventions, subcommand by subcommand (issue 21): messages, warnings, errors and
// progress on stderr and nothing on stdout but the data asked for; -q silences the information;
// an overflowing number in any input file is bad input (exit 2) naming the file and the field;
// the main help fits 80 columns.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "umbrella/core/file_util.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kDome = std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz";
const std::string kCap = UMBRELLA_SOURCE_DIR "/samples/targets/cap_0.5.obj";

using Outcome = test::CliOutcome;
using test::shell_quoted;
const auto q = shell_quoted;

// One small design (4 umbrellas), its deployed state and mesh, made once per test process.
class Conventions : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const Outcome d = run_in(*dir_, "design " + q(kCap) + " -o " + q(file("cap.json")) +
                                        " --cells 2 --anchor cell --clip centroid");
    ASSERT_EQ(d.code, 0) << d.err;
    const Outcome p = run_in(*dir_, "deploy " + q(file("cap.json")) + " -o " + q(file("cap-deployed.json")) +
                                        " --mesh " + q(file("cap-deployed.ply")) + " --tolerance 1e-6");
    ASSERT_EQ(p.code, 0) << p.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string file(const std::string& name) { return dir_->file(name); }

  static Outcome run_in(const test::TempDir& tmp, const std::string& args, const std::string& env = "") {
    return test::run_umbrella_fab(tmp, args, env);
  }
  Outcome run(const std::string& args, const std::string& env = "") { return run_in(tmp, args, env); }

  /// A successful command talks on stderr only; with -q it says nothing but warnings.
  void expect_quiet_stdout(const std::string& args) {
    const Outcome loud = run(args);
    EXPECT_EQ(loud.code, 0) << args << "\n" << loud.err;
    EXPECT_EQ(loud.out, "") << args << ": stdout must hold only requested data";
    EXPECT_NE(loud.err.find("[info]"), std::string::npos) << args << ": no message on stderr:\n" << loud.err;
    const Outcome quiet = run("-q " + args);
    EXPECT_EQ(quiet.code, 0) << args << "\n" << quiet.err;
    EXPECT_EQ(quiet.out, "") << args;
    EXPECT_EQ(quiet.err.find("[info]"), std::string::npos) << "-q " << args << ":\n" << quiet.err;
  }

  static test::TempDir* dir_;
  test::TempDir tmp;
};
test::TempDir* Conventions::dir_ = nullptr;

TEST_F(Conventions, ImportReferenceTalksOnStderr) {
  expect_quiet_stdout("import-reference " + q(kDome) + " -o " + q(tmp.file("dome.json")));
}

TEST_F(Conventions, DesignTalksOnStderr) {
  expect_quiet_stdout("design " + q(kCap) + " -o " + q(tmp.file("d.json")) + " --cells 2 --anchor cell");
}

TEST_F(Conventions, DeployTalksOnStderr) {
  expect_quiet_stdout("deploy " + q(file("cap.json")) + " -o " + q(tmp.file("s.json")) + " --report " +
                      q(tmp.file("r.json")) + " --tolerance 1e-6");
}

// A report written to "-" is the only thing on stdout, and it is the whole document.
TEST_F(Conventions, AnalyzeWritesOnlyTheReportToStdout) {
  expect_quiet_stdout("analyze " + q(file("cap-deployed.json")) + " --modes 2 --report " +
                      q(tmp.file("a.json")));
  const Outcome r = run("analyze " + q(file("cap-deployed.json")) + " --modes 2 --report -");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);  // throws when anything else is mixed in
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["stiffness"]["nonrigid_modes"], 2);
  EXPECT_NE(r.err.find("[info] plates:"), std::string::npos) << r.err;
}

TEST_F(Conventions, OptimizeTalksOnStderr) {
  expect_quiet_stdout("optimize " + q(file("cap.json")) + " -o " + q(tmp.file("o.json")) + " --max-iters 2");
}

TEST_F(Conventions, ExportTalksOnStderr) {
  expect_quiet_stdout("export " + q(file("cap.json")) + " --process sls-pa12 --stl " + q(tmp.file("p.stl")));
}

TEST_F(Conventions, LayoutTalksOnStderr) {
  expect_quiet_stdout("layout " + q(file("cap.json")) + " --process cnc-pp-pmma -o " + q(tmp.file("sheets")));
}

TEST_F(Conventions, ValidateTalksOnStderr) {
  // The simulated shape as its own scan: registration is exact.
  expect_quiet_stdout("validate " + q(file("cap-deployed.ply")) + " --design " +
                      q(file("cap-deployed.json")) + " --report " + q(tmp.file("v.json")));
}

TEST_F(Conventions, BenchTalksOnStderr) {
  expect_quiet_stdout("bench validate -o " + q(tmp.file("study")) + " --sizes 20000");
}

// Errors too: one line on stderr, nothing on stdout.
TEST_F(Conventions, ErrorsGoToStderr) {
  const Outcome r = run("analyze " + q(tmp.file("missing.json")) + " --report -");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("[error]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
}

// The layout options' texts are parsed in cli/ (fab/ takes numbers): bad angles and sizes are bad
// input (exit 2) with the option named; "free" means every 15 degrees.
TEST_F(Conventions, LayoutOptionTextsAreCheckedWithTheOptionNamed) {
  const std::string base = "layout " + q(file("cap.json")) + " --process cnc-pp-pmma -o " + q(tmp.file("s"));
  const Outcome angle = run(base + " --rotations 0,ninety");
  EXPECT_EQ(angle.code, 2) << angle.err;
  EXPECT_NE(
      angle.err.find("--rotations: 'ninety' is not an angle in degrees (expected e.g. 0,90,180,270 or free)"),
      std::string::npos)
      << angle.err;
  const Outcome one = run(base + " --sheet 1000");
  EXPECT_EQ(one.code, 2) << one.err;
  EXPECT_NE(one.err.find("--sheet: '1000' needs 2 sizes separated by 'x'"), std::string::npos) << one.err;
  const Outcome negative = run(base + " --sheet 1000x-5");
  EXPECT_EQ(negative.code, 2) << negative.err;
  EXPECT_NE(negative.err.find("--sheet: '1000x-5' is not a size in mm like 1000x600"), std::string::npos)
      << negative.err;
  EXPECT_FALSE(fs::exists(tmp.file("s/layout.json")));
  const Outcome free_angles = run(base + " --rotations free --sheet 600x400");
  ASSERT_EQ(free_angles.code, 0) << free_angles.err;
  const json rep = json::parse(core::read_file_maybe_gzip(tmp.file("s/layout.json")));
  EXPECT_EQ(rep["sheet"]["width"], 600.0);
  EXPECT_EQ(rep["sheet"]["height"], 400.0);
  ASSERT_FALSE(rep["parts"].empty());
  for (const auto& part : rep["parts"]) {
    const double r = part["rotation_deg"].get<double>();
    EXPECT_NEAR(r / 15.0, std::round(r / 15.0), 1e-9) << part.dump();
  }
}

// ---- help ------------------------------------------------------------------------------------

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST_F(Conventions, MainHelpFitsEightyColumns) {
  for (const std::string env : {"", "COLUMNS=200", "COLUMNS=80"}) {
    const Outcome r = run("--help", env);
    ASSERT_EQ(r.code, 0);
    EXPECT_EQ(r.err, "");
    const auto lines = lines_of(r.out);
    EXPECT_GT(lines.size(), 10u);
    for (const auto& line : lines) EXPECT_LE(line.size(), 80u) << env << ": " << line;
    // One line per subcommand, each with its summary.
    for (const char* name : {"import-reference", "design", "deploy", "analyze", "optimize", "plan", "export",
                             "layout", "validate", "bench", "run"}) {
      int found = 0;
      for (const auto& line : lines)
        if (line.rfind(std::string("  ") + name + " ", 0) == 0) {
          ++found;
          EXPECT_GT(line.size(), 4 + std::string(name).size()) << "no summary: " << line;
        }
      EXPECT_EQ(found, 1) << name;
    }
  }
}

// The full description is under SUBCOMMAND --help, wrapped to the terminal's width.
TEST_F(Conventions, SubcommandHelpIsWrappedToTheTerminal) {
  for (const char* name : {"deploy", "run", "export", "analyze", "plan"}) {
    const Outcome r = run(std::string(name) + " --help", "COLUMNS=72");
    ASSERT_EQ(r.code, 0) << name;
    const auto lines = lines_of(r.out);
    ASSERT_FALSE(lines.empty());
    std::size_t description_lines = 0;
    for (const auto& line : lines) {
      if (line.rfind("Usage:", 0) == 0) break;
      ++description_lines;
      EXPECT_LE(line.size(), 72u) << name << ": " << line;
    }
    EXPECT_GE(description_lines, 3u) << name << ": the full description is missing";
  }
}

// ---- number overflow in every input format ---------------------------------------------------

// Replaces the first match of `pattern` in a copy of `from` and writes it to `to`.
void write_edited(const std::string& from, const std::string& to, const std::string& pattern,
                  const std::string& replacement) {
  const std::string text = core::read_file_maybe_gzip(from);
  const std::string edited =
      std::regex_replace(text, std::regex(pattern), replacement, std::regex_constants::format_first_only);
  ASSERT_NE(edited, text) << pattern << " not found in " << from;
  test::write_text(to, edited);
}

void expect_overflow_named(const Outcome& r, const std::string& file, const std::string& field) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(field + ": the number 1e999999 is out of the range"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

TEST_F(Conventions, OverflowInADesignNamesTheField) {
  const std::string bad = tmp.file("design.json");
  write_edited(file("cap.json"), bad, R"("thickness_mm": [0-9.e+-]+)", R"("thickness_mm": 1e999999)");
  expect_overflow_named(run("deploy " + q(bad) + " -o " + q(tmp.file("s.json"))), bad, "params.thickness_mm");
}

TEST_F(Conventions, OverflowInASceneNamesTheField) {
  const std::string scene = tmp.file("scene.json");
  test::write_text(scene, R"({"format": "umbrella-fab/scene", "version": 1,
  "solver": {"weights": [1e-3, 1e999999]}})");
  expect_overflow_named(
      run("deploy " + q(file("cap.json")) + " --scene " + q(scene) + " -o " + q(tmp.file("s.json"))), scene,
      "solver.weights[1]");
}

TEST_F(Conventions, OverflowInARunConfigNamesTheField) {
  const std::string cfg = tmp.file("config.json");
  test::write_text(cfg, R"({"deploy": {"tolerance": 1e999999}})");
  expect_overflow_named(run("run " + q(kCap) + " -o " + q(tmp.file("out")) + " --config " + q(cfg)), cfg,
                        "deploy.tolerance");
  EXPECT_FALSE(fs::exists(tmp.file("out/run.json")));
}

TEST_F(Conventions, OverflowInAProcessProfileNamesTheField) {
  const std::string prof = tmp.file("profile.json");
  write_edited(UMBRELLA_SOURCE_DIR "/fab/profiles/sls-pa12.json", prof, R"("min_wall_mm": [0-9.e+-]+)",
               R"("min_wall_mm": 1e999999)");
  expect_overflow_named(
      run("export " + q(file("cap.json")) + " --process " + q(prof) + " --stl " + q(tmp.file("p.stl"))), prof,
      "rules.min_wall_mm");
}

TEST_F(Conventions, OverflowInAReferenceDesignNamesTheField) {
  const std::string ref = tmp.file("reference.json");
  test::write_text(ref, "{\"vertices\": [[0, 0, 0]],\n \"thickness\": 1e999999}");
  const Outcome r = run("import-reference " + q(ref) + " -o " + q(tmp.file("d.json")));
  expect_overflow_named(r, ref, "thickness");
  EXPECT_NE(r.err.find("(line 2, column 15)"), std::string::npos) << r.err;
}

TEST_F(Conventions, OverflowInADeployedStateNamesTheField) {
  const std::string bad = tmp.file("deployed.json");
  write_edited(file("cap-deployed.json"), bad, R"("x": \[\s*[0-9.e+-]+,\s*[0-9.e+-]+)",
               "\"x\": [0.1, 1e999999");
  expect_overflow_named(run("analyze " + q(bad) + " --report " + q(tmp.file("a.json"))), bad, "state.x[1]");
}

}  // namespace
}  // namespace umbrella::cli
