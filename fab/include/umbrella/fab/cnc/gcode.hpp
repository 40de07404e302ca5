#pragma once
// G-code for hobby CNC routers from a sheet's tool-centre contours (the TOOLPATH_* polylines of
// its DXF, already offset by the tool radius: grbl and LinuxCNC programs run without G41/G42).
//
// Program (millimetres, absolute; Z0 = top face of the stock, X0 Y0 = the DXF's sheet corner):
//   header comments (sheet, dialect, units mm, tool, feeds, depths), G21 G90 (LinuxCNC also
//   G17 G40 G49 G80 G64 P0.01), rapid to gcode.safe_z_mm, M3 S<tool.spindle_rpm>, G4 dwell;
//   per contour: rapid to its start at safe Z, plunge at tool.plunge_mm_min, equal passes of at
//   most tool.step_down_mm down to the final depth (through-cuts: thickness + gcode.breakthrough_mm;
//   pockets: their depth D), each pass once round the closed path at tool.feed_mm_min; on passes
//   below the tab top (Z = −(thickness − tabs.height_mm)) the tool lifts to the tab top over each
//   holding tab; retract to safe Z. Order: pockets, inside contours, outside contours (a part stays
//   held by the sheet until its outline is cut). M5, then M30 (grbl) / M2 (LinuxCNC).
// Pockets on the far face (POCKET_BACK, only with t_hinge_pockets) need the sheet turned over: they
// are listed in a comment and counted, not milled.
#include <string>
#include <vector>

#include "umbrella/fab/cnc/toolpaths.hpp"

namespace umbrella::fab {

const char* to_string(GcodeDialect d);  ///< "grbl", "linuxcnc"
/// "grbl" / "linuxcnc" (case-insensitive); InvalidInput naming --gcode-dialect otherwise.
GcodeDialect parse_gcode_dialect(const std::string& s);

struct GcodeReport {
  int contours = 0;              ///< contours milled
  int passes = 0;                ///< depth passes over all contours
  int tab_lifts = 0;             ///< Z lifts over holding tabs
  int skipped_back_pockets = 0;  ///< far-face pocket rings left out (second setup)
  double deepest_z_mm = 0;       ///< lowest Z commanded (−(thickness + breakthrough) with through-cuts)
};

/// The program text for one sheet (contours as sheet_toolpaths returns them).
std::string sheet_gcode(const std::vector<ToolpathContour>& contours, const ProcessProfile& profile,
                        const CncSheet& sheet, GcodeDialect dialect, GcodeReport* report = nullptr);
/// Writes sheet_gcode atomically. Throws IoError on write failure.
GcodeReport write_gcode(const std::string& path, const std::vector<ToolpathContour>& contours,
                        const ProcessProfile& profile, const CncSheet& sheet, GcodeDialect dialect);

}  // namespace umbrella::fab
