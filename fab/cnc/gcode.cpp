#include "umbrella/fab/cnc/gcode.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::fab {

using core::Vec2;

const char* to_string(GcodeDialect d) {
  return d == GcodeDialect::Grbl ? "grbl" : "linuxcnc";
}

GcodeDialect parse_gcode_dialect(const std::string& s) {
  std::string l = s;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  if (l == "grbl") return GcodeDialect::Grbl;
  if (l == "linuxcnc") return GcodeDialect::LinuxCnc;
  throw InvalidInput(str_cat("--gcode-dialect: expected grbl or linuxcnc (got '", s, "')"));
}

namespace {

std::string num(double v) {
  char b[48];
  // 4 decimals (0.1 µm): below any router's resolution, and no "-0.0000".
  std::snprintf(b, sizeof b, "%.4f", std::abs(v) < 5e-5 ? 0.0 : v);
  return b;
}

// Longest comment line, parentheses included: some grbl senders cap lines at 127 characters.
constexpr std::size_t kMaxCommentLine = 120;

// Emits moves, keeping the modal feed and the current position so nothing redundant is written
// (no move to where the tool already is).
class Program {
 public:
  explicit Program(GcodeReport& rep) : rep_(rep) {}
  void line(const std::string& s) { os_ << s << "\n"; }
  // Parenthesised comments nest in neither dialect: brackets instead. A long comment is wrapped at
  // blanks into several comment lines of at most kMaxCommentLine characters.
  void comment(std::string s) {
    for (char& c : s) {
      if (c == '(') c = '[';
      if (c == ')') c = ']';
    }
    const std::size_t width = kMaxCommentLine - 2;
    while (s.size() > width) {
      std::size_t cut = s.rfind(' ', width);
      if (cut == std::string::npos || cut == 0) cut = width;
      os_ << "(" << s.substr(0, cut) << ")\n";
      s = s.substr(s[cut] == ' ' ? cut + 1 : cut);
    }
    os_ << "(" << s << ")\n";
  }
  void rapid_z(double z) {
    if (z == z_) return;
    line("G0 Z" + num(z));
    z_ = z;
  }
  void rapid_xy(const Vec2& p) {
    const std::string xy = "X" + num(p.x()) + " Y" + num(p.y());
    if (xy == xy_) return;
    line("G0 " + xy);
    xy_ = xy;
  }
  void feed_z(double z, double f) {
    if (z == z_) return;
    line("G1 Z" + num(z) + feed(f));
    z_ = z;
    rep_.deepest_z_mm = std::min(rep_.deepest_z_mm, z);
  }
  void feed_xy(const Vec2& p, double f) {
    const std::string xy = "X" + num(p.x()) + " Y" + num(p.y());
    if (xy == xy_) return;
    line("G1 " + xy + feed(f));
    xy_ = xy;
  }
  double z() const { return z_; }
  std::string str() const { return os_.str(); }

 private:
  std::string feed(double f) {
    if (f == f_) return "";
    f_ = f;
    char b[32];
    std::snprintf(b, sizeof b, " F%.0f", f);
    return b;
  }
  std::ostringstream os_;
  GcodeReport& rep_;
  double z_ = std::nan("");
  double f_ = -1;
  std::string xy_;  ///< the current X Y as written ("" before the first XY move)
};

int order(CutOperation op) {
  switch (op) {
    case CutOperation::Pocket:
      return 0;
    case CutOperation::Inside:
      return 1;
    case CutOperation::Outside:
      return 2;
    case CutOperation::PocketBack:
      return 3;
  }
  return 4;
}

bool in_tab(const ToolpathContour& c, double s) {
  for (const auto& [a, b] : c.tabs)
    if (s > a && s < b) return true;
  return false;
}

// One pass round the closed path at depth z: segments are split at tab boundaries, and over a tab
// the tool runs at max(z, z_tab). The first move of the pass is the plunge (or the step down).
void mill_pass(Program& g, const ToolpathContour& c, double z, double z_tab, const ProcessProfile& prof,
               GcodeReport& rep) {
  const double feed = prof.tool.feed_mm_min, plunge = prof.tool.plunge_mm_min;
  const bool lifts = !c.tabs.empty() && z < z_tab;
  const std::size_t n = c.path.size();
  double s0 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = c.path[i], b = c.path[(i + 1) % n];
    const double len = (b - a).norm();
    std::vector<double> cuts{0.0, len};  // local arc lengths where the tab state may change
    if (lifts)
      for (const auto& [t0, t1] : c.tabs)
        for (double t : {t0, t1})
          if (t > s0 && t < s0 + len) cuts.push_back(t - s0);
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double u0 = cuts[k], u1 = cuts[k + 1];
      if (u1 - u0 <= 0) continue;
      const bool tab = lifts && in_tab(c, s0 + 0.5 * (u0 + u1));
      const double target = tab ? z_tab : z;
      if (tab && g.z() != target) ++rep.tab_lifts;
      g.feed_z(target, plunge);
      g.feed_xy(len > 0 ? Vec2(a + (b - a) * (u1 / len)) : b, feed);
    }
    s0 += len;
  }
}

}  // namespace

std::string sheet_gcode(const std::vector<ToolpathContour>& contours, const ProcessProfile& prof,
                        const CncSheet& sheet, GcodeDialect dialect, GcodeReport* report) {
  UMBRELLA_REQUIRE(prof.process == Process::Cnc, "--gcode: needs a cnc profile (", prof.name, " is a ",
                   to_string(prof.process), " profile)");
  GcodeReport rep;
  const double T = sheet.thickness_mm, safe = prof.gcode.safe_z_mm;
  const double through = T + prof.gcode.breakthrough_mm;
  const double z_tab = -(T - prof.tabs.height_mm);
  std::vector<const ToolpathContour*> todo;
  std::set<std::string> back_parts;
  int counts[4] = {0, 0, 0, 0};
  for (const auto& c : contours) {
    UMBRELLA_REQUIRE(c.path.size() >= 2, "--gcode: contour of ", c.part, " has fewer than 2 points");
    if (c.operation == CutOperation::PocketBack) {
      ++rep.skipped_back_pockets;
      back_parts.insert(c.part);
      continue;
    }
    todo.push_back(&c);
    ++counts[order(c.operation)];
  }
  std::stable_sort(todo.begin(), todo.end(), [](const ToolpathContour* a, const ToolpathContour* b) {
    return order(a->operation) < order(b->operation);
  });

  Program g(rep);
  const std::string name = !sheet.gcode_file.empty() ? std::filesystem::path(sheet.gcode_file).stem().string()
                           : !sheet.file.empty()     ? std::filesystem::path(sheet.file).stem().string()
                                                     : sheet.material;
  char b[512];
  std::snprintf(b, sizeof b, "umbrella-fab G-code, sheet %s: %.1f mm %s, %.0f x %.0f mm, profile %s",
                name.c_str(), T, sheet.material.c_str(), prof.sheet_width_mm, prof.sheet_height_mm,
                prof.name.c_str());
  g.comment(b);
  g.comment(str_cat("dialect ", to_string(dialect),
                    "; units mm (G21), absolute (G90); Z0 = top face of the stock, X0 Y0 = sheet corner"));
  std::snprintf(
      b, sizeof b,
      "tool %.3f mm flat end mill; paths are tool-centre paths (no cutter compensation); spindle %.0f rpm "
      "(tool.spindle_rpm, default 18000)",
      prof.tool.diameter_mm, prof.tool.spindle_rpm);
  g.comment(b);
  std::snprintf(b, sizeof b,
                "feed %.0f mm/min, plunge %.0f mm/min, equal passes of at most %.3f mm, safe Z %s",
                prof.tool.feed_mm_min, prof.tool.plunge_mm_min, prof.tool.step_down_mm, num(safe).c_str());
  g.comment(b);
  std::snprintf(b, sizeof b,
                "through-cuts to Z%s = thickness %.3f + breakthrough %.3f mm; pockets to their depth",
                num(-through).c_str(), T, prof.gcode.breakthrough_mm);
  g.comment(b);
  if (prof.tabs.enabled) {
    std::snprintf(b, sizeof b, "holding tabs: %d per outline, %.3f mm long, Z lifts to Z%s leaving %.3f mm",
                  prof.tabs.count, prof.tabs.width_mm, num(z_tab).c_str(), prof.tabs.height_mm);
    g.comment(b);
  } else {
    g.comment("holding tabs: none (tabs.enabled is false)");
  }
  std::snprintf(b, sizeof b, "order: %d pocket rings, %d inside contours, %d outside contours", counts[0],
                counts[1], counts[2]);
  g.comment(b);
  if (rep.skipped_back_pockets > 0) {
    std::string parts;
    for (const auto& p : back_parts) parts += " " + p;
    g.comment(
        str_cat("NOT IN THIS PROGRAM: ", rep.skipped_back_pockets,
                " pocket rings on the far face (layer TOOLPATH_POCKET_BACK_*, a second setup):", parts));
  }
  g.line(dialect == GcodeDialect::Grbl ? "G21 G90" : "G21 G90 G17 G40 G49 G80 G64 P0.01");
  g.rapid_z(safe);
  std::snprintf(b, sizeof b, "M3 S%.0f", prof.tool.spindle_rpm);
  g.line(b);
  if (prof.gcode.spindle_dwell_s > 0) {
    std::snprintf(b, sizeof b, "G4 P%g", prof.gcode.spindle_dwell_s);
    g.line(b);
  }
  int index = 0;
  for (const ToolpathContour* c : todo) {
    const bool is_through = c->operation == CutOperation::Inside || c->operation == CutOperation::Outside;
    const double depth = is_through ? through : c->depth_mm;
    const int passes = std::max(1, static_cast<int>(std::ceil(depth / prof.tool.step_down_mm - 1e-9)));
    std::snprintf(b, sizeof b, "contour %d: %s %s, to Z%s in %d passes%s", ++index, to_string(c->operation),
                  c->part.c_str(), num(-depth).c_str(), passes,
                  c->tabs.empty() ? "" : str_cat(", ", c->tabs.size(), " tabs").c_str());
    g.comment(b);
    g.rapid_z(safe);
    g.rapid_xy(c->path.front());
    for (int k = 1; k <= passes; ++k) mill_pass(g, *c, -depth * k / passes, z_tab, prof, rep);
    g.rapid_z(safe);
    rep.passes += passes;
    ++rep.contours;
  }
  g.line("M5");
  g.line(dialect == GcodeDialect::Grbl ? "M30" : "M2");
  if (report) *report = rep;
  return g.str();
}

GcodeReport write_gcode(const std::string& path, const std::vector<ToolpathContour>& contours,
                        const ProcessProfile& prof, const CncSheet& sheet, GcodeDialect dialect) {
  GcodeReport rep;
  const std::string text = sheet_gcode(contours, prof, sheet, dialect, &rep);
  core::write_file_atomically(path, [&](std::ostream& os) { os << text; });
  return rep;
}

}  // namespace umbrella::fab
