#pragma once
// Checks every CNC file a shop opens (issue 19), shared by the export and layout tests: a DXF sheet
// parsed back (layer names, polylines, labels) and a G-code program parsed back against the
// tool-centre polylines of its DXF.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "umbrella/fab/parts/part_label.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::test {

using core::Vec2;

inline double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * (b - a) - p).norm();
}
inline double distance_to_closed(const Vec2& p, const std::vector<Vec2>& poly) {
  double d = 1e300;
  for (std::size_t i = 0; i < poly.size(); ++i)
    d = std::min(d, segment_distance(p, poly[i], poly[(i + 1) % poly.size()]));
  return d;
}
inline bool inside(const Vec2& p, const std::vector<Vec2>& poly) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 a = poly[i], b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}
inline double signed_area(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2 &u = p[i], &v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}
inline double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
/// Segments [a, b] and [c, d] share a point (touching counts).
inline bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a), d3 = cross2(d - c, a - c),
               d4 = cross2(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  return segment_distance(c, a, b) < 1e-12 || segment_distance(d, a, b) < 1e-12 ||
         segment_distance(a, c, d) < 1e-12 || segment_distance(b, c, d) < 1e-12;
}
/// Boundary distance of two closed polygons (0 when their edges meet).
inline double polygon_distance(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  double d = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < q.size(); ++j) {
      const Vec2 &a = p[i], &b = p[(i + 1) % p.size()], &c = q[j], &e = q[(j + 1) % q.size()];
      if (segments_meet(a, b, c, e)) return 0;
      d = std::min({d, segment_distance(a, c, e), segment_distance(b, c, e), segment_distance(c, a, b),
                    segment_distance(e, a, b)});
    }
  return d;
}
/// A closed polyline whose non-adjacent edges never meet.
inline bool is_simple(const std::vector<Vec2>& p) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing edge
      if (segments_meet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return false;
    }
  return true;
}
/// The R12 layer-name rule: A–Z, 0–9, '_', '-', '$'.
inline bool r12_layer_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '$';
  });
}
inline bool starts_with(const std::string& s, const std::string& p) {
  return s.rfind(p, 0) == 0;
}

/// The corners of a TEXT's box with the font allowance of fab::PartLabel (advance, descender).
inline std::vector<Vec2> label_box(const io::DxfText& t) {
  const double a = t.rotation_deg * 3.14159265358979323846 / 180;
  const Vec2 u(std::cos(a), std::sin(a)), n(-u.y(), u.x());
  const double w = static_cast<double>(t.text.size()) * fab::kLabelAdvance * t.height;
  const Vec2 o = t.position - fab::kLabelDescent * t.height * n;
  return {o, o + w * u, o + w * u + (1 + fab::kLabelDescent) * t.height * n,
          o + (1 + fab::kLabelDescent) * t.height * n};
}

struct SheetCheck {
  int labels = 0, outlines = 0, polylines = 0;
};

/// Parses one CNC sheet DXF back and asserts what a shop needs (issue 19): R12-valid layer names;
/// no two consecutive points (closing pair included) within 1e-4 mm; every closed polyline simple;
/// outside contours counter-clockwise and holes clockwise; every label inside one part's outline and
/// at least `clearance` (the tool radius) from that outline, every hole, pocket and holding tab.
inline SheetCheck check_cnc_sheet(const std::string& path, double clearance) {
  SCOPED_TRACE(path);
  const io::DxfDocument d = io::read_dxf(path);
  SheetCheck r;
  for (const auto& l : d.layers) EXPECT_TRUE(r12_layer_name(l.name)) << "layer " << l.name;
  std::vector<const io::DxfPolyline*> outlines, keep_out;
  for (const auto& p : d.polylines) {
    ++r.polylines;
    EXPECT_TRUE(r12_layer_name(p.layer)) << "entity layer " << p.layer;
    const std::size_t n = p.points.size();
    for (std::size_t i = 0; i + 1 < n + (p.closed ? 1 : 0); ++i)
      EXPECT_GT((p.points[(i + 1) % n] - p.points[i]).norm(), 1e-4)
          << p.layer << ": repeated point " << p.points[i].transpose();
    if (!p.closed) continue;
    EXPECT_TRUE(is_simple(p.points)) << p.layer << " polyline of " << n << " points crosses itself";
    const double area = signed_area(p.points);
    if (starts_with(p.layer, "CUT_OUTSIDE") || starts_with(p.layer, "TOOLPATH_OUTSIDE")) {
      EXPECT_GT(area, 0) << p.layer << " is not counter-clockwise";
    }
    if (starts_with(p.layer, "CUT_INSIDE") || starts_with(p.layer, "TOOLPATH_INSIDE")) {
      EXPECT_LT(area, 0) << p.layer << " is not clockwise";
    }
    if (starts_with(p.layer, "CUT_OUTSIDE")) outlines.push_back(&p);
    if (starts_with(p.layer, "CUT_INSIDE") || starts_with(p.layer, "POCKET") || starts_with(p.layer, "TABS"))
      keep_out.push_back(&p);
  }
  r.outlines = static_cast<int>(outlines.size());
  for (const auto& t : d.texts) {
    if (t.layer != "ENGRAVE_LABEL") continue;
    ++r.labels;
    SCOPED_TRACE("label " + t.text);
    const std::vector<Vec2> box = label_box(t);
    const Vec2 c = 0.25 * (box[0] + box[1] + box[2] + box[3]);
    const io::DxfPolyline* part = nullptr;
    for (const auto* o : outlines)
      if (inside(c, o->points)) part = o;
    EXPECT_NE(part, nullptr) << "label centre " << c.transpose() << " lies on no part";
    if (!part) continue;
    for (const Vec2& q : box)
      EXPECT_TRUE(inside(q, part->points)) << "corner " << q.transpose() << " off its part";
    EXPECT_GE(polygon_distance(box, part->points), clearance - 1e-6) << "too close to the outline";
    for (const auto* k : keep_out) {
      EXPECT_GE(polygon_distance(box, k->points), clearance - 1e-6) << "too close to " << k->layer;
      EXPECT_FALSE(inside(c, k->points)) << "label inside " << k->layer;
    }
  }
  return r;
}

// ------------------------------------------------------------------------------------------
// A tiny G-code reader: modal G0/G1 with X Y Z F, and our "(contour N: op part, ...)" comments.

struct GcodeMove {
  bool rapid = false;
  bool has_xy = false, has_z = false;
  double x = 0, y = 0, z = 0;  ///< position after the move
};
struct GcodeContour {
  std::string op, part;
  std::vector<GcodeMove> moves;
};
struct GcodeProgram {
  std::vector<std::string> lines, comments;
  std::vector<GcodeContour> contours;
  std::vector<GcodeMove> moves;  ///< all moves
};

inline GcodeProgram parse_gcode(const std::string& path) {
  GcodeProgram p;
  std::istringstream in(test::read_text(path));
  std::string line;
  double x = 0, y = 0, z = 0;
  int motion = -1;
  while (std::getline(in, line)) {
    p.lines.push_back(line);
    if (line.empty()) continue;
    if (line.front() == '(') {
      const std::string c = line.substr(1, line.size() - 2);
      p.comments.push_back(c);
      if (c.rfind("contour ", 0) == 0) {
        std::istringstream cs(c);
        std::string word, number;
        GcodeContour k;
        cs >> word >> number >> k.op >> k.part;
        if (!k.part.empty() && k.part.back() == ',') k.part.pop_back();
        p.contours.push_back(k);
      }
      continue;
    }
    std::istringstream ws(line);
    std::string w;
    GcodeMove m;
    bool moved = false;
    while (ws >> w) {
      const char c = w[0];
      const double v = w.size() > 1 ? std::stod(w.substr(1)) : 0;
      if (c == 'G' && (w == "G0" || w == "G1")) motion = w == "G0" ? 0 : 1;
      if (c == 'X') x = v, m.has_xy = moved = true;
      if (c == 'Y') y = v, m.has_xy = moved = true;
      if (c == 'Z') z = v, m.has_z = moved = true;
    }
    if (!moved) continue;
    EXPECT_GE(motion, 0) << "move without G0/G1: " << line;
    m.rapid = motion == 0;
    m.x = x, m.y = y, m.z = z;
    p.moves.push_back(m);
    if (!p.contours.empty()) p.contours.back().moves.push_back(m);
  }
  return p;
}

/// Asserts what a controller and a sender need of any program (issue 19): comment lines of at
/// most 120 characters, and no move to where the tool already is (no two identical positions in a
/// row).
inline void expect_clean_program(const GcodeProgram& g) {
  for (const auto& l : g.lines)
    if (!l.empty() && l.front() == '(') {
      EXPECT_LE(l.size(), 120u) << l;
    }
  for (std::size_t i = 1; i < g.moves.size(); ++i) {
    const GcodeMove &a = g.moves[i - 1], &b = g.moves[i];
    EXPECT_FALSE(a.x == b.x && a.y == b.y && a.z == b.z)
        << "repeated move to " << b.x << " " << b.y << " " << b.z;
  }
}

/// The polyline of `dxf` on a layer `on_layer` accepts that starts where `pass` starts and that
/// `pass` follows both ways within 1e-3 mm (every pass point near the polyline, every vertex near
/// a pass point), or null.
template <class OnLayer>
const io::DxfPolyline* matching_polyline(const std::vector<Vec2>& pass, const io::DxfDocument& dxf,
                                         OnLayer on_layer) {
  for (const auto& l : dxf.polylines) {
    if (!on_layer(l.layer) || (l.points.front() - pass.front()).norm() > 1e-3) continue;
    bool ok = true;
    for (const auto& q : pass) ok = ok && distance_to_closed(q, l.points) < 1e-3;
    for (const auto& v : l.points) {
      double d = 1e300;
      for (const auto& q : pass) d = std::min(d, (q - v).norm());
      ok = ok && d < 1e-3;
    }
    if (ok) return &l;
  }
  return nullptr;
}

/// The final pass of every contour follows one TOOLPATH_* polyline of `dxf` (within 1e-3 mm both
/// ways), one program contour per toolpath polyline (far-face pocket rings excepted: a second
/// setup), and each contour goes down to `through_z` (inside/outside) or its pocket floor.
inline void expect_program_follows_dxf(const GcodeProgram& g, const io::DxfDocument& dxf, double through_z) {
  std::map<std::string, int> dxf_count, nc_count;
  for (const auto& l : dxf.polylines)
    if (starts_with(l.layer, "TOOLPATH_") && !starts_with(l.layer, "TOOLPATH_POCKET_BACK"))
      ++dxf_count[l.layer];
  for (const auto& c : g.contours) {
    SCOPED_TRACE(c.op + " " + c.part);
    double deepest = 1e300;
    for (const auto& m : c.moves) deepest = std::min(deepest, m.z);
    if (c.op != "pocket") {
      EXPECT_NEAR(deepest, through_z, 1e-9);
    }
    std::size_t k = 0;
    while (k < c.moves.size() && !(c.moves[k].has_z && std::abs(c.moves[k].z - deepest) < 1e-12)) ++k;
    ASSERT_LT(k, c.moves.size());
    std::vector<Vec2> pass{Vec2(c.moves[k].x, c.moves[k].y)};
    for (std::size_t j = k + 1; j < c.moves.size() && !c.moves[j].rapid; ++j)
      if (c.moves[j].has_xy) pass.push_back(Vec2(c.moves[j].x, c.moves[j].y));
    const std::string prefix = c.op == "pocket"   ? "TOOLPATH_POCKET_D"
                               : c.op == "inside" ? "TOOLPATH_INSIDE_T"
                                                  : "TOOLPATH_OUTSIDE_T";
    const io::DxfPolyline* match =
        matching_polyline(pass, dxf, [&](const std::string& l) { return starts_with(l, prefix); });
    ASSERT_NE(match, nullptr) << "final pass matches no " << prefix << " polyline";
    ++nc_count[match->layer];
    EXPECT_LT((pass.back() - pass.front()).norm(), 1e-9) << "the pass closes the contour";
  }
  EXPECT_EQ(nc_count, dxf_count);
}

}  // namespace umbrella::test
