#pragma once
// An independent DXF reader for the tests: dxflib (libdxflib-dev) parses what our own writer
// produced, R12 POLYLINE/VERTEX as well as R2000 LWPOLYLINE, into an io::DxfDocument.
#include <dl_creationadapter.h>
#include <dl_dxf.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "umbrella/io/dxf.hpp"

namespace umbrella::test {

class DxflibCollector : public DL_CreationAdapter {
 public:
  io::DxfDocument doc;
  int polylines_started = 0;

  using DL_CreationAdapter::setVariableInt;
  using DL_CreationAdapter::setVariableString;
  void addLayer(const DL_LayerData& d) override {
    doc.layers.push_back({d.name, getAttributes().getColor()});
  }
  void addPolyline(const DL_PolylineData& d) override {
    ++polylines_started;
    io::DxfPolyline p;
    p.layer = getAttributes().getLayer();
    p.closed = (d.flags & 1) != 0;
    p.z = d.elevation;
    doc.polylines.push_back(p);
  }
  void addVertex(const DL_VertexData& v) override {
    if (doc.polylines.empty()) throw std::runtime_error("dxflib: vertex outside a polyline");
    doc.polylines.back().points.emplace_back(v.x, v.y);
    if (v.z != 0) doc.polylines.back().z = v.z;  // R12 keeps the elevation on each vertex too
  }
  void addText(const DL_TextData& t) override {
    // dxflib gives the rotation (group 50, degrees) in radians.
    doc.texts.push_back(
        {getAttributes().getLayer(), core::Vec2(t.ipx, t.ipy), t.height, t.text, t.angle * 180.0 / M_PI});
  }
  void setVariableInt(const std::string& key, int value, int) override {
    if (key == "$INSUNITS") doc.insunits = value;
  }
  void setVariableString(const std::string& key, const std::string& value, int) override {
    if (key == "$ACADVER") doc.acadver = value;
  }
};

/// Throws std::runtime_error when dxflib cannot open the file.
inline io::DxfDocument read_dxf_with_dxflib(const std::string& path) {
  DxflibCollector c;
  c.doc.insunits = 0;
  DL_Dxf dxf;
  if (!dxf.in(path, &c)) throw std::runtime_error("dxflib cannot read " + path);
  return c.doc;
}

}  // namespace umbrella::test
