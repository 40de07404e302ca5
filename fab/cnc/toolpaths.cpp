#include "umbrella/fab/cnc/toolpaths.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "../parts/polygon_ops.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/cnc/gcode.hpp"

namespace umbrella::fab {

using core::Vec2;

namespace {
// Tolerance below which two consecutive points of a written polyline count as one, mm.
constexpr double kRepeatTolerance = 1e-4;

// "<prefix><v>" with `digits` decimals and '_' for the decimal point: the R12 layer-name rule
// (A–Z, 0–9, '_', '-', '$') allows no '.', and R2000 gets the same names ("CUT_OUTSIDE_T3_0").
std::string fmt(const char* prefix, double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%s%.*f", prefix, digits, v);
  std::string s = b;
  std::replace(s.begin(), s.end(), '.', '_');
  return s;
}
const Part& part_named(const PartSet& s, const std::string& n) {
  const Part* p = s.find(n);
  UMBRELLA_REQUIRE(p != nullptr, "unknown part ", n);
  return *p;
}
io::Polygon2 transform(const io::Polygon2& p, const SheetPart& sp) {
  io::Polygon2 out;
  for (const auto& q : p.points) out.points.push_back(Vec2(sp.mirrored ? -q.x() : q.x(), q.y()) + sp.offset);
  // Mirroring flips orientation; restore it so outers stay CCW and holes CW.
  if (sp.mirrored) out = poly::reversed(out);
  return out;
}
io::Region2 transform(const io::Region2& r, const SheetPart& sp) {
  io::Region2 out{transform(r.outer, sp), {}};
  for (const auto& h : r.holes) out.holes.push_back(transform(h, sp));
  return out;
}
double perimeter(const io::Polygon2& p) {
  double L = 0;
  for (std::size_t i = 0; i < p.points.size(); ++i)
    L += (p.points[(i + 1) % p.points.size()] - p.points[i]).norm();
  return L;
}
// Point and unit tangent at arc length s along a closed polygon.
std::pair<Vec2, Vec2> point_at(const io::Polygon2& p, double s) {
  const std::size_t n = p.points.size();
  for (std::size_t i = 0;; i = (i + 1) % n) {
    const Vec2 a = p.points[i], b = p.points[(i + 1) % n];
    const double L = (b - a).norm();
    if (s <= L && L > 0) return {a + (b - a) * (s / L), (b - a) / L};
    s -= L;
  }
}
bool is_flat_part(const Part& p) {
  return p.kind != PartKind::Spacer;
}
// Bounding box of a part's outline in sheet coordinates for a given mirroring, before offset.
core::BoundingBox local_box(const Part& p, bool mirrored) {
  core::BoundingBox b;
  for (const auto& q : p.outline.outer.points) b.extend({mirrored ? -q.x() : q.x(), q.y(), 0});
  return b;
}
}  // namespace

std::string layer_cut_outside(double t) {
  return fmt("CUT_OUTSIDE_T", t, 1);
}
std::string layer_cut_inside(double t) {
  return fmt("CUT_INSIDE_T", t, 1);
}
std::string layer_pocket(double d) {
  return fmt("POCKET_D", d, 2);
}
std::string layer_toolpath_outside(double t) {
  return fmt("TOOLPATH_OUTSIDE_T", t, 1);
}
std::string layer_toolpath_inside(double t) {
  return fmt("TOOLPATH_INSIDE_T", t, 1);
}
std::string layer_toolpath_pocket(double d) {
  return fmt("TOOLPATH_POCKET_D", d, 2);
}

const char* to_string(CutOperation op) {
  switch (op) {
    case CutOperation::Pocket:
      return "pocket";
    case CutOperation::PocketBack:
      return "pocket-back";
    case CutOperation::Inside:
      return "inside";
    case CutOperation::Outside:
      return "outside";
  }
  return "?";
}

namespace {

// One pass over the sheet's parts builds both the DXF document and the tool-centre contours, so
// the G-code follows exactly the polylines of the TOOLPATH_* layers. Either output may be null.
void build_sheet(const PartSet& set, const ProcessProfile& prof, const CncSheet& sheet, io::DxfDocument* doc,
                 std::vector<ToolpathContour>* contours) {
  const double T = sheet.thickness_mm, r = 0.5 * prof.tool.diameter_mm;
  io::DxfDocument scratch;
  io::DxfDocument& d = doc ? *doc : scratch;
  std::map<std::string, int> layers;
  auto layer = [&](const std::string& name, int color) {
    if (!layers.count(name)) {
      layers[name] = color;
      d.layers.push_back({name, color});
    }
    return name;
  };
  // Every polyline without repeated points, outside contours counter-clockwise and holes
  // clockwise (what CAM importers and controllers accept); a contour is exactly its polyline.
  auto add = [&](const std::string& l, const io::Polygon2& p, double z, bool ccw = true) {
    const io::Polygon2 q = poly::cleaned(p, kRepeatTolerance, ccw);
    d.polylines.push_back({l, q.points, z, true});
    return q;
  };
  auto contour = [&](CutOperation op, const std::string& part, const io::Polygon2& p, double depth) {
    if (!contours) return static_cast<ToolpathContour*>(nullptr);
    contours->push_back({op, part, p.points, depth, {}});
    return &contours->back();
  };
  layer("SHEET", 9);
  add("SHEET", poly::rect(0, 0, prof.sheet_width_mm, prof.sheet_height_mm), 0);
  const std::string cut_out = layer(layer_cut_outside(T), 1), cut_in = layer(layer_cut_inside(T), 5);
  const std::string tp_out = layer(layer_toolpath_outside(T), 6), tp_in = layer(layer_toolpath_inside(T), 4);
  const std::string label = layer("ENGRAVE_LABEL", 2);
  const std::string tabs = prof.tabs.enabled ? layer(fmt("TABS_H", prof.tabs.height_mm, 1), 8) : "";
  for (const SheetPart& sp : sheet.parts) {
    const Part& p = part_named(set, sp.part);
    const io::Region2 outline = transform(p.outline, sp);
    add(cut_out, outline.outer, -T);
    for (const auto& h : outline.holes) add(cut_in, h, -T, false);
    // Tool-centre paths: outside grows by r, each hole shrinks by r.
    for (const auto& o : poly::offset(io::Region2{outline.outer, {}}, r)) {
      const io::Polygon2 path = add(tp_out, o.outer, -T);
      ToolpathContour* c = contour(CutOperation::Outside, sp.part, path, T);
      if (prof.tabs.enabled) {
        const double L = perimeter(path);
        for (int k = 0; k < prof.tabs.count; ++k) {
          const double s = L * (k + 0.5) / prof.tabs.count;
          const auto [at, dir] = point_at(path, s);
          const Vec2 n(-dir.y(), dir.x());
          add(tabs, poly::oriented_rect(at, dir, 0.5 * prof.tabs.width_mm, n, r), -T + prof.tabs.height_mm);
          if (c)
            c->tabs.emplace_back(std::max(0.0, s - 0.5 * prof.tabs.width_mm),
                                 std::min(L, s + 0.5 * prof.tabs.width_mm));
        }
      }
    }
    for (const auto& h : outline.holes)
      for (const auto& o : poly::offset(io::Region2{poly::reversed(h), {}}, -r)) {
        contour(CutOperation::Inside, sp.part, add(tp_in, o.outer, -T, false), T);
      }
    // The mirrored layout puts the face the X pocket is milled from on top.
    for (const auto& pk : p.pockets) {
      const bool top = pk.from_positive_face != sp.mirrored;
      const std::string pl =
          layer(top ? layer_pocket(pk.depth_mm) : fmt("POCKET_BACK_D", pk.depth_mm, 2), top ? 3 : 84);
      const std::string tl =
          layer(top ? layer_toolpath_pocket(pk.depth_mm) : fmt("TOOLPATH_POCKET_BACK_D", pk.depth_mm, 2),
                top ? 30 : 94);
      add(pl, transform(pk.region, sp).outer, -pk.depth_mm);
      const io::Region2 clear = transform(pk.machining_region, sp);
      const double step = prof.tool.stepover_fraction * prof.tool.diameter_mm;
      for (int ring = 0; ring < 200; ++ring) {
        const auto rings = poly::offset(clear, -(r + ring * step));
        if (rings.empty()) break;
        for (const auto& o : rings)
          contour(top ? CutOperation::Pocket : CutOperation::PocketBack, sp.part,
                  add(tl, o.outer, -pk.depth_mm), pk.depth_mm);
      }
    }
    // The engraved ID where parts.cpp placed it (clear of edges, holes, pockets), moved with the part.
    if (p.label.placed()) {
      const PartLabel l = placed_label(p.label, sp.mirrored, 0, sp.offset);
      d.texts.push_back({label, l.insertion(), l.height_mm, l.text, l.angle_deg()});
    }
  }
}

}  // namespace

io::DxfDocument sheet_document(const PartSet& set, const ProcessProfile& prof, const CncSheet& sheet) {
  io::DxfDocument doc;
  build_sheet(set, prof, sheet, &doc, nullptr);
  return doc;
}

std::vector<ToolpathContour> sheet_toolpaths(const PartSet& set, const ProcessProfile& prof,
                                             const CncSheet& sheet) {
  std::vector<ToolpathContour> c;
  build_sheet(set, prof, sheet, nullptr, &c);
  return c;
}

ToolpathReport write_cnc_sheets(const PartSet& set, const ProcessProfile& prof, const std::string& dir) {
  CncOutputOptions out;
  out.dxf_dir = dir;
  return write_cnc_sheets(set, prof, out);
}

ToolpathReport write_cnc_sheets(const PartSet& set, const ProcessProfile& prof, const CncOutputOptions& out) {
  const char* flag = out.dxf_dir.empty() ? "--gcode" : "--dxf-dir";
  UMBRELLA_REQUIRE(prof.process == Process::Cnc, flag, ": DXF toolpaths and G-code need a cnc profile (",
                   prof.name, " is a ", to_string(prof.process), " profile)");
  UMBRELLA_REQUIRE(!out.dxf_dir.empty() || !out.gcode_dir.empty(),
                   "CNC output: give a DXF or a G-code folder");
  namespace fs = std::filesystem;
  for (const auto& [dir, what] : {std::pair{out.dxf_dir, "--dxf-dir"}, std::pair{out.gcode_dir, "--gcode"}}) {
    if (dir.empty()) continue;
    std::error_code ec;
    fs::create_directories(dir, ec);
    UMBRELLA_REQUIRE_AS(IoError, fs::is_directory(dir), what, ": cannot create folder ", dir);
  }
  const double gap = prof.tool.diameter_mm + prof.part_spacing_mm;  // between part outlines
  const double margin = gap;                                        // to the sheet edge
  ToolpathReport rep;
  // One group per material and thickness.
  std::map<std::pair<std::string, double>, std::vector<const Part*>> groups;
  for (const auto& p : set.parts)
    if (is_flat_part(p)) groups[{material_of(prof, p).name, p.thickness()}].push_back(&p);
  for (auto& [key, parts] : groups) {
    std::stable_sort(parts.begin(), parts.end(), [](const Part* a, const Part* b) {
      const auto ba = local_box(*a, false), bb = local_box(*b, false);
      return (ba.hi.y() - ba.lo.y()) > (bb.hi.y() - bb.lo.y());
    });
    std::vector<CncSheet> sheets;
    double x = margin, y = margin, row_h = 0;
    auto new_sheet = [&] {
      CncSheet s;
      s.material = key.first;
      s.thickness_mm = key.second;
      sheets.push_back(s);
      x = margin;
      y = margin;
      row_h = 0;
    };
    new_sheet();
    for (const Part* p : parts) {
      bool mirrored = false;
      if (!p->pockets.empty()) mirrored = !p->pockets.front().from_positive_face;
      const auto bb = local_box(*p, mirrored);
      const double w = bb.hi.x() - bb.lo.x(), h = bb.hi.y() - bb.lo.y();
      UMBRELLA_REQUIRE(w + 2 * margin <= prof.sheet_width_mm && h + 2 * margin <= prof.sheet_height_mm,
                       p->name, ": ", w, " x ", h, " mm does not fit on a ", prof.sheet_width_mm, " x ",
                       prof.sheet_height_mm, " mm sheet (sheet_width_mm / sheet_height_mm)");
      if (x + w + margin > prof.sheet_width_mm) {
        x = margin;
        y += row_h + gap;
        row_h = 0;
      }
      if (y + h + margin > prof.sheet_height_mm) new_sheet();
      SheetPart sp;
      sp.part = p->name;
      sp.mirrored = mirrored;
      sp.offset = Vec2(x - bb.lo.x(), y - bb.lo.y());
      sheets.back().parts.push_back(sp);
      sheets.back().part_area_mm2 += io::area(p->outline);
      x += w + gap;
      row_h = std::max(row_h, h);
    }
    for (std::size_t i = 0; i < sheets.size(); ++i) {
      char stem[128];
      std::snprintf(stem, sizeof stem, "%s-T%.1f-sheet%02zu", key.first.c_str(), key.second, i + 1);
      io::DxfDocument doc;
      std::vector<ToolpathContour> contours;
      build_sheet(set, prof, sheets[i], &doc, &contours);
      for (const auto& c : contours) rep.cut_length_mm += perimeter(io::Polygon2{c.path});
      if (!out.dxf_dir.empty()) {
        sheets[i].file = (fs::path(out.dxf_dir) / (std::string(stem) + ".dxf")).string();
        io::write_dxf(sheets[i].file, doc, out.dxf_version);
      }
      if (!out.gcode_dir.empty()) {
        sheets[i].gcode_file = (fs::path(out.gcode_dir) / (std::string(stem) + ".nc")).string();
        const GcodeReport g = write_gcode(sheets[i].gcode_file, contours, prof, sheets[i], out.gcode_dialect);
        rep.gcode_contours += g.contours;
        rep.gcode_passes += g.passes;
        rep.gcode_tab_lifts += g.tab_lifts;
        rep.gcode_skipped_back_pockets += g.skipped_back_pockets;
      }
      rep.sheet_area_mm2 += prof.sheet_width_mm * prof.sheet_height_mm;
      rep.sheets.push_back(sheets[i]);
    }
  }
  return rep;
}

}  // namespace umbrella::fab
