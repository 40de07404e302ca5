// DXF R12 ASCII: group-code / value line pairs.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::io {

const DxfLayer* DxfDocument::find_layer(const std::string& name) const {
  for (const auto& l : layers)
    if (l.name == name) return &l;
  return nullptr;
}

namespace {

class GroupWriter {
 public:
  explicit GroupWriter(std::ostream& os) : os_(os) {}
  void code(int c, const std::string& v) { os_ << c << "\n" << v << "\n"; }
  void code(int c, int v) { os_ << c << "\n" << v << "\n"; }
  void real(int c, double v) {
    char buf[64];
    // Fixed 6 decimals (1 nm): readable by every CAM package, no exponent notation.
    std::snprintf(buf, sizeof buf, "%.6f", std::abs(v) < 5e-7 ? 0.0 : v);
    code(c, std::string(buf));
  }

 private:
  std::ostream& os_;
};

core::BoundingBox extents(const DxfDocument& doc) {
  core::BoundingBox b;
  for (const auto& p : doc.polylines)
    for (const auto& q : p.points) b.extend({q.x(), q.y(), p.z});
  for (const auto& t : doc.texts) b.extend({t.position.x(), t.position.y(), 0});
  if (b.hi.x() < b.lo.x()) b.extend(core::Vec3::Zero());
  return b;
}

void write_header(GroupWriter& g, const DxfDocument& doc) {
  const core::BoundingBox b = extents(doc);
  g.code(0, "SECTION");
  g.code(2, "HEADER");
  g.code(9, "$ACADVER");
  g.code(1, "AC1009");
  g.code(9, "$INSUNITS");
  g.code(70, doc.insunits);
  g.code(9, "$MEASUREMENT");
  g.code(70, 1);  // metric
  g.code(9, "$EXTMIN");
  g.real(10, b.lo.x());
  g.real(20, b.lo.y());
  g.real(30, b.lo.z());
  g.code(9, "$EXTMAX");
  g.real(10, b.hi.x());
  g.real(20, b.hi.y());
  g.real(30, b.hi.z());
  g.code(0, "ENDSEC");
}

void write_tables(GroupWriter& g, const DxfDocument& doc) {
  g.code(0, "SECTION");
  g.code(2, "TABLES");
  g.code(0, "TABLE");
  g.code(2, "LTYPE");
  g.code(70, 1);
  g.code(0, "LTYPE");
  g.code(2, "CONTINUOUS");
  g.code(70, 0);
  g.code(3, "Solid line");
  g.code(72, 65);
  g.code(73, 0);
  g.real(40, 0.0);
  g.code(0, "ENDTAB");
  g.code(0, "TABLE");
  g.code(2, "LAYER");
  g.code(70, static_cast<int>(doc.layers.size()));
  for (const auto& l : doc.layers) {
    g.code(0, "LAYER");
    g.code(2, l.name);
    g.code(70, 0);
    g.code(62, l.color);
    g.code(6, "CONTINUOUS");
  }
  g.code(0, "ENDTAB");
  g.code(0, "ENDSEC");
}

void write_polyline(GroupWriter& g, const DxfPolyline& p) {
  g.code(0, "POLYLINE");
  g.code(8, p.layer);
  g.code(66, 1);  // vertices follow
  g.real(10, 0.0);
  g.real(20, 0.0);
  g.real(30, p.z);  // elevation
  g.code(70, p.closed ? 1 : 0);
  for (const auto& q : p.points) {
    g.code(0, "VERTEX");
    g.code(8, p.layer);
    g.real(10, q.x());
    g.real(20, q.y());
    g.real(30, p.z);
  }
  g.code(0, "SEQEND");
  g.code(8, p.layer);
}

void write_text(GroupWriter& g, const DxfText& t) {
  g.code(0, "TEXT");
  g.code(8, t.layer);
  g.real(10, t.position.x());
  g.real(20, t.position.y());
  g.real(30, 0.0);
  g.real(40, t.height);
  g.code(1, t.text);
}

}  // namespace

void write_dxf_r12(const std::string& path, const DxfDocument& doc) {
  std::set<std::string> declared;
  for (const auto& l : doc.layers) {
    UMBRELLA_REQUIRE(!l.name.empty() && l.name.find_first_of(" \n") == std::string::npos, "DXF layer name '",
                     l.name, "' is empty or contains blanks");
    UMBRELLA_REQUIRE(l.color >= 1 && l.color <= 255, "DXF layer ", l.name, ": colour ", l.color,
                     " not in 1..255");
    declared.insert(l.name);
  }
  for (const auto& p : doc.polylines) {
    UMBRELLA_REQUIRE(declared.count(p.layer), "DXF polyline on undeclared layer ", p.layer);
    UMBRELLA_REQUIRE(p.points.size() >= 2, "DXF polyline on layer ", p.layer, " has fewer than 2 points");
  }
  for (const auto& t : doc.texts)
    UMBRELLA_REQUIRE(declared.count(t.layer), "DXF text on undeclared layer ", t.layer);
  core::write_file_atomically(path, [&](std::ostream& os) {
    GroupWriter g(os);
    write_header(g, doc);
    write_tables(g, doc);
    g.code(0, "SECTION");
    g.code(2, "ENTITIES");
    for (const auto& p : doc.polylines) write_polyline(g, p);
    for (const auto& t : doc.texts) write_text(g, t);
    g.code(0, "ENDSEC");
    g.code(0, "EOF");
  });
}

}  // namespace umbrella::io
