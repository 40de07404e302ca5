#pragma once
// `umbrella-fab bench <study>`: benchmark studies that write reports (not Google Benchmark
// programs; those live in bench/). Each study is a sub-subcommand in its own cli/bench_*.cpp or
// in bench.cpp, registered with UMBRELLA_BENCH_COMMAND(order, fn) the way subcommands register
// with UMBRELLA_CLI_COMMAND; `fn(bench, action)` adds it to the `bench` subcommand.
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "commands.hpp"

namespace umbrella::cli {

using BenchRegistrar = void (*)(CLI::App& bench, Action& action);
bool register_bench_command(int order, BenchRegistrar r);

/// A number for a report table: `precision` significant digits, "-" when not finite.
inline std::string bench_number(double v, int precision = 3) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}
/// A number for a report's JSON: null when not finite (never NaN in an output file).
inline nlohmann::json bench_json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
/// Text for a Markdown table cell: '|' escaped, newlines as spaces.
inline std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : c == '\n' ? std::string(" ") : std::string(1, c);
  return out;
}
/// A quoted CSV field ("" for a quote, newlines as spaces).
inline std::string csv_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : c == '\n' ? std::string(" ") : std::string(1, c);
  return out + "\"";
}

}  // namespace umbrella::cli

#define UMBRELLA_BENCH_COMMAND(order, fn) \
  static const bool fn##_bench_registered_ = ::umbrella::cli::register_bench_command(order, fn)
