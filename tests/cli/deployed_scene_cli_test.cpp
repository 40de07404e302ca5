// A deployed state keeps the scene it was deployed with, and its consumers use it (issue 21):
// the dome deployed at spacing factor 10 analyses with six near-zero rigid modes at a stationary
// state (the default factor-5 scene gave its rigid rotations eigenvalues of 3), a state under a
// scene it is not an equilibrium of is refused, `deploy --from` re-solves a state under a new
// scene, and the spacers and the optimisation follow the state's spacing factor.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

using Outcome = test::CliOutcome;
const auto q = test::shell_quoted;

Outcome run(const test::TempDir& tmp, const std::string& args) {
  return test::run_umbrella_fab(tmp, args);
}

json read_json(const std::string& path) {
  return json::parse(core::read_file_maybe_gzip(path));
}

// Eigenvalues of the modes classified rigid and non-rigid.
void split_modes(const json& stiffness, std::vector<double>& rigid, std::vector<double>& nonrigid) {
  const auto ev = stiffness["eigenvalues"].get<std::vector<double>>();
  const auto is_rigid = stiffness["rigid"].get<std::vector<bool>>();
  for (std::size_t i = 0; i < ev.size(); ++i) (is_rigid[i] ? rigid : nonrigid).push_back(ev[i]);
}

TEST(DeployedScene, DomeAtFactorTenAnalysesUnderItsOwnScene) {
  test::TempDir tmp;
  const std::string dome = tmp.file("dome.json"), d10 = tmp.file("dome-10.json");
  ASSERT_EQ(run(tmp, "import-reference '" UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz' -o " + q(dome)).code, 0);
  const Outcome dep = run(tmp, "deploy " + q(dome) + " -o " + q(d10) + " --spacing-factor 10");
  ASSERT_EQ(dep.code, 0) << dep.err;
  EXPECT_EQ(read_json(d10)["scene"]["separation"]["factor"], 10.0);

  const std::string a10 = tmp.file("a10.json");
  const Outcome an = run(tmp, "analyze " + q(d10) + " --modes 3 --report " + q(a10));
  ASSERT_EQ(an.code, 0) << an.err;
  const json a = read_json(a10);
  EXPECT_EQ(a["scene"]["separation"]["factor"], 10.0);
  EXPECT_LE(a["equilibrium"]["gradient_norm"].get<double>(), a["equilibrium"]["limit"].get<double>());
  EXPECT_LT(a["equilibrium"]["gradient_norm"].get<double>(), 1e-7);
  EXPECT_EQ(a["stiffness"]["rigid_modes"], 6);
  EXPECT_EQ(a["stiffness"]["nonrigid_modes"], 3);
  std::vector<double> rigid, nonrigid;
  split_modes(a["stiffness"], rigid, nonrigid);
  ASSERT_EQ(rigid.size(), 6u);
  ASSERT_EQ(nonrigid.size(), 3u);
  const double lowest = a["stiffness"]["lowest_nontrivial"];
  EXPECT_EQ(lowest, nonrigid.front());
  EXPECT_GT(lowest, 0.1);  // stiffer than at factor 5 (0.098); the authors: 0.204 at factor 10
  for (double l : rigid) EXPECT_LT(std::abs(l), 1e-4 * lowest) << "a rigid motion costs energy: " << l;

  // The same state read under the default factor-5 scene is not an equilibrium of it: refused.
  json wrong = read_json(d10);
  wrong["scene"]["separation"]["factor"] = 5.0;
  const std::string w = tmp.file("wrong-scene.json"), aw = tmp.file("aw.json");
  test::write_text(w, wrong.dump());
  const Outcome refused = run(tmp, "analyze " + q(w) + " --report " + q(aw));
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_NE(refused.err.find("not an equilibrium of its scene"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find(w), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("deploy --from"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(aw));
  // A file without a scene (an older one) gets the defaults, which do not fit either.
  wrong.erase("scene");
  test::write_text(w, wrong.dump());
  const Outcome old = run(tmp, "analyze " + q(w) + " --report " + q(aw));
  EXPECT_EQ(old.code, 2) << old.err;
  EXPECT_NE(old.err.find("records no scene"), std::string::npos) << old.err;
  const Outcome v = run(tmp, "validate " + q(tmp.file("scan.ply")) + " --design " + q(w));
  EXPECT_EQ(v.code, 2) << v.err;
  EXPECT_NE(v.err.find("not an equilibrium of its scene"), std::string::npos) << v.err;

  // The authors' procedure: from a deployed state, change the factor and re-solve.
  const std::string d5 = tmp.file("dome-5.json"), a5 = tmp.file("a5.json");
  const Outcome back = run(tmp, "deploy --from " + q(d10) + " --spacing-factor 5 -o " + q(d5));
  ASSERT_EQ(back.code, 0) << back.err;
  const json s5 = read_json(d5)["scene"];
  EXPECT_EQ(s5["separation"]["factor"], 5.0);
  EXPECT_EQ(s5["solver"]["weights"], json::array({1.0})) << "a re-solve at the last weight";
  ASSERT_EQ(run(tmp, "analyze " + q(d5) + " --modes 2 --report " + q(a5)).code, 0);
  EXPECT_NEAR(read_json(a5)["stiffness"]["lowest_nontrivial"].get<double>(), 0.0981, 0.0005);
}

// The spacers hold the separation of the state's scene, and the optimisation targets it.
TEST(DeployedScene, SpacersAndOptimisationFollowTheStatesSpacingFactor) {
  test::TempDir tmp;
  const std::string cap = tmp.file("cap.json"), d8 = tmp.file("cap-8.json");
  ASSERT_EQ(run(tmp, "design '" UMBRELLA_SOURCE_DIR "/samples/targets/cap_0.5.obj' -o " + q(cap) +
                         " --cells 2 --anchor cell --clip centroid")
                .code,
            0);
  const double factor = core::read_design(cap).params.target_spacing_factor;
  ASSERT_EQ(run(tmp, "deploy " + q(cap) + " -o " + q(d8) + " --spacing-factor 8 --tolerance 1e-6").code, 0);

  auto spacer_height = [&](const std::string& input, const std::string& bom) {
    const Outcome r =
        run(tmp, "export " + q(input) + " --process sls-pa12 --bom " + q(tmp.file(bom + ".csv")));
    EXPECT_EQ(r.code, 0) << r.err;
    return read_json(tmp.file(bom + ".json"))["spacer_heights"].at(0)["height_mm"].get<double>();
  };
  const double t = core::read_design(cap).params.thickness;
  EXPECT_NEAR(spacer_height(d8, "bom8") - spacer_height(cap, "bom"), (8 - factor) * t, 1e-9);

  const std::string opt = tmp.file("opt.json");
  const Outcome o = run(tmp, "optimize " + q(d8) + " -o " + q(opt) + " --max-iters 2 --report " +
                                 q(tmp.file("opt-report.json")));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(core::read_design(opt).params.target_spacing_factor, 8.0);
  const auto report = read_json(tmp.file("opt-report.json"));
  EXPECT_EQ(report["scene"]["separation"]["factor"], 8.0);
  // Two iterations are fewer than the convergence rule's window: the cap stops, and the report says so.
  EXPECT_EQ(report["status"], "MAX_ITERATIONS");
  EXPECT_NE(report["stop_reason"].get<std::string>().find("cap of 2 accepted iterations"), std::string::npos)
      << report["stop_reason"];
}

}  // namespace
}  // namespace umbrella::cli
