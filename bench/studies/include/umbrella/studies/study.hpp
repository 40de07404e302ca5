#pragma once
// What every study of `umbrella-fab bench …` shares: its outcome and the number/text formats of
// its reports (Markdown tables, CSV, JSON). A study takes an options struct (the CLI fills it from
// its flags), runs, writes its reports atomically and returns how it went; bench/README.md says
// where a new study goes.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace umbrella::studies {

enum class StudyStatus {
  Ok,            ///< every case ran and the reports are written
  NotConverged,  ///< a case did not converge (the CLI exits with 3)
  Failed,        ///< a case failed other than by its input (the CLI exits with 4)
};

/// Studies and benchmark programs time with the monotonic wall clock of this process.
using Clock = std::chrono::steady_clock;
/// Wall time since t0, s.
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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

}  // namespace umbrella::studies
