// Help layout (see help_format.hpp).
#include "help_format.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace umbrella::cli {

std::size_t terminal_width() {
  std::size_t w = 80;
  if (const char* env = std::getenv("COLUMNS"); env && *env) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end && *end == '\0' && v > 0) w = static_cast<std::size_t>(v);
  } else if (::isatty(STDOUT_FILENO)) {
    winsize ws{};
    if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) w = ws.ws_col;
  }
  return std::clamp<std::size_t>(w, 40, 200);
}

std::string wrap_text(const std::string& text, std::size_t width) {
  std::string out;
  std::istringstream lines(text);
  std::string line;
  bool first_line = true;
  while (std::getline(lines, line)) {
    if (!first_line) out += '\n';
    first_line = false;
    std::istringstream words(line);
    std::string word;
    std::size_t used = 0;
    while (words >> word) {
      if (used > 0 && used + 1 + word.size() > width) {
        out += '\n';
        used = 0;
      } else if (used > 0) {
        out += ' ';
        ++used;
      }
      out += word;
      used += word.size();
    }
  }
  if (!text.empty() && text.back() == '\n') out += '\n';
  return out;
}

HelpFormatter::HelpFormatter(std::size_t width) : width_(width) {}

void HelpFormatter::set_summary(const CLI::App* sub, std::string summary) {
  summaries_[sub] = std::move(summary);
}

std::string HelpFormatter::summary_of(const CLI::App* sub) const {
  if (const auto it = summaries_.find(sub); it != summaries_.end()) return it->second;
  // The description's first clause: what a subcommand registered without a summary does.
  const std::string& d = sub->get_description();
  std::size_t cut = d.size();
  for (const char* stop : {". ", ": ", " (", "; "}) cut = std::min(cut, d.find(stop));
  return d.substr(0, cut);
}

std::string HelpFormatter::make_subcommand(const CLI::App* sub) const {
  std::ostringstream out;
  const std::size_t room = width_ > column_width_ + 10 ? width_ - column_width_ : 10;
  CLI::detail::format_help(out, sub->get_display_name(true), wrap_text(summary_of(sub), room), column_width_);
  return out.str();
}

std::string HelpFormatter::make_description(const CLI::App* app) const {
  return wrap_text(CLI::Formatter::make_description(app), width_);
}

std::string HelpFormatter::make_option_desc(const CLI::Option* opt) const {
  const std::size_t room = width_ > column_width_ + 10 ? width_ - column_width_ : 10;
  return wrap_text(CLI::Formatter::make_option_desc(opt), room);
}

}  // namespace umbrella::cli
