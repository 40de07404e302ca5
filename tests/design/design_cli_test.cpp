// End-to-end: `umbrella-fab design` on a shipped sample, every output parsed back; bad input maps
// to exit code 2 with the reason.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "umbrella/core/design_json.hpp"

namespace {
namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string output;
};

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(UMBRELLA_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string sample(const std::string& name) {
  return std::string(UMBRELLA_SOURCE_DIR) + "/samples/targets/" + name;
}

class DesignCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(UMBRELLA_CLI)) GTEST_SKIP() << "umbrella-fab is not built";
    dir_ = fs::path(testing::TempDir()) / "design_cli";
    fs::create_directories(dir_);
  }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(DesignCli, DesignsASampleAndWritesEveryOutput) {
  const CliRun r =
      run("design " + sample("cap_0.5.obj") + " -o " + out("cap.json") + " --cells 5 --rotation 10 --svg " +
          out("cap.svg") + " --summary " + out("cap-summary.json") + " --boundary-arms keep");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("scale factors 3.946.."), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 flipped triangles"), std::string::npos) << r.output;
  const umbrella::core::Design d = umbrella::core::read_design(out("cap.json"));
  EXPECT_NO_THROW(umbrella::core::validate(d));
  EXPECT_EQ(d.source.file, "cap_0.5.obj");
  std::ifstream s(out("cap-summary.json"));
  const nlohmann::json j = nlohmann::json::parse(s);
  EXPECT_EQ(j.at("units"), "mm");
  EXPECT_EQ(j.at("umbrellas").get<std::size_t>(), d.umbrellas.size());
  EXPECT_GT(j.at("scale_factor").at("ratio").get<double>(), 1.2);
  EXPECT_EQ(j.at("flattening").at("flipped_triangles").get<int>(), 0);
  std::ifstream svg(out("cap.svg"));
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("units: mm"), std::string::npos);
}

TEST_F(DesignCli, ClosedSurfaceIsABadInput) {
  {
    std::ofstream o(out("tetra.obj"));
    o << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  }
  const CliRun r = run("design " + out("tetra.obj") + " -o " + out("t.json"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(
      r.output.find("tetra.obj: target surface: the surface is closed (it has no boundary); cut it open"),
      std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out("t.json")));
}

TEST_F(DesignCli, BadOptionsAreBadInput) {
  CliRun r = run("design " + sample("saddle.obj") + " -o " + out("s.json") + " --boundary-arms sometimes");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown boundary-arms policy \"sometimes\" (expected keep or drop)"),
            std::string::npos)
      << r.output;
  r = run("design " + sample("saddle.obj") + " -o " + out("s.json") + " --offset 3");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--offset \"3\": expected X,Y in mm"), std::string::npos) << r.output;
  r = run("design " + sample("saddle.obj") + " -o " + out("s.json") + " --units furlong");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown length unit \"furlong\""), std::string::npos) << r.output;
}

}  // namespace
