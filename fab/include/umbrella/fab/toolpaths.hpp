#pragma once
// CNC sheets as DXF (R12 ASCII, mm): the flat parts of one material and thickness laid out on
// stock sheets, with part geometry and tool-compensated toolpaths (hobby controllers cannot
// compensate the tool radius themselves).
//
// Layer convention (one colour per layer; T = sheet thickness, D = pocket depth, H = tab height):
//   CUT_OUTSIDE_T3.0        red (1)      part outlines, closed, counter-clockwise, cut through
//   CUT_INSIDE_T3.0         blue (5)     holes/slots (with dogbones), closed, clockwise, cut through
//   POCKET_D2.60            green (3)    pocket areas milled D deep from the top face (z = −D)
//   POCKET_BACK_D2.60       (84)         pockets milled from the other face (part flipped)
//   ENGRAVE_LABEL           yellow (2)   part names (TEXT)
//   TOOLPATH_OUTSIDE_T3.0   magenta (6)  tool-centre path: outline offset outward by the tool radius
//   TOOLPATH_INSIDE_T3.0    cyan (4)     tool-centre path: holes offset inward by the tool radius
//   TOOLPATH_POCKET_D2.60   orange (30)  pocket clearing rings, first one at the tool radius
//   TABS_H1.0               grey (8)     holding tabs on the outside toolpath (H left standing)
//   SHEET                   (9)          the stock sheet outline
// Parts are placed row by row (shelf packing; nesting belongs to the nesting issue).
#include <string>
#include <vector>

#include "umbrella/fab/parts.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::fab {

struct SheetPart {
  std::string part;
  core::Vec2 offset = core::Vec2::Zero();  ///< translation of the part's local frame
  bool mirrored = false;                   ///< local x negated (pocket face up)
};

struct CncSheet {
  std::string file;      ///< DXF path
  std::string material;  ///< "PP", "PMMA"
  double thickness_mm = 0;
  std::vector<SheetPart> parts;
  double part_area_mm2 = 0;  ///< sum of part areas on this sheet
};

struct ToolpathReport {
  std::vector<CncSheet> sheets;
  double sheet_area_mm2 = 0;  ///< number of sheets × sheet area
  double cut_length_mm = 0;   ///< total tool-centre path length (all layers)
};

/// Layer names for a thickness / depth / tab height ("CUT_OUTSIDE_T3.0", "POCKET_D2.60", ...).
std::string layer_cut_outside(double t);
std::string layer_cut_inside(double t);
std::string layer_pocket(double d);
std::string layer_toolpath_outside(double t);
std::string layer_toolpath_inside(double t);
std::string layer_toolpath_pocket(double d);

/// Lays out the flat parts (arm pairs, plates; spacers are 3-D printed) and writes one DXF per
/// sheet into `dir` (created if needed): "<material>-T<t>-sheet<NN>.dxf". Throws InvalidInput when
/// the profile is not a CNC profile or a part does not fit on a sheet (naming the part).
ToolpathReport write_cnc_sheets(const PartSet& parts, const ProcessProfile& profile, const std::string& dir);

/// The DXF document of one sheet (exposed for tests).
io::DxfDocument sheet_document(const PartSet& parts, const ProcessProfile& profile, const CncSheet& sheet);

}  // namespace umbrella::fab
