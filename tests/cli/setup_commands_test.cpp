// The README opens with the two set-up commands, and CI runs the second one, nothing weaker.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "umbrella_test/temp_dir.hpp"

namespace umbrella::cli {
namespace {

const std::string kRoot = UMBRELLA_SOURCE_DIR;

/// Lines of the first fenced code block of the README.
std::vector<std::string> first_code_block(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> block;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      if (inside) break;
      inside = true;
      continue;
    }
    if (inside) block.push_back(line);
  }
  return block;
}

TEST(SetupCommands, ReadmeOpensWithSampleAndTestCommands) {
  const std::string readme = test::read_text(kRoot + "/README.md");
  ASSERT_FALSE(readme.empty());
  // Nothing but the title before the commands.
  EXPECT_EQ(readme.find("```"), readme.find('\n') + 2) << "the README must open with the two commands";
  const auto block = first_code_block(readme);
  EXPECT_EQ(block,
            (std::vector<std::string>{"./scripts/bootstrap.sh sample", "./scripts/bootstrap.sh test"}));
}

TEST(SetupCommands, CiRunsTheReadmeTestCommand) {
  const auto block = first_code_block(test::read_text(kRoot + "/README.md"));
  ASSERT_EQ(block.size(), 2u);
  const std::string ci = test::read_text(kRoot + "/.ci/run");
  std::istringstream in(ci);
  std::string line;
  bool found = false;
  while (std::getline(in, line)) found = found || line == block[1];
  EXPECT_TRUE(found) << ".ci/run must run `" << block[1] << "` on a line of its own:\n" << ci;
  EXPECT_NE(ci.find("set -euo pipefail"), std::string::npos) << ".ci/run must stop at the first failure";
}

}  // namespace
}  // namespace umbrella::cli
