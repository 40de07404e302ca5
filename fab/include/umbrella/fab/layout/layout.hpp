#pragma once
// Stock-sheet layouts for CNC (issue #7): every flat part (arm pairs, plates) nested onto sheets
// with libnest2d, then re-checked by an independent validator.
//
// Geometry (all mm). A part's *footprint* is its tool-compensated outside outline: the outline
// offset outward by the tool radius (the TOOLPATH_OUTSIDE path of toolpaths.hpp). Layout rules:
//   * footprints of two parts on one sheet are at least `spacing` apart;
//   * every footprint keeps `margin` to the sheet edge;
//   * every flat part is placed exactly once; parts are grouped by material and thickness
//     (PP arms, PMMA plates) and each group gets its own sheets;
//   * where the profile has a grain constraint (ProcessProfile::grain, e.g. `"grain": {"arm":
//     "along_x"}`), only the allowed rotations that keep the part's reference axis parallel to the
//     sheet axis are tried (arm pairs along x: 90° and 270°, their beams run along local y), and
//     every placed part's axis is within 1e-6 rad of it.
// libnest2d's Clipper backend only places convex shapes reliably, so it is fed the convex hull of
// each footprint (integer nanometres); the validator then checks the real footprints. The
// placement objective keeps each sheet's pile a compact rectangle in one corner (libnest2d's
// default spreads it around the sheet centre); see use_compact_objective in layout_common.hpp.
// Placement of a part: sheet = R(rotation) · M · local + offset, where M negates local x when
// the part is mirrored (pocket milled from the other face put on top, as in toolpaths.cpp).
#include <string>
#include <vector>

#include "umbrella/fab/cnc/gcode.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::fab {

struct LayoutOptions {
  double sheet_width_mm = 1000;  ///< stock sheet size (x)
  double sheet_height_mm = 600;  ///< stock sheet size (y)
  double margin_mm = -1;         ///< footprint to sheet edge; < 0: tool diameter + profile spacing
  double spacing_mm = -1;        ///< between footprints; < 0: tool diameter + profile spacing
  std::vector<double> rotations_deg{0, 90, 180, 270};  ///< angles libnest2d may try
  unsigned seed = 0;      ///< 0: parts in area order; else ties shuffled by this seed
  double accuracy = 0.3;  ///< libnest2d NFP placer search quality in (0, 1]
  /// Throws InvalidInput naming the bad field (--sheet, --margin, --spacing, --rotations).
  void validate() const;
  /// Resolved margin/spacing for a profile (defaults derived from the tool diameter).
  double margin(const ProcessProfile& p) const;
  double spacing(const ProcessProfile& p) const;
};

struct PlacedPart {
  std::string part;
  int sheet = 0;                           ///< index into LayoutReport::sheets
  core::Vec2 offset = core::Vec2::Zero();  ///< translation, mm
  double rotation_deg = 0;
  bool mirrored = false;
  double area_mm2 = 0;  ///< outline area
};

struct LayoutSheet {
  std::string material;
  double thickness_mm = 0;
  std::vector<int> parts;  ///< indices into LayoutReport::placed
  double part_area_mm2 = 0;
  double utilisation = 0;  ///< part area / sheet area
  /// Bounding box of the placed footprints, mm, and part area / its area (how tight the pile is,
  /// meaningful when a design needs less than one sheet).
  double pile_width_mm = 0, pile_height_mm = 0, pile_utilisation = 0;
  std::string dxf, svg;  ///< files written (empty until write_layout)
  std::string gcode;     ///< G-code program (empty until write_layout_gcode)
};

struct LayoutReport {
  double sheet_width_mm = 0, sheet_height_mm = 0, margin_mm = 0, spacing_mm = 0, tool_radius_mm = 0;
  std::vector<PlacedPart> placed;
  std::vector<LayoutSheet> sheets;
  double utilisation = 0;   ///< total part area / (sheets × sheet area)
  double nest_seconds = 0;  ///< wall time of the arrangement (without the final validation), s
  GrainSpec grain;          ///< the profile's grain constraints the layout honours (validated)
};

/// Nests the flat parts (spacers excluded); every placed rotation is one of the allowed ones that
/// honours the part's grain. Throws InvalidInput for a non-CNC profile, a part whose footprint
/// cannot fit a sheet (naming the part) or a grain no allowed rotation honours (naming the profile
/// field), Error when the validator rejects the result.
LayoutReport nest_cnc_sheets(const PartSet& parts, const ProcessProfile& profile,
                             const LayoutOptions& options);

/// The simple baseline every nesting must beat (tests, `bench layout`): per material group (and
/// grain, as in nest_cnc_sheets), the axis-aligned boxes of the tool-compensated footprints at the
/// group's first allowed rotation (0° unless the grain forbids it), as milled, sorted tallest
/// first, filled into shelves: left to right with `spacing` between boxes, a new shelf above the
/// tallest box of the last one, a new sheet when a shelf would leave the sheet minus margin. The
/// result is a real layout (validated with validate_layout, timed in nest_seconds). Throws
/// InvalidInput naming a part whose box does not fit a sheet.
LayoutReport shelf_pack_baseline(const PartSet& parts, const ProcessProfile& profile,
                                 const LayoutOptions& options);

/// Independent check of a layout: footprints (inflated by half the spacing, minus a 1 µm
/// tolerance) do not intersect, lie inside the sheet minus margin, every flat part is placed
/// exactly once, every part the layout's grain constrains has its reference axis within 1e-6 rad
/// of the sheet axis. Throws umbrella::Error naming the parts of the first violation.
void validate_layout(const PartSet& parts, const LayoutReport& layout);

/// Footprint of a placed part in sheet coordinates (tool-compensated outer outline).
io::Polygon2 placed_footprint(const Part& part, const PlacedPart& placed, double tool_radius_mm);

/// DXF document of one sheet (layers of toolpaths.hpp), and the SVG preview text.
io::DxfDocument layout_sheet_document(const PartSet& parts, const ProcessProfile& profile,
                                      const LayoutReport& layout, int sheet);
/// The tool-centre contours of one sheet: exactly the TOOLPATH_* polylines of its DXF.
std::vector<ToolpathContour> layout_sheet_toolpaths(const PartSet& parts, const ProcessProfile& profile,
                                                    const LayoutReport& layout, int sheet);
/// The G-code program of one sheet, milled from layout_sheet_toolpaths (gcode.hpp).
std::string layout_sheet_gcode(const PartSet& parts, const ProcessProfile& profile,
                               const LayoutReport& layout, int sheet, GcodeDialect dialect,
                               GcodeReport* report = nullptr);
std::string layout_sheet_svg(const PartSet& parts, const LayoutReport& layout, int sheet);

/// Writes <material>-T<t>-sheetNN.dxf / .svg per sheet and layout.json into `dir` (atomically);
/// layout.json lists the G-code programs when write_layout_gcode ran before.
void write_layout(const PartSet& parts, const ProcessProfile& profile, LayoutReport& layout,
                  const std::string& dir);
/// Writes one G-code program per sheet, <material>-T<t>-sheetNN.nc (the DXF's stem), into `dir`
/// (created) and sets LayoutSheet::gcode. Call before write_layout so that layout.json names them.
/// Returns the totals over all sheets. Throws InvalidInput for a non-CNC profile, IoError when
/// `dir` cannot be created or a file cannot be written.
GcodeReport write_layout_gcode(const PartSet& parts, const ProcessProfile& profile, LayoutReport& layout,
                               const std::string& dir, GcodeDialect dialect = GcodeDialect::Grbl);

}  // namespace umbrella::fab
