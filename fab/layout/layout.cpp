// CNC stock-sheet nesting with libnest2d (issue #7). See layout.hpp for the layout rules.
#include "umbrella/fab/layout/layout.hpp"

#include "umbrella/fab/cnc/toolpaths.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <tuple>

#include "../parts/polygon_ops.hpp"
#include "layout_common.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::fab {

using core::Vec2;

using layout_detail::fmt_num;
using layout_detail::inflated_hull;
using layout_detail::kNm;
using layout_detail::kPi;
using layout_detail::to_item;
using layout_detail::xml_escape;

namespace {
constexpr double kTolMm = 1e-3;  // validator tolerance: 1 µm

bool is_flat(const Part& p) {
  return p.kind != PartKind::Spacer;
}
// Same convention as toolpaths.cpp: the face a pocket is milled from goes on top.
bool mirrored_for_milling(const Part& p) {
  return !p.pockets.empty() && !p.pockets.front().from_positive_face;
}

Vec2 apply(const Vec2& q, bool mirrored, double rot_deg, const Vec2& offset) {
  const double a = rot_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  const Vec2 m(mirrored ? -q.x() : q.x(), q.y());
  return Vec2(c * m.x() - s * m.y(), s * m.x() + c * m.y()) + offset;
}
io::Polygon2 apply(const io::Polygon2& p, bool mirrored, double rot_deg, const Vec2& offset) {
  io::Polygon2 out;
  out.points.reserve(p.points.size());
  for (const auto& q : p.points) out.points.push_back(apply(q, mirrored, rot_deg, offset));
  // Mirroring flips orientation; restore it so outers stay CCW and holes CW.
  if (mirrored) out = poly::reversed(out);
  return out;
}
io::Region2 apply(const io::Region2& r, bool mirrored, double rot_deg, const Vec2& offset) {
  io::Region2 out{apply(r.outer, mirrored, rot_deg, offset), {}};
  for (const auto& h : r.holes) out.holes.push_back(apply(h, mirrored, rot_deg, offset));
  return out;
}

// Tool-compensated outer outline in local coordinates (the outside toolpath).
io::Polygon2 local_footprint(const Part& p, double tool_radius) {
  const auto grown = poly::offset(io::Region2{p.outline.outer, {}}, tool_radius);
  UMBRELLA_REQUIRE_AS(GeometryError, grown.size() == 1, p.name,
                      ": tool-compensated outline is not one contour");
  return grown.front().outer;
}

struct Group {
  std::string material;
  double thickness = 0;
  std::vector<double> rotations;  // the allowed rotations that honour the parts' grain
  std::vector<const Part*> parts;
};

// Grain constraints (process_profile.hpp): the reference axis of a part in local coordinates
// (arm pairs: the beams, local y; plates: local x), the profile key that constrains it, and the
// angle in [0, π/2] between the placed axis and the required sheet axis.
Vec2 grain_axis(const Part& p) {
  return p.kind == PartKind::ArmPair ? Vec2(0, 1) : Vec2(1, 0);
}
GrainDirection grain_of(const GrainSpec& g, const Part& p) {
  if (p.material == MaterialRole::Arm) return g.arm;
  if (p.material == MaterialRole::Plate) return g.plate;
  return GrainDirection::Any;
}
const char* grain_key(const Part& p) {
  return p.material == MaterialRole::Arm ? "grain.arm" : "grain.plate";
}
const char* grain_what(const Part& p) {
  return p.kind == PartKind::ArmPair ? "the arm pairs' beams" : "the plates' x axis";
}
double grain_deviation(const Part& p, bool mirrored, double rot_deg, GrainDirection g) {
  if (g == GrainDirection::Any) return 0;
  const Vec2 a = apply(grain_axis(p), mirrored, rot_deg, Vec2::Zero());
  const Vec2 t = g == GrainDirection::AlongX ? Vec2(1, 0) : Vec2(0, 1);
  return std::atan2(std::abs(a.x() * t.y() - a.y() * t.x()), std::abs(a.dot(t)));
}
// A rotation honours a grain constraint when it puts the axis within this angle of the sheet
// axis (exact multiples of 90° give round-off only); the validator accepts 1e-6 rad.
constexpr double kGrainSelectRad = 1e-9;
constexpr double kGrainCheckRad = 1e-6;

std::string join_angles(const std::vector<double>& r) {
  std::ostringstream o;
  for (std::size_t i = 0; i < r.size(); ++i) o << (i ? "," : "") << r[i];
  return o.str();
}

// Flat parts grouped by material and thickness (each group gets its own sheets) and, within
// that, by the rotations their grain allows (a profile giving arms and plates one material but
// different grain splits them). Throws InvalidInput naming the grain field when no allowed
// rotation honours it.
std::vector<Group> sheet_groups(const PartSet& set, const ProcessProfile& prof, const LayoutOptions& opt) {
  std::map<std::tuple<std::string, double, std::vector<double>>, Group> groups;
  for (const auto& p : set.parts) {
    if (!is_flat(p)) continue;
    const GrainDirection g = grain_of(prof.grain, p);
    std::vector<double> rots;
    for (double r : opt.rotations_deg)
      if (grain_deviation(p, mirrored_for_milling(p), r, g) <= kGrainSelectRad) rots.push_back(r);
    if (rots.empty()) {
      std::vector<double> would;
      for (double r : {0.0, 90.0, 180.0, 270.0})
        if (grain_deviation(p, mirrored_for_milling(p), r, g) <= kGrainSelectRad) would.push_back(r);
      throw InvalidInput(str_cat(prof.source.empty() ? prof.name : prof.source, ": ", grain_key(p), ": \"",
                                 to_string(g), "\" keeps ", grain_what(p), " parallel to the sheet's ",
                                 g == GrainDirection::AlongX ? "x" : "y",
                                 " axis, which none of the allowed rotations does (--rotations ",
                                 join_angles(opt.rotations_deg), "; ", join_angles(would), " would)"));
    }
    Group& gr = groups[{material_of(prof, p).name, p.thickness(), rots}];
    gr.material = material_of(prof, p).name;
    gr.thickness = p.thickness();
    gr.rotations = rots;
    gr.parts.push_back(&p);
  }
  std::vector<Group> out;
  for (auto& [key, g] : groups) out.push_back(std::move(g));
  return out;
}

LayoutReport empty_report(const ProcessProfile& prof, const LayoutOptions& opt) {
  LayoutReport rep;
  rep.sheet_width_mm = opt.sheet_width_mm;
  rep.sheet_height_mm = opt.sheet_height_mm;
  rep.margin_mm = opt.margin(prof);
  rep.spacing_mm = opt.spacing(prof);
  rep.tool_radius_mm = 0.5 * prof.tool.diameter_mm;
  rep.grain = prof.grain;
  return rep;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options

void LayoutOptions::validate() const {
  UMBRELLA_REQUIRE(std::isfinite(sheet_width_mm) && std::isfinite(sheet_height_mm) && sheet_width_mm > 0 &&
                       sheet_height_mm > 0,
                   "--sheet: sheet size must be positive, got ", sheet_width_mm, " x ", sheet_height_mm,
                   " mm");
  UMBRELLA_REQUIRE(std::isfinite(margin_mm), "--margin: not a number");
  UMBRELLA_REQUIRE(std::isfinite(spacing_mm), "--spacing: not a number");
  UMBRELLA_REQUIRE(2 * std::max(margin_mm, 0.0) < std::min(sheet_width_mm, sheet_height_mm),
                   "--margin: ", margin_mm, " mm leaves no room on a ", sheet_width_mm, " x ",
                   sheet_height_mm, " mm sheet");
  UMBRELLA_REQUIRE(!rotations_deg.empty(), "--rotations: at least one angle is needed");
  for (double r : rotations_deg) UMBRELLA_REQUIRE(std::isfinite(r), "--rotations: angle is not a number");
  UMBRELLA_REQUIRE(accuracy > 0 && accuracy <= 1, "accuracy: must lie in (0, 1], got ", accuracy);
}
double LayoutOptions::margin(const ProcessProfile& p) const {
  return margin_mm >= 0 ? margin_mm : p.tool.diameter_mm + p.part_spacing_mm;
}
double LayoutOptions::spacing(const ProcessProfile& p) const {
  // Default: the kerfs of two neighbours (each a tool radius beyond its toolpath) leave
  // part_spacing_mm of sheet material between them.
  return spacing_mm >= 0 ? spacing_mm : p.tool.diameter_mm + p.part_spacing_mm;
}

io::Polygon2 placed_footprint(const Part& part, const PlacedPart& pp, double tool_radius_mm) {
  return apply(local_footprint(part, tool_radius_mm), pp.mirrored, pp.rotation_deg, pp.offset);
}

// ---------------------------------------------------------------------------------------------
// Nesting

namespace {
// Nests one material group; appends to rep.placed / rep.sheets.
void nest_group(const Group& g, const LayoutOptions& opt, LayoutReport& rep) {
  const double half = 0.5 * rep.spacing_mm + kTolMm;  // each item grows by half the spacing
  // The bin is the sheet minus margin, grown back by the items' inflation (they may reach it).
  const double inset = rep.margin_mm - half + kTolMm;
  const double bw = rep.sheet_width_mm - 2 * inset, bh = rep.sheet_height_mm - 2 * inset;
  std::vector<libnest2d::Item> items;
  std::vector<int> order(g.parts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  if (opt.seed != 0) std::shuffle(order.begin(), order.end(), std::mt19937(opt.seed));
  std::vector<const Part*> parts;
  for (int i : order) parts.push_back(g.parts[i]);
  // libnest2d leaves the first item of every bin at the rotation it was given (its NFP placer
  // tries the configured rotations only against items already in the bin), so the items are fed
  // turned by the first allowed rotation and the placer tries the others relative to it: every
  // placed rotation is then one of g.rotations (which a grain constraint relies on).
  const double r0 = g.rotations.front();
  for (const Part* p : parts) {
    const io::Polygon2 outline = apply(p->outline.outer, mirrored_for_milling(*p), r0, Vec2::Zero());
    const io::Polygon2 hull = inflated_hull(outline.points, rep.tool_radius_mm + half);
    const std::vector<io::Region2> grown{io::Region2{hull, {}}};
    // Fit check before nesting, so the error names the part (libnest2d silently drops it).
    bool fits = false;
    for (double r : g.rotations) {
      core::BoundingBox b;
      for (const auto& q : grown.front().outer.points) {
        const Vec2 t = apply(q, false, r - r0, Vec2::Zero());
        b.extend({t.x(), t.y(), 0});
      }
      fits = fits || (b.hi.x() - b.lo.x() < bw && b.hi.y() - b.lo.y() < bh);
    }
    UMBRELLA_REQUIRE(fits, p->name, ": footprint does not fit on a ", rep.sheet_width_mm, " x ",
                     rep.sheet_height_mm, " mm sheet with ", rep.margin_mm,
                     " mm margin at any allowed rotation (--sheet, --margin, --rotations",
                     g.rotations.size() < opt.rotations_deg.size() ? ", the profile's grain" : "", ")");
    items.push_back(to_item(grown.front().outer));
  }
  libnest2d::NestConfig<libnest2d::NfpPlacer, libnest2d::FirstFitSelection> cfg;
  cfg.placer_config.rotations.clear();
  for (double r : g.rotations) cfg.placer_config.rotations.emplace_back((r - r0) * kPi / 180.0);
  cfg.placer_config.alignment = libnest2d::NfpPlacer::Config::Alignment::BOTTOM_LEFT;
  cfg.placer_config.starting_point = libnest2d::NfpPlacer::Config::Alignment::BOTTOM_LEFT;
  cfg.placer_config.accuracy = static_cast<float>(opt.accuracy);
  cfg.placer_config.parallel = false;  // deterministic and polite on shared cores
  const auto lo = static_cast<ClipperLib::cInt>(std::llround(inset * kNm));
  const libnest2d::Box bin({lo, lo}, {static_cast<ClipperLib::cInt>(std::llround((inset + bw) * kNm)),
                                      static_cast<ClipperLib::cInt>(std::llround((inset + bh) * kNm))});
  layout_detail::use_compact_objective(cfg, bin);
  const std::size_t nbins = libnest2d::nest(items, bin, 0, cfg);
  const int first_sheet = static_cast<int>(rep.sheets.size());
  for (std::size_t b = 0; b < nbins; ++b) {
    LayoutSheet s;
    s.material = g.material;
    s.thickness_mm = g.thickness;
    rep.sheets.push_back(s);
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    const int bin_id = items[i].binId();
    UMBRELLA_REQUIRE_AS(Error, bin_id >= 0 && bin_id < static_cast<int>(nbins), parts[i]->name,
                        ": libnest2d left the part unplaced");
    PlacedPart pp;
    pp.part = parts[i]->name;
    pp.sheet = first_sheet + bin_id;
    pp.mirrored = mirrored_for_milling(*parts[i]);
    pp.rotation_deg = r0 + static_cast<double>(items[i].rotation()) * 180.0 / kPi;
    const auto t = items[i].translation();
    pp.offset = Vec2(static_cast<double>(t.X) / kNm, static_cast<double>(t.Y) / kNm);
    pp.area_mm2 = io::area(parts[i]->outline);
    rep.sheets[pp.sheet].parts.push_back(static_cast<int>(rep.placed.size()));
    rep.sheets[pp.sheet].part_area_mm2 += pp.area_mm2;
    rep.placed.push_back(pp);
  }
}

// Per-sheet statistics and the overall utilisation (shared by the nesting and the baseline).
void finish_sheets(const PartSet& set, LayoutReport& rep) {
  double area = 0;
  const double sheet_area = rep.sheet_width_mm * rep.sheet_height_mm;
  for (auto& s : rep.sheets) {
    core::BoundingBox pile;
    for (int i : s.parts)
      for (const auto& q :
           placed_footprint(*set.find(rep.placed[i].part), rep.placed[i], rep.tool_radius_mm).points)
        pile.extend({q.x(), q.y(), 0});
    s.pile_width_mm = pile.hi.x() - pile.lo.x();
    s.pile_height_mm = pile.hi.y() - pile.lo.y();
    s.pile_utilisation = s.part_area_mm2 / (s.pile_width_mm * s.pile_height_mm);
    s.utilisation = s.part_area_mm2 / sheet_area;
    area += s.part_area_mm2;
  }
  rep.utilisation = rep.sheets.empty() ? 0 : area / (sheet_area * static_cast<double>(rep.sheets.size()));
}
// The checks every sheet layout starts with (a CNC profile, valid options) and its empty report.
LayoutReport start_sheet_layout(const ProcessProfile& prof, const LayoutOptions& opt) {
  UMBRELLA_REQUIRE(prof.process == Process::Cnc, "--process: sheet layouts need a cnc profile (", prof.name,
                   " is a ", to_string(prof.process), " profile)");
  opt.validate();
  return empty_report(prof, opt);
}
}  // namespace

LayoutReport nest_cnc_sheets(const PartSet& set, const ProcessProfile& prof, const LayoutOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  LayoutReport rep = start_sheet_layout(prof, opt);
  for (const Group& g : sheet_groups(set, prof, opt)) nest_group(g, opt, rep);
  finish_sheets(set, rep);
  rep.nest_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validate_layout(set, rep);
  spdlog::info("layout: {} parts on {} sheets, utilisation {:.1f} %, {:.2f} s", rep.placed.size(),
               rep.sheets.size(), 100 * rep.utilisation, rep.nest_seconds);
  return rep;
}

LayoutReport shelf_pack_baseline(const PartSet& set, const ProcessProfile& prof, const LayoutOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  LayoutReport rep = start_sheet_layout(prof, opt);
  const double m = rep.margin_mm, s = rep.spacing_mm, W = rep.sheet_width_mm, H = rep.sheet_height_mm;
  for (const Group& g : sheet_groups(set, prof, opt)) {
    struct Box {
      const Part* part;
      Vec2 lo;
      double w, h;
    };
    // The group's first allowed rotation (0° unless the grain forbids it), as milled.
    const double rot = g.rotations.front();
    std::vector<Box> boxes;
    for (const Part* p : g.parts) {
      core::BoundingBox b;
      for (const auto& q :
           apply(local_footprint(*p, rep.tool_radius_mm), mirrored_for_milling(*p), rot, Vec2::Zero()).points)
        b.extend({q.x(), q.y(), 0});
      const Box box{p, Vec2(b.lo.x(), b.lo.y()), b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y()};
      UMBRELLA_REQUIRE(box.w <= W - 2 * m && box.h <= H - 2 * m, p->name, ": footprint (", box.w, " x ",
                       box.h, " mm at ", rot, "°) does not fit on a ", W, " x ", H, " mm sheet with ", m,
                       " mm margin (shelf baseline)");
      boxes.push_back(box);
    }
    std::stable_sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.h > b.h; });
    double x = m, y = m, row = 0;
    auto open_sheet = [&] {
      LayoutSheet sh;
      sh.material = g.material;
      sh.thickness_mm = g.thickness;
      rep.sheets.push_back(sh);
      x = m;
      y = m;
      row = 0;
    };
    open_sheet();
    for (const Box& b : boxes) {
      if (x + b.w > W - m) {  // next shelf
        x = m;
        y += row + s;
        row = 0;
      }
      if (y + b.h > H - m) open_sheet();
      PlacedPart pp;
      pp.part = b.part->name;
      pp.sheet = static_cast<int>(rep.sheets.size()) - 1;
      pp.offset = Vec2(x, y) - b.lo;
      pp.rotation_deg = rot;
      pp.mirrored = mirrored_for_milling(*b.part);
      pp.area_mm2 = io::area(b.part->outline);
      rep.sheets.back().parts.push_back(static_cast<int>(rep.placed.size()));
      rep.sheets.back().part_area_mm2 += pp.area_mm2;
      rep.placed.push_back(pp);
      x += b.w + s;
      row = std::max(row, b.h);
    }
  }
  finish_sheets(set, rep);
  rep.nest_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  validate_layout(set, rep);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// Validator (independent of libnest2d: real footprints, Clipper Booleans)

void validate_layout(const PartSet& set, const LayoutReport& L) {
  std::map<std::string, int> count;
  for (const auto& pp : L.placed) ++count[pp.part];
  for (const auto& p : set.parts) {
    if (!is_flat(p)) continue;
    const int c = count.count(p.name) ? count[p.name] : 0;
    UMBRELLA_REQUIRE_AS(Error, c == 1, "layout: ", p.name, " is placed ", c, " times (expected once)");
    count.erase(p.name);
  }
  UMBRELLA_REQUIRE_AS(Error, count.empty(), "layout: unknown part ",
                      count.empty() ? std::string() : count.begin()->first, " placed");
  // Grain: each constrained part's reference axis parallel to its sheet axis.
  for (const auto& pp : L.placed) {
    const Part& p = *set.find(pp.part);
    const GrainDirection g = grain_of(L.grain, p);
    const double dev = grain_deviation(p, pp.mirrored, pp.rotation_deg, g);
    UMBRELLA_REQUIRE_AS(Error, dev <= kGrainCheckRad, "layout: ", pp.part, " breaks ", grain_key(p), " = \"",
                        to_string(g), "\": ", grain_what(p), " run ", dev * 180 / kPi, "° off the sheet's ",
                        g == GrainDirection::AlongX ? "x" : "y", " axis (rotation ", pp.rotation_deg,
                        "°, sheet ", pp.sheet + 1, ")");
  }
  const double half = 0.5 * L.spacing_mm - kTolMm;
  struct Fp {
    io::Region2 grown;
    core::BoundingBox box;
  };
  std::vector<Fp> fps;
  const double x0 = L.margin_mm - kTolMm, y0 = x0;
  const double x1 = L.sheet_width_mm - L.margin_mm + kTolMm, y1 = L.sheet_height_mm - L.margin_mm + kTolMm;
  for (const auto& pp : L.placed) {
    UMBRELLA_REQUIRE_AS(Error, pp.sheet >= 0 && pp.sheet < static_cast<int>(L.sheets.size()),
                        "layout: ", pp.part, " is on sheet ", pp.sheet, " which does not exist");
    const io::Polygon2 fp = placed_footprint(*set.find(pp.part), pp, L.tool_radius_mm);
    for (const auto& q : fp.points)
      UMBRELLA_REQUIRE_AS(Error, q.x() >= x0 && q.x() <= x1 && q.y() >= y0 && q.y() <= y1,
                          "layout: ", pp.part, " leaves the sheet minus margin at (", q.x(), ", ", q.y(),
                          ") mm on sheet ", pp.sheet + 1);
    Fp f;
    const auto g = half > 0 ? poly::offset(io::Region2{fp, {}}, half) : std::vector<io::Region2>{{fp, {}}};
    f.grown = g.front();
    for (const auto& q : f.grown.outer.points) f.box.extend({q.x(), q.y(), 0});
    fps.push_back(f);
  }
  for (std::size_t i = 0; i < fps.size(); ++i)
    for (std::size_t j = i + 1; j < fps.size(); ++j) {
      if (L.placed[i].sheet != L.placed[j].sheet) continue;
      const auto &a = fps[i].box, &b = fps[j].box;
      if (a.hi.x() < b.lo.x() || b.hi.x() < a.lo.x() || a.hi.y() < b.lo.y() || b.hi.y() < a.lo.y()) continue;
      const double ov = poly::intersection_area(fps[i].grown, fps[j].grown);
      UMBRELLA_REQUIRE_AS(Error, ov <= 1e-6, "layout: ", L.placed[i].part, " and ", L.placed[j].part,
                          " are closer than the spacing ", L.spacing_mm, " mm on sheet ",
                          L.placed[i].sheet + 1, " (overlap of the half-spacing zones ", ov, " mm²)");
    }
}

// ---------------------------------------------------------------------------------------------
// Outputs

namespace {

// One nested sheet as the project's sheet writer sees it: every part pre-transformed (mirror +
// rotation, its label too) and only translated by the writer, so that the layers, toolpath
// offsets, tabs, pocket rings and labels of export's sheets and of layout's come from one place.
struct LocalSheet {
  PartSet parts;
  CncSheet sheet;
  ProcessProfile profile;  ///< with the layout's sheet size
};

LocalSheet local_sheet(const PartSet& set, const ProcessProfile& prof, const LayoutReport& L, int sheet) {
  LocalSheet out;
  PartSet& local = out.parts;
  local.design_name = set.design_name;
  local.process = set.process;
  CncSheet& cs = out.sheet;
  cs.material = L.sheets[sheet].material;
  cs.thickness_mm = L.sheets[sheet].thickness_mm;
  cs.gcode_file = L.sheets[sheet].gcode;
  cs.file = L.sheets[sheet].dxf;
  for (int idx : L.sheets[sheet].parts) {
    const PlacedPart& pp = L.placed[idx];
    Part p = *set.find(pp.part);
    p.outline = apply(p.outline, pp.mirrored, pp.rotation_deg, Vec2::Zero());
    for (auto& pk : p.pockets) {
      pk.region = apply(pk.region, pp.mirrored, pp.rotation_deg, Vec2::Zero());
      pk.machining_region = apply(pk.machining_region, pp.mirrored, pp.rotation_deg, Vec2::Zero());
      pk.from_positive_face = pk.from_positive_face != pp.mirrored;
    }
    p.label = placed_label(p.label, pp.mirrored, pp.rotation_deg, Vec2::Zero());
    local.parts.push_back(p);
    SheetPart sp;
    sp.part = pp.part;
    sp.offset = pp.offset;
    cs.parts.push_back(sp);
  }
  out.profile = prof;
  out.profile.sheet_width_mm = L.sheet_width_mm;
  out.profile.sheet_height_mm = L.sheet_height_mm;
  return out;
}

}  // namespace

io::DxfDocument layout_sheet_document(const PartSet& set, const ProcessProfile& prof, const LayoutReport& L,
                                      int sheet) {
  const LocalSheet s = local_sheet(set, prof, L, sheet);
  return sheet_document(s.parts, s.profile, s.sheet);
}

std::vector<ToolpathContour> layout_sheet_toolpaths(const PartSet& set, const ProcessProfile& prof,
                                                    const LayoutReport& L, int sheet) {
  const LocalSheet s = local_sheet(set, prof, L, sheet);
  return sheet_toolpaths(s.parts, s.profile, s.sheet);
}

std::string layout_sheet_gcode(const PartSet& set, const ProcessProfile& prof, const LayoutReport& L,
                               int sheet, GcodeDialect dialect, GcodeReport* report) {
  const LocalSheet s = local_sheet(set, prof, L, sheet);
  return sheet_gcode(sheet_toolpaths(s.parts, s.profile, s.sheet), s.profile, s.sheet, dialect, report);
}

std::string layout_sheet_svg(const PartSet& set, const LayoutReport& L, int sheet) {
  const double W = L.sheet_width_mm, H = L.sheet_height_mm;
  std::ostringstream o;
  auto pts = [&](const io::Polygon2& p) {
    std::string s;
    for (const auto& q : p.points) s += fmt_num(q.x(), 3) + "," + fmt_num(H - q.y(), 3) + " ";
    return s;
  };
  const LayoutSheet& S = L.sheets[sheet];
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- umbrella-fab layout preview; units: mm (1 user unit = 1 mm), y axis up in the DXF -->\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt_num(W, 3) << "mm\" height=\""
    << fmt_num(H, 3) << "mm\" viewBox=\"0 0 " << fmt_num(W, 3) << " " << fmt_num(H, 3) << "\">\n"
    << "<title>" << xml_escape(S.material) << " " << fmt_num(S.thickness_mm, 1) << " mm, sheet " << sheet + 1
    << ", utilisation " << fmt_num(100 * S.utilisation, 1) << " % (mm)</title>\n"
    << "<rect id=\"sheet\" x=\"0\" y=\"0\" width=\"" << fmt_num(W, 3) << "\" height=\"" << fmt_num(H, 3)
    << "\" fill=\"#f4f0e8\" stroke=\"black\" stroke-width=\"0.5\"/>\n"
    << "<rect id=\"margin\" x=\"" << fmt_num(L.margin_mm, 3) << "\" y=\"" << fmt_num(L.margin_mm, 3)
    << "\" width=\"" << fmt_num(W - 2 * L.margin_mm, 3) << "\" height=\"" << fmt_num(H - 2 * L.margin_mm, 3)
    << "\" fill=\"none\" stroke=\"#999\" stroke-width=\"0.3\" stroke-dasharray=\"4,2\"/>\n";
  for (int idx : S.parts) {
    const PlacedPart& pp = L.placed[idx];
    const Part& p = *set.find(pp.part);
    const io::Region2 r = apply(p.outline, pp.mirrored, pp.rotation_deg, pp.offset);
    std::string d = "M " + pts(r.outer) + "Z";
    for (const auto& h : r.holes) d += " M " + pts(h) + "Z";
    o << "<g id=\"" << xml_escape(pp.part) << "\">\n<path d=\"" << d
      << "\" fill=\"#8fb3d9\" fill-rule=\"evenodd\" stroke=\"#c00\" stroke-width=\"0.2\"/>\n"
      << "<polygon points=\"" << pts(placed_footprint(p, pp, L.tool_radius_mm))
      << "\" fill=\"none\" stroke=\"#c0c\" stroke-width=\"0.1\"/>\n";
    // The part ID as engraved (the DXF's ENGRAVE_LABEL text: same text, insertion point and
    // rotation; the font size gives a cap height of about the text height).
    if (p.label.placed()) {
      const PartLabel l = placed_label(p.label, pp.mirrored, pp.rotation_deg, pp.offset);
      const Vec2 at = l.insertion();
      const std::string x = fmt_num(at.x(), 3), y = fmt_num(H - at.y(), 3);
      o << "<text x=\"" << x << "\" y=\"" << y << "\" font-size=\"" << fmt_num(1.4 * l.height_mm, 3)
        << "\" font-family=\"sans-serif\" transform=\"rotate(" << fmt_num(-l.angle_deg(), 3) << " " << x
        << " " << y << ")\">" << xml_escape(l.text) << "</text>\n";
    }
    o << "</g>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace umbrella::fab
