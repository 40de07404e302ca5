// `bench optimize` core (issue 22): two configurations on the reference dome, the second on the
// cheaper rod model, through the whole study (optimise, release, validate from rest, write the
// reports). Only outcomes are asserted (the files parse, the figures are finite, the speed/accuracy
// front is marked), never times.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/studies/optimize_study.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(OptimizeBench, CheapModelRowIsValidatedOnTheStudysModelAndTheFrontIsMarked) {
  test::TempDir tmp;
  const core::Design dome = design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz");
  studies::OptimizeStudyOptions o;
  o.design = "hemisphere_5t.json.gz";
  o.out = tmp.path().string();
  o.only = {"fit+energy", "fit+energy at 5 edges/segment"};
  o.max_iterations = 3;
  o.subdivisions = 6;  // the study's model; the second row optimises at 5 edges
  ASSERT_EQ(studies::run_optimize_study(o, dome), studies::StudyStatus::Ok);
  const nlohmann::json j = io::read_json((tmp.path() / "optimize.json").string());
  ASSERT_EQ(j["rows"].size(), 2u);
  int on_front = 0;
  for (const auto& r : j["rows"]) {
    EXPECT_TRUE(r["validation"]["converged"].get<bool>()) << r["error"];
    const double dev = r["validation"]["max_rel"].get<double>();
    EXPECT_TRUE(std::isfinite(dev) && dev > 0 && dev < 0.0134) << r["config"];  // below the input's 1.34 %
    on_front += r["on_speed_accuracy_front"].get<bool>();
  }
  EXPECT_EQ(j["rows"][0]["optimised_at_edges_per_segment"], 6);
  EXPECT_EQ(j["rows"][1]["optimised_at_edges_per_segment"], 5);
  EXPECT_GE(on_front, 1);  // one of two can be dominated, never both
  const std::string csv = slurp(tmp.path() / "optimize.csv");
  EXPECT_NE(csv.find("tensile_plates_released,on_front,error"), std::string::npos);
  // Every row has the header's columns (quoted names may contain commas).
  auto fields = [](const std::string& line) {
    int n = 1;
    bool quoted = false;
    for (char ch : line) {
      if (ch == '"') quoted = !quoted;
      if (ch == ',' && !quoted) ++n;
    }
    return n;
  };
  std::istringstream lines(csv);
  std::string line, header;
  int data_rows = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = line;
      continue;
    }
    EXPECT_EQ(fields(line), fields(header)) << line;
    ++data_rows;
  }
  EXPECT_EQ(data_rows, static_cast<int>(j["rows"].size()));
  const std::string md = slurp(tmp.path() / "optimize.md");
  EXPECT_NE(md.find("| front |"), std::string::npos);
  EXPECT_NE(md.find("| fit+energy at 5 edges/segment | "), std::string::npos);
}

// The accuracy study's optimisation front (bench accuracy --optimization-front): each point is an
// optimisation validated from rest on the study's model; the front is the non-dominated subset.
TEST(OptimizeBench, OptimizationFrontPointsAreValidatedFromRestAndNonDominated) {
  const core::Design dome = design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz");
  EXPECT_THROW(studies::optimization_front(dome, 6, {"fit+energy+force"}), InvalidInput);  // not fit + energy
  const auto front = studies::optimization_front(
      dome, 6, {"fit+energy", "fit+energy beta=1e7 + max-dev stage, coarse 1e-4"});
  ASSERT_EQ(front.size(), 2u);
  int on = 0;
  for (const auto& p : front) {
    ASSERT_TRUE(p.error.empty()) << p.config << ": " << p.error;
    EXPECT_TRUE(p.validated) << p.config;
    EXPECT_GT(p.iterations, 0);
    EXPECT_TRUE(std::isfinite(p.deployments) && p.deployments > 0) << p.config;
    EXPECT_TRUE(p.deviation_from_rest > 0 && p.deviation_from_rest < 0.0134) << p.config;  // below the input
    on += p.on_front;
  }
  EXPECT_GE(on, 1);
  // A point off the front is beaten on both axes by the other one.
  for (std::size_t a = 0; a < 2; ++a)
    if (!front[a].on_front) {
      const auto& b = front[1 - a];
      EXPECT_TRUE(b.deployments <= front[a].deployments &&
                  b.deviation_from_rest <= front[a].deviation_from_rest);
    }
}

}  // namespace
}  // namespace umbrella
