#pragma once
// A self-contained HTML report (one file, no network): headings, text, tables and pictures
// embedded as data: URIs. The page checks itself when it loads: it counts the pictures that
// failed to decode and records the count on <html data-images=".." data-broken-images="..">
// (and logs each one with console.error), so a headless browser can verify the report. A
// Content-Security-Policy allows inline scripts and styles and data: pictures only: the page
// cannot load anything from the network, and a browser logs any attempt.
#include <string>
#include <utility>
#include <vector>

#include "umbrella/io/view3d.hpp"

namespace umbrella::io {

/// &, <, >, " and ' as HTML entities.
std::string html_escape(const std::string& text);

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);

  /// A section heading (h2) with an anchor; listed in the table of contents.
  void heading(const std::string& text);
  /// A paragraph of plain text (escaped).
  void paragraph(const std::string& text);
  /// A highlighted note (warnings: amber; otherwise grey).
  void note(const std::string& text, bool warning = false);
  /// A two-column table of settings or figures.
  void key_values(const std::vector<std::pair<std::string, std::string>>& rows);
  /// A table; rows shorter than the header are padded.
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
             const std::string& caption = "");
  /// A picture from PNG bytes or SVG text, embedded as a data: URI.
  void png(const std::string& png_bytes, const std::string& alt, const std::string& caption);
  void svg(const std::string& svg_text, const std::string& alt, const std::string& caption);
  /// Several pictures side by side (each {mime type, bytes, caption}).
  struct Picture {
    std::string mime, bytes, caption;
  };
  void pictures(const std::vector<Picture>& items);
  /// The interactive 3D view of a structure (view3d.hpp), three.js included.
  void view3d(const View3dScene& scene);

  std::string html() const;
  /// Writes the page atomically.
  void write(const std::string& path) const;

 private:
  std::string title_;
  std::vector<std::string> toc_;
  std::string body_;
};

/// A vertical colour bar (viridis) from lo to hi with a label, as SVG.
std::string colorbar_svg(double lo, double hi, const std::string& label);

/// A bar chart of `values` (one bar per entry, in the given order), bars with value < threshold
/// drawn red; y-axis label and a dashed line at `threshold`. SVG.
std::string bar_chart_svg(const std::vector<double>& values, const std::string& title,
                          const std::string& y_label, double threshold);

}  // namespace umbrella::io
