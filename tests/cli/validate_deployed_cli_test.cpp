// `validate --design deployed.json`: a scan measured against the simulated deployed structure,
// which tells fabrication error (scan vs simulation) apart from simulation error (simulation vs
// target). The synthetic scan is sampled from the deployed beams and plates (random pose and
// scale, noise, outliers, partial coverage), so the truth is known: the recovered scale is the
// true one and the mean deviation is the scan noise.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../fab/scan_test_support.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella_test/cli_outcome.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {
using json = nlohmann::json;

int run_cli(const std::string& args, const std::string& log) {
  return test::run_umbrella_fab_logged(args, log);
}

void write_ascii_ply(const std::string& path, const std::vector<core::Vec3>& pts) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << pts.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  out.precision(9);
  for (const auto& p : pts) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
}

TEST(ValidateCli, MeasuresAScanAgainstTheSimulatedDeployedShape) {
  test::TempDir tmp;
  const std::string target = UMBRELLA_SOURCE_DIR "/samples/targets/cap_0.5.obj";
  const std::string design = tmp.file("d.json"), deployed = tmp.file("deployed.json"),
                    ply = tmp.file("deployed.ply");
  ASSERT_EQ(run_cli("design '" + target + "' -o '" + design + "' --cells 2 --anchor cell --clip centroid",
                    tmp.file("log")),
            0);
  ASSERT_EQ(run_cli("deploy '" + design + "' -o '" + deployed + "' --mesh '" + ply + "'", tmp.file("log")), 0)
      << core::read_file_maybe_gzip(tmp.file("log"));

  const core::TriangleMesh structure = io::read_triangle_mesh(ply);
  test::ScanRecipe recipe;
  recipe.inliers = 15000;
  const test::SyntheticScan s = test::make_scan(structure, recipe, 5u);
  write_ascii_ply(tmp.file("scan.ply"), s.points);

  const std::string rep = tmp.file("r.json");
  ASSERT_EQ(
      run_cli("validate '" + tmp.file("scan.ply") + "' --design '" + deployed + "' --report '" + rep + "'",
              tmp.file("log")),
      0)
      << core::read_file_maybe_gzip(tmp.file("log"));
  const json j = json::parse(core::read_file_maybe_gzip(rep));
  EXPECT_EQ(j["reference_kind"], "deployed");
  EXPECT_NEAR(j["registration"]["scale"].get<double>() / s.truth.scale, 1.0, 0.005);
  const double diag = j["deviation"]["bbox_diagonal"].get<double>();
  EXPECT_NEAR(j["deviation"]["mean_rel"].get<double>() * diag / s.mean_abs_noise, 1.0, 0.15)
      << "mean deviation against the simulated shape is the scan noise";

  // The heatmap and the report describe the same reference; a design file (not a deployed
  // state) still means its target surface.
  ASSERT_EQ(run_cli("validate '" + tmp.file("scan.ply") + "' --design '" + design + "' --report '" + rep +
                        "' --min-overlap 0.05",
                    tmp.file("log")),
            3)
      << "a scan of 4 umbrellas cannot be placed on the whole cap: ambiguous, exit 3, "
      << core::read_file_maybe_gzip(tmp.file("log"));
}

}  // namespace
}  // namespace umbrella::cli
