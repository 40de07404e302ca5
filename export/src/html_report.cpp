// Self-contained HTML report pages and the small SVG charts they carry.
#include "umbrella/io/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/raster.hpp"

namespace umbrella::io {
namespace {

std::string anchor_of(const std::string& text) {
  std::string a;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      a.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    else if (!a.empty() && a.back() != '-')
      a.push_back('-');
  }
  while (!a.empty() && a.back() == '-') a.pop_back();
  return a.empty() ? "section" : a;
}

std::string fmt(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string data_uri(const std::string& mime, const std::string& bytes) {
  return "data:" + mime + ";base64," + base64(bytes);
}

// Marks the page with the number of pictures and of pictures that failed to decode, once every
// picture has settled (loaded or failed).
constexpr const char* kSelfCheck = R"JS(
<script>
(function () {
  function settle() {
    var imgs = Array.prototype.slice.call(document.images), broken = 0;
    imgs.forEach(function (im) {
      if (!im.complete || im.naturalWidth === 0) { broken++; console.error("broken image: " + im.alt); }
    });
    document.documentElement.setAttribute("data-images", String(imgs.length));
    document.documentElement.setAttribute("data-broken-images", String(broken));
  }
  var pending = Array.prototype.slice.call(document.images).map(function (im) {
    return im.decode ? im.decode().catch(function () {}) : Promise.resolve();
  });
  Promise.all(pending).then(settle);
})();
</script>
)JS";

// Nothing from the network: inline scripts and styles, data: pictures (the report is one file).
constexpr const char* kContentSecurityPolicy =
    "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
    "style-src 'unsafe-inline'; img-src data:\">\n";

constexpr const char* kStyle = R"CSS(
<style>
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { border-bottom: 2px solid #31688e; padding-bottom: .2em; }
h2 { margin-top: 2em; color: #31688e; }
table { border-collapse: collapse; margin: .8em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #eef3f7; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { display: inline-block; margin: .5em 1em .5em 0; vertical-align: top; }
figure img { max-width: min(100%, 640px); max-height: 600px; border: 1px solid #ddd; }
figcaption { font-size: 0.88em; color: #555; max-width: 720px; }
.note { background: #f4f4f4; border-left: 4px solid #999; padding: .4em .8em; }
.warn { background: #fff6e0; border-left: 4px solid #e0a000; padding: .4em .8em; }
nav ul { columns: 2; }
</style>
)CSS";

bool looks_numeric(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  return end && *end == '\0';
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out.push_back(c);
    }
  }
  return out;
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::heading(const std::string& text) {
  const std::string a = anchor_of(text) + "-" + std::to_string(toc_.size());
  toc_.push_back("<li><a href=\"#" + a + "\">" + html_escape(text) + "</a></li>");
  body_ += "<h2 id=\"" + a + "\">" + html_escape(text) + "</h2>\n";
}

void HtmlReport::paragraph(const std::string& text) {
  body_ += "<p>" + html_escape(text) + "</p>\n";
}

void HtmlReport::note(const std::string& text, bool warning) {
  body_ += std::string("<p class=\"") + (warning ? "warn" : "note") + "\">" + html_escape(text) + "</p>\n";
}

void HtmlReport::key_values(const std::vector<std::pair<std::string, std::string>>& rows) {
  body_ += "<table>\n";
  for (const auto& [k, v] : rows)
    body_ += "<tr><th>" + html_escape(k) + "</th><td" + (looks_numeric(v) ? " class=\"num\"" : "") + ">" +
             html_escape(v) + "</td></tr>\n";
  body_ += "</table>\n";
}

void HtmlReport::table(const std::vector<std::string>& header,
                       const std::vector<std::vector<std::string>>& rows, const std::string& caption) {
  body_ += "<table>\n";
  if (!caption.empty()) body_ += "<caption>" + html_escape(caption) + "</caption>\n";
  body_ += "<tr>";
  for (const auto& h : header) body_ += "<th>" + html_escape(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& r : rows) {
    body_ += "<tr>";
    for (std::size_t i = 0; i < std::max(header.size(), r.size()); ++i) {
      const std::string v = i < r.size() ? r[i] : "";
      body_ +=
          std::string("<td") + (looks_numeric(v) ? " class=\"num\"" : "") + ">" + html_escape(v) + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlReport::png(const std::string& png_bytes, const std::string& alt, const std::string& caption) {
  pictures({{"image/png", png_bytes, caption.empty() ? alt : caption}});
}

void HtmlReport::svg(const std::string& svg_text, const std::string& alt, const std::string& caption) {
  pictures({{"image/svg+xml", svg_text, caption.empty() ? alt : caption}});
}

void HtmlReport::pictures(const std::vector<Picture>& items) {
  body_ += "<div>\n";
  for (const auto& p : items) {
    UMBRELLA_REQUIRE(!p.bytes.empty(), "report: picture \"", p.caption, "\" is empty");
    body_ += "<figure><img alt=\"" + html_escape(p.caption) + "\" src=\"" + data_uri(p.mime, p.bytes) +
             "\"><figcaption>" + html_escape(p.caption) + "</figcaption></figure>\n";
  }
  body_ += "</div>\n";
}

void HtmlReport::view3d(const View3dScene& scene) {
  body_ += view3d_html(scene);
}

std::string HtmlReport::html() const {
  std::string out = std::string("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n") +
                    kContentSecurityPolicy + "<title>" + html_escape(title_) + "</title>\n" + kStyle +
                    "</head>\n<body>\n<h1>" + html_escape(title_) + "</h1>\n";
  if (!toc_.empty()) {
    out += "<nav><ul>\n";
    for (const auto& t : toc_) out += t + "\n";
    out += "</ul></nav>\n";
  }
  out += body_;
  out += kSelfCheck;
  out += "</body>\n</html>\n";
  return out;
}

void HtmlReport::write(const std::string& path) const {
  const std::string page = html();
  core::write_file_atomically(path, [&](std::ostream& os) { os << page; });
}

std::string colorbar_svg(double lo, double hi, const std::string& label) {
  std::ostringstream s;
  const int w = 110, h = 300, bar_x = 12, bar_w = 22, top = 20, bottom = h - 20;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 "
    << w << ' ' << h << "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n"
    << "<defs><linearGradient id=\"cb\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n";
  for (int k = 0; k <= 10; ++k) {
    const Rgb c = viridis(k / 10.0);
    s << "<stop offset=\"" << k / 10.0 << "\" stop-color=\"rgb(" << int(c.r) << ',' << int(c.g) << ','
      << int(c.b) << ")\"/>\n";
  }
  s << "</linearGradient></defs>\n<rect x=\"" << bar_x << "\" y=\"" << top << "\" width=\"" << bar_w
    << "\" height=\"" << bottom - top << "\" fill=\"url(#cb)\" stroke=\"#444\"/>\n";
  for (int k = 0; k <= 4; ++k) {
    const double y = bottom - k * (bottom - top) / 4.0;
    s << "<line x1=\"" << bar_x + bar_w << "\" y1=\"" << y << "\" x2=\"" << bar_x + bar_w + 4 << "\" y2=\""
      << y << "\" stroke=\"#444\"/><text x=\"" << bar_x + bar_w + 7 << "\" y=\"" << y + 4 << "\">"
      << html_escape(fmt(lo + k * (hi - lo) / 4)) << "</text>\n";
  }
  s << "<text x=\"4\" y=\"12\">" << html_escape(label) << "</text>\n</svg>\n";
  return s.str();
}

std::string bar_chart_svg(const std::vector<double>& values, const std::string& title,
                          const std::string& y_label, double threshold) {
  UMBRELLA_REQUIRE(!values.empty(), "bar chart \"", title, "\": no values");
  for (double v : values)
    UMBRELLA_REQUIRE(std::isfinite(v), "bar chart \"", title, "\": a value is not finite");
  const int w = 720, h = 300, left = 70, right = 15, top = 30, bottom = 40;
  double lo = std::min({0.0, threshold, *std::min_element(values.begin(), values.end())});
  double hi = std::max({0.0, threshold, *std::max_element(values.begin(), values.end())});
  if (hi - lo <= 0) hi = lo + 1;
  const double pad = 0.05 * (hi - lo);
  lo -= lo < 0 ? pad : 0;
  hi += pad;
  auto ymap = [&](double v) { return top + (hi - v) / (hi - lo) * (h - top - bottom); };
  const double bw = double(w - left - right) / values.size();
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 "
    << w << ' ' << h << "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left << "\" y=\"18\" font-size=\"13\">" << html_escape(title) << "</text>\n";
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double y0 = ymap(0), y1 = ymap(values[i]);
    s << "<rect x=\"" << left + i * bw + 0.1 * bw << "\" y=\"" << std::min(y0, y1) << "\" width=\""
      << 0.8 * bw << "\" height=\"" << std::abs(y1 - y0) << "\" fill=\""
      << (values[i] < threshold ? "#d62728" : "#31688e") << "\"/>\n";
  }
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + k * (hi - lo) / 4, y = ymap(v);
    s << "<line x1=\"" << left - 4 << "\" y1=\"" << y << "\" x2=\"" << w - right << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">"
      << html_escape(fmt(v)) << "</text>\n";
  }
  s << "<line x1=\"" << left << "\" y1=\"" << ymap(threshold) << "\" x2=\"" << w - right << "\" y2=\""
    << ymap(threshold) << "\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>\n"
    << "<line x1=\"" << left << "\" y1=\"" << ymap(0) << "\" x2=\"" << w - right << "\" y2=\"" << ymap(0)
    << "\" stroke=\"#444\"/>\n"
    << "<text transform=\"translate(14," << (top + h - bottom) / 2
    << ") rotate(-90)\" text-anchor=\"middle\">" << html_escape(y_label) << "</text>\n"
    << "<text x=\"" << (left + w - right) / 2 << "\" y=\"" << h - 10 << "\" text-anchor=\"middle\">"
    << values.size() << " entries</text>\n</svg>\n";
  return s.str();
}

}  // namespace umbrella::io
