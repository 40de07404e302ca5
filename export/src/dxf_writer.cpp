// DXF ASCII, R12 (AC1009) and R2000 (AC1015): group-code / value line pairs.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::io {

const DxfLayer* DxfDocument::find_layer(const std::string& name) const {
  for (const auto& l : layers)
    if (l.name == name) return &l;
  return nullptr;
}

const char* to_string(DxfVersion v) {
  return v == DxfVersion::R12 ? "r12" : "r2000";
}

DxfVersion parse_dxf_version(const std::string& s) {
  std::string l = s;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  if (l == "r12" || l == "ac1009") return DxfVersion::R12;
  if (l == "r2000" || l == "ac1015") return DxfVersion::R2000;
  throw InvalidInput(str_cat("--dxf-version: expected r12 or r2000 (got '", s, "')"));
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
  void point(int c, double x, double y, double z) {
    real(c, x);
    real(c + 10, y);
    real(c + 20, z);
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

void begin_section(GroupWriter& g, const char* name) {
  g.code(0, "SECTION");
  g.code(2, name);
}

// $EXTMIN/$EXTMAX of the header: the drawing's extents.
void header_extents(GroupWriter& g, const DxfDocument& doc) {
  const core::BoundingBox b = extents(doc);
  g.code(9, "$EXTMIN");
  g.point(10, b.lo.x(), b.lo.y(), b.lo.z());
  g.code(9, "$EXTMAX");
  g.point(10, b.hi.x(), b.hi.y(), b.hi.z());
}

// $INSUNITS/$MEASUREMENT of the header: the drawing's units (millimetres, metric).
void header_units(GroupWriter& g, const DxfDocument& doc) {
  g.code(9, "$INSUNITS");
  g.code(70, doc.insunits);
  g.code(9, "$MEASUREMENT");
  g.code(70, 1);  // metric
}

// The fields of a solid line type after its name (the same in both versions).
void ltype_fields(GroupWriter& g, const std::string& name, const std::string& description) {
  g.code(2, name);
  g.code(70, 0);
  g.code(3, description);
  g.code(72, 65);
  g.code(73, 0);
  g.real(40, 0.0);
}

// The fields of a layer record after its head (the same in both versions).
void layer_fields(GroupWriter& g, const std::string& name, int color, const char* ltype) {
  g.code(2, name);
  g.code(70, 0);
  g.code(62, color);
  g.code(6, ltype);
}

// The geometry and text of a TEXT entity (after its layer or subclass marker).
void text_fields(GroupWriter& g, const DxfText& t) {
  g.point(10, t.position.x(), t.position.y(), 0.0);
  g.real(40, t.height);
  g.code(1, t.text);
  if (t.rotation_deg != 0) g.real(50, t.rotation_deg);
}

// The R12 rule for symbol names (A–Z, 0–9, '_', '-', '$'), kept in R2000 files too so that both
// versions name their layers alike.
bool r12_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '$';
  });
}

void validate(const DxfDocument& doc) {
  std::set<std::string> declared;
  for (const auto& l : doc.layers) {
    UMBRELLA_REQUIRE(r12_name(l.name), "DXF layer name '", l.name,
                     "' is not a valid R12 name (A-Z, 0-9, '_', '-', '$')");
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
}

// ---------------------------------------------------------------------------------------------
// R12

void write_header_r12(GroupWriter& g, const DxfDocument& doc) {
  begin_section(g, "HEADER");
  g.code(9, "$ACADVER");
  g.code(1, "AC1009");
  header_units(g, doc);
  header_extents(g, doc);
  g.code(0, "ENDSEC");
}

void write_tables_r12(GroupWriter& g, const DxfDocument& doc) {
  begin_section(g, "TABLES");
  g.code(0, "TABLE");
  g.code(2, "LTYPE");
  g.code(70, 1);
  g.code(0, "LTYPE");
  ltype_fields(g, "CONTINUOUS", "Solid line");
  g.code(0, "ENDTAB");
  g.code(0, "TABLE");
  g.code(2, "LAYER");
  g.code(70, static_cast<int>(doc.layers.size()));
  for (const auto& l : doc.layers) {
    g.code(0, "LAYER");
    layer_fields(g, l.name, l.color, "CONTINUOUS");
  }
  g.code(0, "ENDTAB");
  g.code(0, "ENDSEC");
}

void write_polyline_r12(GroupWriter& g, const DxfPolyline& p) {
  g.code(0, "POLYLINE");
  g.code(8, p.layer);
  g.code(66, 1);               // vertices follow
  g.point(10, 0.0, 0.0, p.z);  // elevation
  g.code(70, p.closed ? 1 : 0);
  for (const auto& q : p.points) {
    g.code(0, "VERTEX");
    g.code(8, p.layer);
    g.point(10, q.x(), q.y(), p.z);
  }
  g.code(0, "SEQEND");
  g.code(8, p.layer);
}

void write_text_r12(GroupWriter& g, const DxfText& t) {
  g.code(0, "TEXT");
  g.code(8, t.layer);
  text_fields(g, t);
}

void write_r12(std::ostream& os, const DxfDocument& doc) {
  GroupWriter g(os);
  write_header_r12(g, doc);
  write_tables_r12(g, doc);
  begin_section(g, "ENTITIES");
  for (const auto& p : doc.polylines) write_polyline_r12(g, p);
  for (const auto& t : doc.texts) write_text_r12(g, t);
  g.code(0, "ENDSEC");
  g.code(0, "EOF");
}

// ---------------------------------------------------------------------------------------------
// R2000. Every object has a unique hexadecimal handle; $HANDSEED (written first, in the HEADER)
// must exceed all of them, so the sections after the header are written to a buffer first.

class Handles {
 public:
  std::string next() {
    char b[32];
    std::snprintf(b, sizeof b, "%X", next_++);
    return b;
  }
  std::string seed() const {
    char b[32];
    std::snprintf(b, sizeof b, "%X", next_);
    return b;
  }

 private:
  unsigned next_ = 1;
};

// Opens a symbol table: (0 TABLE, 2 name, 5 handle, 330 0, 100 AcDbSymbolTable, 70 count).
std::string begin_table(GroupWriter& g, Handles& h, const char* name, int count) {
  const std::string th = h.next();
  g.code(0, "TABLE");
  g.code(2, name);
  g.code(5, th);
  g.code(330, "0");
  g.code(100, "AcDbSymbolTable");
  g.code(70, count);
  return th;
}

// Common head of a table record; DIMSTYLE records carry their handle in group 105.
void begin_record(GroupWriter& g, Handles& h, const char* type, const std::string& table,
                  const char* subclass, int handle_code = 5) {
  g.code(0, type);
  g.code(handle_code, h.next());
  g.code(330, table);
  g.code(100, "AcDbSymbolTableRecord");
  g.code(100, subclass);
}

// Common head of an entity: type, handle, owner, subclass, (paper space,) layer.
void entity_head(GroupWriter& g, Handles& h, const char* type, const std::string& owner,
                 const std::string& layer, bool paper = false) {
  g.code(0, type);
  g.code(5, h.next());
  g.code(330, owner);
  g.code(100, "AcDbEntity");
  if (paper) g.code(67, 1);
  g.code(8, layer);
}

struct R2000Owners {
  std::string model_space, paper_space;  ///< BLOCK_RECORD handles (entity owners)
};

R2000Owners write_tables_r2000(GroupWriter& g, Handles& h, const DxfDocument& doc) {
  const core::BoundingBox b = extents(doc);
  begin_section(g, "TABLES");

  // VPORT *Active, centred on the drawing so it opens showing everything.
  std::string t = begin_table(g, h, "VPORT", 1);
  begin_record(g, h, "VPORT", t, "AcDbViewportTableRecord");
  g.code(2, "*Active");
  g.code(70, 0);
  // Corners, centre, snap base/spacing, grid (2-D points as x/y group pairs).
  const double cx = 0.5 * (b.lo.x() + b.hi.x()), cy = 0.5 * (b.lo.y() + b.hi.y());
  for (const auto& [c, x, y] :
       {std::tuple{10, 0.0, 0.0}, std::tuple{11, 1.0, 1.0}, std::tuple{12, cx, cy}, std::tuple{13, 0.0, 0.0},
        std::tuple{14, 1.0, 1.0}, std::tuple{15, 10.0, 10.0}}) {
    g.real(c, x);
    g.real(c + 10, y);
  }
  g.point(16, 0.0, 0.0, 1.0);  // view direction
  g.point(17, 0.0, 0.0, 0.0);  // target
  const double view_height = std::max(1.1 * std::max(b.hi.y() - b.lo.y(), 0.75 * (b.hi.x() - b.lo.x())), 1.0);
  // View height, aspect, lens, clipping planes, snap and twist angles.
  for (const auto& [c, v] : {std::pair{40, view_height}, std::pair{41, 1.34}, std::pair{42, 50.0},
                             std::pair{43, 0.0}, std::pair{44, 0.0}, std::pair{50, 0.0}, std::pair{51, 0.0}})
    g.real(c, v);
  // View mode, circle zoom, fast zoom, UCS icon, snap, grid, snap style and isopair.
  for (const auto& [c, v] : {std::pair{71, 0}, std::pair{72, 100}, std::pair{73, 1}, std::pair{74, 3},
                             std::pair{75, 0}, std::pair{76, 0}, std::pair{77, 0}, std::pair{78, 0}})
    g.code(c, v);
  g.code(0, "ENDTAB");

  t = begin_table(g, h, "LTYPE", 3);
  for (const char* name : {"ByBlock", "ByLayer", "Continuous"}) {
    begin_record(g, h, "LTYPE", t, "AcDbLinetypeTableRecord");
    ltype_fields(g, name, std::string(name) == "Continuous" ? "Solid line" : "");
  }
  g.code(0, "ENDTAB");

  const bool has_zero = doc.find_layer("0") != nullptr;
  t = begin_table(g, h, "LAYER", static_cast<int>(doc.layers.size()) + (has_zero ? 0 : 1));
  auto layer = [&](const std::string& name, int color) {
    begin_record(g, h, "LAYER", t, "AcDbLayerTableRecord");
    layer_fields(g, name, color, "Continuous");
  };
  if (!has_zero) layer("0", 7);
  for (const auto& l : doc.layers) layer(l.name, l.color);
  g.code(0, "ENDTAB");

  t = begin_table(g, h, "STYLE", 1);
  begin_record(g, h, "STYLE", t, "AcDbTextStyleTableRecord");
  g.code(2, "Standard");
  g.code(70, 0);
  g.real(40, 0.0);
  g.real(41, 1.0);
  g.real(50, 0.0);
  g.code(71, 0);
  g.real(42, 2.5);
  g.code(3, "txt");
  g.code(4, "");
  g.code(0, "ENDTAB");

  begin_table(g, h, "VIEW", 0);
  g.code(0, "ENDTAB");
  begin_table(g, h, "UCS", 0);
  g.code(0, "ENDTAB");

  t = begin_table(g, h, "APPID", 1);
  begin_record(g, h, "APPID", t, "AcDbRegAppTableRecord");
  g.code(2, "ACAD");
  g.code(70, 0);
  g.code(0, "ENDTAB");

  t = begin_table(g, h, "DIMSTYLE", 1);
  g.code(100, "AcDbDimStyleTable");
  begin_record(g, h, "DIMSTYLE", t, "AcDbDimStyleTableRecord", 105);
  g.code(2, "Standard");
  g.code(70, 0);
  g.code(0, "ENDTAB");

  R2000Owners o;
  t = begin_table(g, h, "BLOCK_RECORD", 2);
  for (const char* name : {"*Model_Space", "*Paper_Space"}) {
    g.code(0, "BLOCK_RECORD");
    const std::string rh = h.next();
    g.code(5, rh);
    g.code(330, t);
    g.code(100, "AcDbSymbolTableRecord");
    g.code(100, "AcDbBlockTableRecord");
    g.code(2, name);
    (name[1] == 'M' ? o.model_space : o.paper_space) = rh;
  }
  g.code(0, "ENDTAB");
  g.code(0, "ENDSEC");
  return o;
}

void write_blocks_r2000(GroupWriter& g, Handles& h, const R2000Owners& o) {
  begin_section(g, "BLOCKS");
  for (int paper = 0; paper < 2; ++paper) {
    const std::string& owner = paper ? o.paper_space : o.model_space;
    const char* name = paper ? "*Paper_Space" : "*Model_Space";
    entity_head(g, h, "BLOCK", owner, "0", paper);
    g.code(100, "AcDbBlockBegin");
    g.code(2, name);
    g.code(70, 0);
    g.point(10, 0.0, 0.0, 0.0);
    g.code(3, name);
    g.code(1, "");
    entity_head(g, h, "ENDBLK", owner, "0", paper);
    g.code(100, "AcDbBlockEnd");
  }
  g.code(0, "ENDSEC");
}

void write_entities_r2000(GroupWriter& g, Handles& h, const DxfDocument& doc, const std::string& owner) {
  begin_section(g, "ENTITIES");
  for (const auto& p : doc.polylines) {
    entity_head(g, h, "LWPOLYLINE", owner, p.layer);
    g.code(100, "AcDbPolyline");
    g.code(90, static_cast<int>(p.points.size()));
    g.code(70, p.closed ? 1 : 0);
    g.real(38, p.z);  // elevation (pocket floors: −depth)
    for (const auto& q : p.points) {
      g.real(10, q.x());
      g.real(20, q.y());
    }
  }
  for (const auto& t : doc.texts) {
    entity_head(g, h, "TEXT", owner, t.layer);
    g.code(100, "AcDbText");
    text_fields(g, t);
    g.code(100, "AcDbText");
  }
  g.code(0, "ENDSEC");
}

void write_objects_r2000(GroupWriter& g, Handles& h) {
  const std::string root = h.next(), group = h.next();
  begin_section(g, "OBJECTS");
  g.code(0, "DICTIONARY");
  g.code(5, root);
  g.code(330, "0");
  g.code(100, "AcDbDictionary");
  g.code(281, 1);  // hard owner of its entries
  g.code(3, "ACAD_GROUP");
  g.code(350, group);
  g.code(0, "DICTIONARY");
  g.code(5, group);
  g.code(330, root);
  g.code(100, "AcDbDictionary");
  g.code(281, 1);
  g.code(0, "ENDSEC");
}

void write_r2000(std::ostream& os, const DxfDocument& doc) {
  Handles h;
  std::ostringstream body;
  GroupWriter gb(body);
  begin_section(gb, "CLASSES");
  gb.code(0, "ENDSEC");
  const R2000Owners owners = write_tables_r2000(gb, h, doc);
  write_blocks_r2000(gb, h, owners);
  write_entities_r2000(gb, h, doc, owners.model_space);
  write_objects_r2000(gb, h);
  gb.code(0, "EOF");

  GroupWriter g(os);
  begin_section(g, "HEADER");
  g.code(9, "$ACADVER");
  g.code(1, "AC1015");
  g.code(9, "$DWGCODEPAGE");
  g.code(3, "ANSI_1252");
  g.code(9, "$INSBASE");
  g.point(10, 0.0, 0.0, 0.0);
  header_extents(g, doc);
  header_units(g, doc);
  g.code(9, "$HANDSEED");
  g.code(5, h.seed());
  g.code(0, "ENDSEC");
  os << body.str();
}

}  // namespace

void write_dxf(const std::string& path, const DxfDocument& doc, DxfVersion version) {
  validate(doc);
  core::write_file_atomically(path, [&](std::ostream& os) {
    if (version == DxfVersion::R12)
      write_r12(os, doc);
    else
      write_r2000(os, doc);
  });
}

void write_dxf_r12(const std::string& path, const DxfDocument& doc) {
  write_dxf(path, doc, DxfVersion::R12);
}

}  // namespace umbrella::io
