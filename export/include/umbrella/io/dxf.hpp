#pragma once
// A small DXF R12 (AC1009) ASCII writer and a reader for what it writes. We write our own rather
// than use dxflib: R12 needs only HEADER/TABLES(LTYPE, LAYER)/ENTITIES with POLYLINE/VERTEX/SEQEND
// and TEXT, and a ~150-line writer gives full control over group codes, closed flags, layer
// colours and number formatting (what old laser/CNC software reads). No splines, no LWPOLYLINE.
// Units: millimetres ($INSUNITS = 4).
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"

namespace umbrella::io {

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
  core::Vec2 position = core::Vec2::Zero();
  double height = 2.0;  ///< mm
  std::string text;
};

struct DxfDocument {
  std::vector<DxfLayer> layers;
  std::vector<DxfPolyline> polylines;
  std::vector<DxfText> texts;
  int insunits = 4;  ///< 4 = millimetres
  const DxfLayer* find_layer(const std::string& name) const;
};

/// Writes R12 ASCII atomically. Throws InvalidInput when an entity names an undeclared layer or a
/// polyline has fewer than 2 points, IoError on write failure.
void write_dxf_r12(const std::string& path, const DxfDocument& doc);
/// Reads the subset written by write_dxf_r12 (layers, POLYLINE/VERTEX/SEQEND, TEXT, $INSUNITS).
/// Throws IoError / InvalidInput naming the line.
DxfDocument read_dxf(const std::string& path);

}  // namespace umbrella::io
