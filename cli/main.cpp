// umbrella-fab: from a target surface to a fabricated, deployable umbrella mesh.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "help_format.hpp"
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

CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& summary,
                      const std::string& description, const std::string& examples) {
  CLI::App* sub = app.add_subcommand(name, description);
  if (auto f = std::dynamic_pointer_cast<HelpFormatter>(app.get_formatter())) f->set_summary(sub, summary);
  if (!examples.empty()) sub->footer("Examples:\n" + examples);
  return sub;
}

int exit_code_for(const std::exception& e) {
  if (dynamic_cast<const umbrella::SolverError*>(&e)) return kNotConverged;
  if (dynamic_cast<const umbrella::InvalidInput*>(&e) || dynamic_cast<const umbrella::IoError*>(&e))
    return kBadInput;
  return kInternal;
}

namespace {
struct GlobalOptions {
  std::string log_level = "info";
  bool quiet = false;
};

void configure_logging(const GlobalOptions& g) {
  // Every message, warning and error goes to stderr, as do the progress bars: stdout carries only
  // data a command was asked to print (a report written to "-"), so scripts can pipe it.
  spdlog::set_default_logger(spdlog::stderr_color_mt("umbrella-fab"));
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
      "umbrella-fab: target surface -> umbrella mesh design -> deployment simulation ->\n"
      "fabrication files. All user-facing lengths are millimetres."};
  // Subcommands inherit the formatter, so it is set before they are added.
  app.formatter(std::make_shared<HelpFormatter>(terminal_width()));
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
  } catch (const std::exception& e) {
    const int code = exit_code_for(e);
    if (code == kInternal)
      spdlog::error("internal error: {}", e.what());
    else
      spdlog::error("{}", e.what());
    return code;
  }
}
