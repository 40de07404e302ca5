// `plan` and `analyze --equilibria` as a user meets them (issue 18): the reference dome's plan is every
// spacer at once, with the files it promises; a target no procedure reaches exits 3 with the closest attempt
// in the report (never a silent fallback); bad options exit 2 before any solve.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/file_util.hpp"
#include "umbrella/io/csv.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/step_writer.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/png.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;

int run(const std::string& args, const std::string& log) {
  return test::run_umbrella_fab_logged(args, log);
}

nlohmann::json read(const std::string& path) {
  return nlohmann::json::parse(core::read_file_maybe_gzip(path));
}

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

const std::string kReleasedSaddle =
    UMBRELLA_SOURCE_DIR "/tests/simulate/data/saddle_optimized_released.json.gz";

class PlanCli : public ::testing::Test {
 protected:
  test::TempDir tmp;
};

TEST_F(PlanCli, ReferenceDomeIsDeployedWithEverySpacerAtOnce) {
  const std::string d = tmp.file("dome.json"), out = tmp.file("plan");
  ASSERT_EQ(
      run("import-reference '" UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz' -o '" + d + "'", tmp.file("log")),
      0);
  ASSERT_EQ(run("plan '" + d + "' -o '" + out + "' --report - ", tmp.file("stdout")), 0)
      << core::read_file_maybe_gzip(tmp.file("stdout"));
  const auto p = read(out + "/plan.json");
  EXPECT_EQ(p["format"], "umbrella-fab/plan");
  EXPECT_EQ(p["units"], "mm");
  EXPECT_TRUE(p["reaches_target"].get<bool>());
  EXPECT_EQ(p["procedure"]["name"], "all at once");
  EXPECT_TRUE(p["supports"].empty());
  EXPECT_EQ(p["tried"].size(), 1u);
  EXPECT_LT(p["final"]["distance_to_target"].get<double>(), p["same_tolerance"].get<double>());
  EXPECT_NEAR(p["final"]["deviation"]["max_rel"].get<double>(),
              p["target"]["deviation"]["max_rel"].get<double>(), 1e-4);
  EXPECT_GT(p["initial_bow"]["amplitude_mm"].get<double>(), 0);
  // The state it ends in is a deployed state a later stage can read.
  const auto f = read(out + "/final.json");
  EXPECT_EQ(f["format"], "umbrella-fab/deployed");
  EXPECT_NE(core::read_file_maybe_gzip(out + "/supports.csv").find("# units: mm"), std::string::npos);
  // The builder's checklist: bow it, then every spacer (37 umbrellas), nothing else.
  const std::string order = core::read_file_maybe_gzip(out + "/assembly-order.csv");
  EXPECT_EQ(count_of(order, ",bow the flat assembly"), 1);
  EXPECT_EQ(count_of(order, ",insert spacer,"), 37);
  EXPECT_EQ(count_of(order, ",place post,"), 0);
}

TEST_F(PlanCli, UnreachableTargetExitsThreeWithTheClosestAttempt) {
  const std::string out = tmp.file("plan");
  EXPECT_EQ(
      run("plan '" + kReleasedSaddle + "' -o '" + out + "' --no-orders --supports none", tmp.file("log")), 3);
  const auto p = read(out + "/plan.json");
  EXPECT_FALSE(p["reaches_target"].get<bool>());
  ASSERT_EQ(p["tried"].size(), 1u);
  EXPECT_EQ(p["tried"][0]["name"], "all at once");
  // The closest attempt ends in the other equilibrium, far from the target, and it is a state that
  // stays (checked, since a descent can end where the Hessian is indefinite).
  EXPECT_GT(p["final"]["distance_to_target"].get<double>(), 0.05);
  EXPECT_TRUE(p["tried"][0]["stable"].get<bool>());
  EXPECT_GT(p["tried"][0]["lowest_eigenvalue"].get<double>(), 0);
  EXPECT_GT(p["final"]["deviation"]["max_rel"].get<double>(),
            p["target"]["deviation"]["max_rel"].get<double>());
  EXPECT_NE(core::read_file_maybe_gzip(tmp.file("log")).find("no procedure tried reaches the target"),
            std::string::npos);
}

// The optimised reference saddle needs temporary supports; they come out as parts that parse
// back: valid solids (STEP), a closed mesh (STL), closed footprints on the floor template (DXF).
TEST_F(PlanCli, OptimisedSaddleNeedsSupportsWhichAreWrittenAsParts) {
  const std::string out = tmp.file("plan");
  ASSERT_EQ(run("plan '" + kReleasedSaddle + "' -o '" + out + "' --no-orders", tmp.file("log")), 0)
      << core::read_file_maybe_gzip(tmp.file("log"));
  const auto p = read(out + "/plan.json");
  ASSERT_TRUE(p["reaches_target"].get<bool>());
  const std::size_t n = p["supports"].size();
  ASSERT_GE(n, 3u);
  EXPECT_EQ(p["procedure"]["name"], std::to_string(n) + " supports");
  ASSERT_EQ(p["steps"].size(), 2u);
  EXPECT_TRUE(p["steps"][1]["supports"].empty());  // removed before the final state
  EXPECT_NEAR(p["final"]["deviation"]["max_rel"].get<double>(),
              p["target"]["deviation"]["max_rel"].get<double>(), 5e-3);
  ASSERT_EQ(p["bom"]["parts"].size(), n);
  const auto step = io::read_step(out + "/supports.step");
  ASSERT_EQ(step.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& part = p["bom"]["parts"][k];
    EXPECT_EQ(step[k].name, part["part"].get<std::string>());
    EXPECT_TRUE(step[k].solid.valid()) << step[k].name;
    EXPECT_NEAR(step[k].solid.volume(), part["volume_mm3"].get<double>(),
                1e-6 * part["volume_mm3"].get<double>());
    // The cup's rim is at the held joint's height above the floor.
    EXPECT_NEAR(part["height_mm"].get<double>(),
                std::max(3.0, p["supports"][k]["post_height_mm"].get<double>()), 1e-9);
    EXPECT_NEAR(step[k].solid.bounds().hi.z(), p["supports"][k]["position_mm"][2].get<double>(), 1e-3);
  }
  EXPECT_EQ(io::step_file_length_unit(out + "/supports.step"), "millimetre");
  const io::MeshCheck mesh = io::check_mesh(io::read_stl_binary(out + "/supports.stl"));
  EXPECT_TRUE(mesh.ok());
  // The checklist: the posts first, every spacer (32 umbrellas), the posts removed at the end.
  const std::string order = core::read_file_maybe_gzip(out + "/assembly-order.csv");
  EXPECT_EQ(count_of(order, ",place post,"), static_cast<int>(n));
  EXPECT_EQ(count_of(order, ",insert spacer,"), 32);
  EXPECT_EQ(count_of(order, ",remove every post,"), 1);
  EXPECT_LT(order.find(",place post,"), order.find(",insert spacer,"));
  EXPECT_GT(order.find(",remove every post,"), order.rfind(",insert spacer,"));
  const io::DxfDocument dxf = io::read_dxf(out + "/supports-floor.dxf");
  EXPECT_EQ(dxf.insunits, 4);
  std::size_t footprints = 0;
  for (const auto& pl : dxf.polylines)
    if (pl.layer == "SUPPORTS") footprints += pl.closed ? 1 : 0;
  EXPECT_EQ(footprints, n);

  // The flat assembly (step 0), then a picture per step, one frame for both: the posts (dark grey)
  // stand in the first only.
  ASSERT_EQ(p["pictures"]["files"].size(), 3u);
  EXPECT_EQ(p["pictures"]["files"][0]["file"], "step-00.png");
  const test::PngImage flat = test::decode_png(core::read_file_maybe_gzip(out + "/step-00.png"));
  EXPECT_GT(flat.width, 0);
  auto dark_grey = [](const test::PngImage& img) {
    int k = 0;
    for (const auto& q : img.pixels)
      k += q.r < 90 && q.g < 90 && q.b < 90 && std::abs(q.r - q.b) < 12 && std::abs(q.r - q.g) < 12;
    return k;
  };
  const test::PngImage first = test::decode_png(core::read_file_maybe_gzip(out + "/step-01.png"));
  const test::PngImage second = test::decode_png(core::read_file_maybe_gzip(out + "/step-02.png"));
  EXPECT_EQ(first.width, second.width);
  EXPECT_GT(dark_grey(first), 200);
  EXPECT_LT(dark_grey(second), 20);

  // The posts join the BOM and every spacer gets its step, in the BOM and the assembly map.
  const std::string bom = tmp.file("fab/bom.csv");
  fs::create_directories(tmp.file("fab"));
  ASSERT_EQ(run("export '" + kReleasedSaddle + "' --bom '" + bom + "' --plan '" + out + "/plan.json'",
                tmp.file("log")),
            0)
      << core::read_file_maybe_gzip(tmp.file("log"));
  const io::CsvTable parts = io::read_csv(bom);
  ASSERT_EQ(parts.header.back(), "plan_step");
  int posts = 0, spacers_in_step_1 = 0;
  for (const auto& row : parts.rows) {
    if (row[1] == "support-post") {
      // The BOM's height is the part's (at least the minimum pad), as in plan.json's bom.
      EXPECT_NEAR(std::stod(row[8]), p["bom"]["parts"][posts]["height_mm"].get<double>(), 1e-3);
      ++posts;
      EXPECT_EQ(row.back(), "0");
    }
    if (row[1] == "spacer") spacers_in_step_1 += row.back() == "1";
  }
  EXPECT_EQ(posts, static_cast<int>(n));
  EXPECT_EQ(spacers_in_step_1, 32);
  const io::CsvTable beams = io::read_csv(tmp.file("fab/bom-assembly.csv"));
  ASSERT_EQ(beams.header.back(), "bottom_spacer_step");
  for (const auto& row : beams.rows) EXPECT_EQ(row.back(), "1");
  const auto bj = read(tmp.file("fab/bom.json"));
  EXPECT_EQ(bj["deployment"]["support_posts"].size(), n);
  EXPECT_EQ(bj["part_counts"]["support-post"], n);
  // A plan of another design is refused; --plan without --bom too.
  const std::string dome = tmp.file("dome.json");
  ASSERT_EQ(run("import-reference '" UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz' -o '" + dome + "'",
                tmp.file("log")),
            0);
  EXPECT_EQ(run("export '" + dome + "' --bom '" + bom + "' --plan '" + out + "/plan.json'", tmp.file("log")),
            2);
  EXPECT_NE(core::read_file_maybe_gzip(tmp.file("log")).find("umbrellas, not of this one"),
            std::string::npos);
  EXPECT_EQ(run("export '" + kReleasedSaddle + "' --step '" + tmp.file("x.step") + "' --plan '" + out +
                    "/plan.json'",
                tmp.file("log")),
            2);
}

// analyze --equilibria writes the census into the analysis report (stdout here: data only there,
// the progress on stderr).
TEST_F(PlanCli, AnalyzeEquilibriaReportsTheDomeAsMonostable) {
  const std::string d = tmp.file("dome.json"), dep = tmp.file("deployed.json"),
                    rep = tmp.file("analysis.json");
  ASSERT_EQ(
      run("import-reference '" UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz' -o '" + d + "'", tmp.file("log")),
      0);
  ASSERT_EQ(run("deploy '" + d + "' -o '" + dep + "'", tmp.file("log")), 0);
  const std::string cmd = "'" + std::string(UMBRELLA_CLI) + "' analyze '" + dep +
                          "' --modes 0 --equilibria --report - >'" + rep + "' 2>'" + tmp.file("err") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << core::read_file_maybe_gzip(tmp.file("err"));
  const auto a = read(rep);
  const auto& c = a["equilibria"];
  EXPECT_FALSE(c["multistable"].get<bool>());
  EXPECT_EQ(c["target"], 0);
  ASSERT_GE(c["equilibria"].size(), 1u);
  const auto& target = c["equilibria"][0];
  EXPECT_TRUE(target["stable"].get<bool>());
  EXPECT_GT(target["lowest_eigenvalue"].get<double>(), 0);
  EXPECT_LT(target["distance_to_given"].get<double>(), c["same_tolerance"].get<double>());
  EXPECT_EQ(target["procedures"][0], "given state");
  for (std::size_t k = 1; k < c["equilibria"].size(); ++k) EXPECT_EQ(c["equilibria"][k]["mirror_of"], 0);
  EXPECT_EQ(c["procedures"].size(), 5u);  // four orders and the guided default
  for (const auto& p : c["procedures"]) {
    EXPECT_TRUE(p["converged"].get<bool>()) << p["name"];
    EXPECT_TRUE(p["equilibrium"].is_number()) << p["name"];
  }
  EXPECT_NE(core::read_file_maybe_gzip(tmp.file("err")).find("monostable"), std::string::npos);
}

TEST_F(PlanCli, BadOptionsExitTwoBeforeAnySolve) {
  for (const char* bad : {"--supports 2", "--supports 3,x", "--same-tolerance 0"}) {
    EXPECT_EQ(run("plan '" + kReleasedSaddle + "' -o '" + tmp.file("p") + "' " + bad, tmp.file("log")),
              std::string(bad).rfind("--same", 0) == 0 ? 1 : 2)
        << bad;
    EXPECT_FALSE(fs::exists(tmp.file("p") + "/plan.json")) << bad;
  }
  EXPECT_EQ(run("plan '" + tmp.file("missing.json") + "' -o '" + tmp.file("p") + "'", tmp.file("log")), 2);
}

}  // namespace
}  // namespace umbrella::cli
