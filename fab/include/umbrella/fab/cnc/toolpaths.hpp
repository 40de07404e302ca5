#pragma once
// CNC sheets as DXF (R12 ASCII, mm): the flat parts of one material and thickness laid out on
// stock sheets, with part geometry and tool-compensated toolpaths (hobby controllers cannot
// compensate the tool radius themselves).
//
// Layer convention (one colour per layer; T = sheet thickness, D = pocket depth, H = tab height;
// '_' stands for the decimal point, which the R12 name rule A–Z 0–9 _ - $ does not allow; R2000
// files use the same names):
//   CUT_OUTSIDE_T3_0        red (1)      part outlines, closed, counter-clockwise, cut through
//   CUT_INSIDE_T3_0         blue (5)     holes/slots (with dogbones), closed, clockwise, cut through
//   POCKET_D2_60            green (3)    pocket areas milled D deep from the top face (z = −D)
//   POCKET_BACK_D2_60       (84)         pockets milled from the other face (part flipped)
//   ENGRAVE_LABEL           yellow (2)   part IDs (TEXT, left-aligned, rotated with the part, inside
//                                        it and a tool radius clear of edges, holes, pockets, tabs;
//                                        part_label.hpp)
//   TOOLPATH_OUTSIDE_T3_0   magenta (6)  tool-centre path: outline offset outward by the tool radius
//   TOOLPATH_INSIDE_T3_0    cyan (4)     tool-centre path: holes offset inward by the tool radius
//   TOOLPATH_POCKET_D2_60   orange (30)  pocket clearing rings, first one at the tool radius
//   TOOLPATH_POCKET_BACK_D2_60 (94)      pocket rings on the other face
//   TABS_H1_0               grey (8)     holding tabs on the outside toolpath (H left standing)
//   SHEET                   (9)          the stock sheet outline
// Every polyline: no two consecutive points within 1e-4 mm, outside contours counter-clockwise,
// holes clockwise.
// Parts are placed row by row (shelf packing; nesting belongs to the nesting issue).
// Version: R12 ASCII by default, R2000 (LWPOLYLINE, handles) with CncOutputOptions::dxf_version;
// the same layers, colours and geometry either way. G-code (gcode.hpp) is generated from the same
// tool-centre contours the TOOLPATH_* layers hold (sheet_toolpaths).
#include <string>
#include <vector>

#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::fab {

struct SheetPart {
  std::string part;
  core::Vec2 offset = core::Vec2::Zero();  ///< translation of the part's local frame
  bool mirrored = false;                   ///< local x negated (pocket face up)
};

struct CncSheet {
  std::string file;        ///< DXF path ("" when no DXF was asked for)
  std::string gcode_file;  ///< G-code path ("" when none was asked for)
  std::string material;    ///< "PP", "PMMA"
  double thickness_mm = 0;
  std::vector<SheetPart> parts;
  double part_area_mm2 = 0;  ///< sum of part areas on this sheet
};

struct ToolpathReport {
  std::vector<CncSheet> sheets;
  double sheet_area_mm2 = 0;  ///< number of sheets × sheet area
  double cut_length_mm = 0;   ///< total tool-centre path length (all layers)
  // G-code totals over all sheets (zero without --gcode).
  int gcode_contours = 0;              ///< contours milled
  int gcode_passes = 0;                ///< depth passes over all contours
  int gcode_tab_lifts = 0;             ///< Z lifts over holding tabs
  int gcode_skipped_back_pockets = 0;  ///< POCKET_BACK contours: need a second setup, not in the program
};

/// What a tool-centre contour does; G-code mills them in this order (pockets and holes while the
/// part is still held by the sheet, outlines last).
enum class CutOperation {
  Pocket,      ///< pocket clearing ring, from the top face
  PocketBack,  ///< pocket ring on the other face (part flipped: a second setup)
  Inside,      ///< hole / slot, through
  Outside,     ///< part outline, through, with holding tabs
};
const char* to_string(CutOperation op);

/// One closed tool-centre contour of a sheet: exactly the polyline of its TOOLPATH_* DXF layer.
struct ToolpathContour {
  CutOperation operation = CutOperation::Outside;
  std::string part;
  std::vector<core::Vec2> path;  ///< closed (last point ≠ first), sheet coordinates, mm
  double depth_mm = 0;           ///< final depth below the top face: sheet thickness, or pocket depth D
  /// Arc-length intervals [s0, s1] along `path` (from path[0]) where a holding tab stays: the
  /// TABS_H<h> rectangles of the DXF, tabs.width_mm long, centred at (k + ½)·L / tabs.count.
  std::vector<std::pair<double, double>> tabs;
};

enum class GcodeDialect {
  Grbl,      ///< G21 G90, M30
  LinuxCnc,  ///< G21 G90 G17 G40 G49 G80 G64 P0.01, M2
};

struct CncOutputOptions {
  std::string dxf_dir;  ///< one DXF per sheet ("" = none)
  io::DxfVersion dxf_version = io::DxfVersion::R12;
  std::string gcode_dir;  ///< one .nc per sheet, same stem as the DXF ("" = none)
  GcodeDialect gcode_dialect = GcodeDialect::Grbl;
};

/// Layer names for a thickness / depth / tab height ("CUT_OUTSIDE_T3_0", "POCKET_D2_60", ...).
std::string layer_cut_outside(double t);
std::string layer_cut_inside(double t);
std::string layer_pocket(double d);
std::string layer_toolpath_outside(double t);
std::string layer_toolpath_inside(double t);
std::string layer_toolpath_pocket(double d);

/// Lays out the flat parts (arm pairs, plates; spacers are 3-D printed) and writes one DXF per
/// sheet into `dxf_dir` and/or one G-code program per sheet into `gcode_dir` (created if needed):
/// "<material>-T<t>-sheet<NN>.dxf" / ".nc". Throws InvalidInput when the profile is not a CNC
/// profile, nothing is asked for or a part does not fit on a sheet (naming the part).
ToolpathReport write_cnc_sheets(const PartSet& parts, const ProcessProfile& profile,
                                const CncOutputOptions& out);
/// R12 DXF into `dir` only.
ToolpathReport write_cnc_sheets(const PartSet& parts, const ProcessProfile& profile, const std::string& dir);

/// The DXF document of one sheet (exposed for tests).
io::DxfDocument sheet_document(const PartSet& parts, const ProcessProfile& profile, const CncSheet& sheet);
/// The tool-centre contours of one sheet, in DXF order (computed by the same code as the
/// document's TOOLPATH_* and TABS_* layers).
std::vector<ToolpathContour> sheet_toolpaths(const PartSet& parts, const ProcessProfile& profile,
                                             const CncSheet& sheet);

}  // namespace umbrella::fab
