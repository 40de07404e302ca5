// Progress bars for long stages (see progress.hpp).
#include "progress.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace umbrella::cli {

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else
    std::snprintf(buf, sizeof buf, "%d:%02d", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return buf;
}

Progress::Progress(std::string stage)
    : stage_(std::move(stage)),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_),
      tty_(::isatty(STDERR_FILENO) != 0),
      enabled_(spdlog::get_level() <= spdlog::level::info) {}

Progress::~Progress() {
  if (!finished_ && printed_ && tty_ && enabled_) std::fputc('\n', stderr);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(double fraction, const std::string& detail) {
  if (!enabled_ || finished_) return;
  // Never go backwards: estimates of a Newton solve's progress are not monotone.
  fraction_ = std::clamp(std::max(fraction_, std::isfinite(fraction) ? fraction : 0.0), 0.0, 1.0);
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (!tty_ && since < 5.0) return;
  if (tty_ && since < 0.2 && printed_) return;
  last_print_ = now;
  const double t = elapsed_s();
  const double eta = fraction_ > 0.02 ? t * (1 - fraction_) / fraction_ : -1;
  constexpr int kWidth = 24;
  const int filled = static_cast<int>(std::lround(fraction_ * kWidth));
  std::string bar(filled, '#');
  bar += std::string(kWidth - filled, '.');
  std::fprintf(stderr, "%s[%s] [%s] %3.0f%%  %s elapsed, %s left  %s%s", tty_ ? "\r\033[K" : "",
               stage_.c_str(), bar.c_str(), 100 * fraction_, format_duration(t).c_str(),
               eta >= 0 ? format_duration(eta).c_str() : "?", detail.c_str(), tty_ ? "" : "\n");
  std::fflush(stderr);
  printed_ = true;
}

void Progress::finish(const std::string& detail) {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  std::fprintf(stderr, "%s[%s] done in %s  %s\n", tty_ && printed_ ? "\r\033[K" : "", stage_.c_str(),
               format_duration(elapsed_s()).c_str(), detail.c_str());
  std::fflush(stderr);
}

}  // namespace umbrella::cli
