#pragma once
// Help text the way git or cargo print it: the list of subcommands gives one short line each
// (what it does), and `SUBCOMMAND --help` gives the full description and the option texts
// wrapped to the terminal's width, then the examples as typed.
#include <CLI/CLI.hpp>
#include <map>
#include <string>

namespace umbrella::cli {

/// Columns of the terminal stdout is on: $COLUMNS when set, else the terminal's width, else 80
/// (help written to a file or a pipe); clamped to [40, 200].
std::size_t terminal_width();

/// `text` wrapped at spaces to lines of at most `width` characters (a longer word stays whole);
/// its own line breaks are kept.
std::string wrap_text(const std::string& text, std::size_t width);

class HelpFormatter : public CLI::Formatter {
 public:
  explicit HelpFormatter(std::size_t width);

  /// The one-line summary shown for `sub` in its parent's list. Without one, the list shows the
  /// description's first clause, cut to fit.
  void set_summary(const CLI::App* sub, std::string summary);

  std::string make_subcommand(const CLI::App* sub) const override;
  std::string make_description(const CLI::App* app) const override;
  std::string make_option_desc(const CLI::Option* opt) const override;

 private:
  std::string summary_of(const CLI::App* sub) const;
  std::size_t width_;
  std::map<const CLI::App*, std::string> summaries_;
};

}  // namespace umbrella::cli
