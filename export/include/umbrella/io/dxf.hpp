#pragma once
// A small DXF ASCII writer and a reader for what it writes. We write our own rather than use
// dxflib: a ~300-line writer gives full control over group codes, closed flags, layer colours,
// handles and number formatting. Two versions:
//   R12 (AC1009, the default): HEADER/TABLES(LTYPE, LAYER)/ENTITIES with POLYLINE/VERTEX/SEQEND and
//     TEXT, no handles: what old laser/CNC software reads.
//   R2000 (AC1015, on request): everything AutoCAD requires of an R13+ file (HEADER with
//     $HANDSEED, CLASSES, the nine TABLES with BLOCK_RECORD *Model_Space/*Paper_Space, BLOCKS,
//     OBJECTS with the root dictionary and ACAD_GROUP), every entity with a handle (5), its owner
//     (330) and subclass markers (100); polylines as LWPOLYLINE. Layer "0" is added when the document
//     does not declare it (R13+ requires it).
// Both: the same layers and colours, no splines, units millimetres ($INSUNITS = 4). Layer names
// follow the R12 rule in both versions (A–Z, 0–9, '_', '-', '$'; the writer refuses others).
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

enum class DxfVersion {
  R12,    ///< AC1009
  R2000,  ///< AC1015
};
const char* to_string(DxfVersion v);  ///< "r12", "r2000"
/// "r12" / "r2000" (case-insensitive; also "AC1009" / "AC1015"); InvalidInput otherwise.
DxfVersion parse_dxf_version(const std::string& s);

struct DxfLayer {
  std::string name;
  int color = 7;  ///< AutoCAD colour index 1..255
};

/// One closed (or open) 2-D polyline; `z` is its elevation (pocket floors use z = −depth).
struct DxfPolyline {
  std::string layer;
  std::vector<core::Vec2> points;
  double z = 0;
  bool closed = true;
};

struct DxfText {
  std::string layer;
  core::Vec2 position = core::Vec2::Zero();  ///< insertion point: left end of the baseline
  double height = 2.0;                       ///< mm
  std::string text;
  double rotation_deg = 0;  ///< counter-clockwise from +x (group 50, written when not 0)
};

struct DxfDocument {
  std::vector<DxfLayer> layers;
  std::vector<DxfPolyline> polylines;
  std::vector<DxfText> texts;
  int insunits = 4;     ///< 4 = millimetres
  std::string acadver;  ///< set by read_dxf ("AC1009", "AC1015"); the writer ignores it
  const DxfLayer* find_layer(const std::string& name) const;
};

/// Writes ASCII DXF of `version` atomically. Throws InvalidInput when a layer name breaks the R12
/// rule, an entity names an undeclared layer or a polyline has fewer than 2 points, IoError on
/// write failure.
void write_dxf(const std::string& path, const DxfDocument& doc, DxfVersion version = DxfVersion::R12);
/// write_dxf(path, doc, DxfVersion::R12).
void write_dxf_r12(const std::string& path, const DxfDocument& doc);
/// Reads the subset write_dxf produces in either version (layers, POLYLINE/VERTEX/SEQEND,
/// LWPOLYLINE, TEXT with its rotation, $INSUNITS, $ACADVER). Throws IoError / InvalidInput naming
/// the line.
DxfDocument read_dxf(const std::string& path);

}  // namespace umbrella::io
