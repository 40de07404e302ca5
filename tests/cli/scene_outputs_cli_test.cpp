// `deploy --scene` as a user meets it (flags given on the command line override the scene; a bad
// scene exits 2 naming the field; the report lists the modelled terms and DoFs), and no NaN or
// Inf reaches any file the design/deploy/analyze commands write (issue 9).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "umbrella/core/file_util.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

/// The first NaN/Inf token of `text` (case-insensitive "nan", "inf", "infinity", optionally signed,
/// not part of a longer word such as "info" or "infinite"), or "" when there is none.
std::string first_non_finite_token(const std::string& text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto word = [&](std::size_t i) {
    return i < lower.size() && (std::isalnum(static_cast<unsigned char>(lower[i])) || lower[i] == '_');
  };
  for (const std::string tok : {"nan", "infinity", "inf"})
    for (std::size_t p = lower.find(tok); p != std::string::npos; p = lower.find(tok, p + 1))
      if ((p == 0 || !word(p - 1)) && !word(p + tok.size())) return text.substr(p > 20 ? p - 20 : 0, 40);
  return "";
}

class SceneCli : public ::testing::Test {
 protected:
  test::TempDir tmp;
  int run(const std::string& args, std::string* output = nullptr) {
    const std::string log = tmp.file("log.txt");
    const std::string cmd = "'" + std::string(UMBRELLA_CLI) + "' " + args + " >'" + log + "' 2>&1";
    const int status = std::system(cmd.c_str());
    if (output) *output = test::read_text(log);
    fs::remove(log);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string q(const std::string& name) const { return "'" + tmp.file(name) + "'"; }
  /// Four umbrellas on the bundled 0.3 cap (a few seconds to deploy at 5 edges per segment).
  std::string small_design() {
    const std::string d = tmp.file("design.json");
    EXPECT_EQ(run("design '" UMBRELLA_SOURCE_DIR "/samples/targets/cap_0.3.obj' -o '" + d +
                  "' --cells 2 --anchor cell --clip centroid --svg " + q("flat.svg") + " --summary " +
                  q("summary.json")),
              0);
    return d;
  }
  void write_scene(const std::string& name, const json& j) { std::ofstream(tmp.file(name)) << j.dump(1); }
};

TEST_F(SceneCli, FlagsGivenOverrideTheSceneAndTheReportListsTheModel) {
  const std::string d = small_design();
  write_scene("scene.json",
              {{"format", "umbrella-fab/scene"},
               {"version", 1},
               {"name", "partial"},
               {"actuated", {0, 2}},
               {"barrier", false},
               {"attraction", 0},
               {"solver", {{"subdivisions", 5}, {"tolerance", 1e-6}, {"max_iterations", 150}}}});
  std::string log;
  ASSERT_EQ(run("deploy '" + d + "' --scene " + q("scene.json") + " --tolerance 1e-7 -o " + q("dep.json") +
                    " --report " + q("rep.json"),
                &log),
            0)
      << log;
  const json r = json::parse(test::read_text(tmp.file("rep.json")));
  EXPECT_EQ(r["terms"], json({"rod_elastic", "actuators"}));
  EXPECT_EQ(r["term_counts"]["actuators"], 2);
  EXPECT_EQ(r["pinned_joints"].size(), 1u);  // no attraction: the central joint holds the structure
  EXPECT_LT(r["free_dofs"].get<int>(), r["dofs"].get<int>() - 6);
  // The scene's values stay where no flag was given; the flag wins where one was.
  EXPECT_EQ(r["scene"]["solver"]["subdivisions"], 5);
  EXPECT_EQ(r["scene"]["solver"]["max_iterations"], 150);
  EXPECT_DOUBLE_EQ(r["scene"]["solver"]["tolerance"].get<double>(), 1e-7);
  EXPECT_EQ(r["scene"]["barrier"], false);
  EXPECT_NE(log.find("modelled: rod_elastic"), std::string::npos) << log;
  EXPECT_NE(log.find("DoFs"), std::string::npos) << log;
}

TEST_F(SceneCli, BadScenesExitWithTwoAndNameTheField) {
  const std::string d = small_design();
  write_scene("typo.json",
              {{"format", "umbrella-fab/scene"}, {"version", 1}, {"gravity", {{"densty", 900}}}});
  std::string log;
  EXPECT_EQ(run("deploy '" + d + "' --scene " + q("typo.json") + " -o " + q("dep.json"), &log), 2);
  EXPECT_NE(log.find("typo.json: scene.gravity.densty: unknown key"), std::string::npos) << log;
  write_scene("range.json", {{"format", "umbrella-fab/scene"}, {"version", 1}, {"actuated", {0, 99}}});
  EXPECT_EQ(run("deploy '" + d + "' --scene " + q("range.json") + " -o " + q("dep.json"), &log), 2);
  EXPECT_NE(log.find("actuated umbrella 99 does not exist"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(tmp.file("dep.json")));
}

// Every number the commands write is finite: scan each output for NaN/Inf tokens in any of the
// spellings writers use (nan, -nan, inf, -inf, infinity, NaN, Infinity).
TEST_F(SceneCli, NoOutputFileHoldsNanOrInf) {
  const std::string d = small_design();
  write_scene("gravity.json", {{"format", "umbrella-fab/scene"},
                               {"version", 1},
                               {"pin", "central"},
                               {"gravity", {{"density", 1010}}},
                               {"separation", {{"per_umbrella", {{{"umbrella", 1}, {"factor", 6}}}}}},
                               {"solver", {{"subdivisions", 5}}}});
  std::string log;
  ASSERT_EQ(run("deploy '" + d + "' -o " + q("dep.json") + " --report " + q("rep.json") + " --mesh " +
                    q("dep.ply") + " --subdivisions 5",
                &log),
            0)
      << log;
  ASSERT_EQ(run("deploy '" + d + "' --scene " + q("gravity.json") + " -o " + q("dep_gravity.json") +
                    " --report " + q("rep_gravity.json") + " --mesh " + q("dep_gravity.obj"),
                &log),
            0)
      << log;
  ASSERT_EQ(run("analyze " + q("dep.json") + " --report " + q("analysis.json") +
                    " --modes 8 --path 4 --plot " + q("path.svg") + " --csv " + q("path.csv"),
                &log),
            0)
      << log;
  int scanned = 0;
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    if (e.path().filename() == "gravity.json") continue;  // our input
    ++scanned;
    EXPECT_EQ(first_non_finite_token(test::read_text(e.path().string())), "") << e.path().filename();
  }
  EXPECT_EQ(first_non_finite_token("{\"a\": -nan, \"b\": 1}"), "{\"a\": -nan, \"b\": 1}");
  EXPECT_EQ(first_non_finite_token("[info] infinite information, Nano"), "");
  // design.json, flat.svg, summary.json, 2 deployed states, 2 reports, 2 meshes, analysis, plot, csv
  EXPECT_EQ(scanned, 12);
}

}  // namespace
}  // namespace umbrella::cli
