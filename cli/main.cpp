// umbrella-fab: from a target surface to a fabricated, deployable umbrella mesh.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "umbrella/core/error.hpp"

#ifndef UMBRELLA_VERSION
#define UMBRELLA_VERSION "0.0.0"
#endif

namespace umbrella::cli {

namespace {
std::vector<std::pair<int, Registrar>>& registry() {
  static std::vector<std::pair<int, Registrar>> r;
  return r;
}
}  // namespace

bool register_command(int order, Registrar r) {
  registry().emplace_back(order, r);
  return true;
}

CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description,
                      const std::string& examples) {
  CLI::App* sub = app.add_subcommand(name, description);
  if (!examples.empty()) sub->footer("Examples:\n" + examples);
  return sub;
}

namespace {
struct GlobalOptions {
  std::string log_level = "info";
  bool quiet = false;
};

void configure_logging(const GlobalOptions& g) {
  spdlog::set_pattern("[%l] %v");
  auto level = spdlog::level::from_str(g.log_level);
  if (g.quiet) level = spdlog::level::warn;
  spdlog::set_level(level);
}
}  // namespace

}  // namespace umbrella::cli

int main(int argc, char** argv) {
  using namespace umbrella::cli;
  CLI::App app{
      "umbrella-fab: target surface -> umbrella mesh design -> deployment simulation -> fabrication files.\n"
      "All user-facing lengths are millimetres."};
  app.set_version_flag("--version", std::string("umbrella-fab ") + UMBRELLA_VERSION);
  GlobalOptions g;
  app.add_option("--log-level", g.log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_flag("-q,--quiet", g.quiet, "only print warnings and errors");
  app.require_subcommand(1);

  Action selected;
  auto commands = registry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& c : commands) c.second(app, selected);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kOk : kUsage;
  }
  configure_logging(g);
  try {
    return selected ? selected() : kUsage;
  } catch (const umbrella::SolverError& e) {
    spdlog::error("{}", e.what());
    return kNotConverged;
  } catch (const umbrella::InvalidInput& e) {
    spdlog::error("{}", e.what());
    return kBadInput;
  } catch (const umbrella::IoError& e) {
    spdlog::error("{}", e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return kInternal;
  }
}
