#pragma once
// Progress of long stages on stderr: a bar with the elapsed time and an estimate of the time
// left. On a terminal the bar redraws in place; in a log (not a TTY) it prints a line at most
// every few seconds, so scripted runs keep readable logs. Silent below log level info.
#include <chrono>
#include <string>

namespace umbrella::cli {

class Progress {
 public:
  /// `stage` names the line.
  explicit Progress(std::string stage);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `fraction` of the work done in [0, 1] (estimates are fine); `detail` is shown after the bar.
  void update(double fraction, const std::string& detail = "");
  /// Ends the line with the total time.
  void finish(const std::string& detail = "");
  double elapsed_s() const;

 private:
  std::string stage_;
  std::chrono::steady_clock::time_point start_, last_print_;
  bool tty_ = false, enabled_ = true, finished_ = false, printed_ = false;
  double fraction_ = 0;
};

/// "1:05" / "12 s" style durations.
std::string format_duration(double seconds);

}  // namespace umbrella::cli
