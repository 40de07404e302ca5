// Reader for the DXF subset our writer produces in R12 and R2000 (used by tests and by
// `export --check`).
#include <fstream>
#include <string>
#include <utility>

#include "umbrella/core/error.hpp"
#include "umbrella/io/dxf.hpp"

namespace umbrella::io {

namespace {

struct Group {
  int code = -1;
  std::string value;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<Group> read_groups(const std::string& path) {
  std::ifstream in(path);
  UMBRELLA_REQUIRE_AS(IoError, in.good(), "cannot open DXF file ", path);
  std::vector<Group> out;
  std::string c, v;
  int line = 0;
  while (std::getline(in, c)) {
    ++line;
    UMBRELLA_REQUIRE_AS(IoError, static_cast<bool>(std::getline(in, v)), "DXF ", path,
                        ": missing value at line ", line);
    ++line;
    Group g;
    try {
      g.code = std::stoi(trim(c));
    } catch (const std::exception&) {
      throw InvalidInput(str_cat("DXF ", path, ": bad group code '", c, "' at line ", line - 1));
    }
    g.value = trim(v);
    out.push_back(std::move(g));
  }
  return out;
}

double to_real(const Group& g, const std::string& path) {
  try {
    return std::stod(g.value);
  } catch (const std::exception&) {
    throw InvalidInput(str_cat("DXF ", path, ": bad number '", g.value, "' for group ", g.code));
  }
}

}  // namespace

DxfDocument read_dxf(const std::string& path) {
  const std::vector<Group> gs = read_groups(path);
  DxfDocument doc;
  doc.insunits = 0;
  std::size_t i = 0;
  auto at_entity_start = [&](std::size_t k) { return k >= gs.size() || gs[k].code == 0; };
  while (i < gs.size()) {
    const Group& g = gs[i];
    if (g.code == 9 && g.value == "$ACADVER" && i + 1 < gs.size()) {
      doc.acadver = gs[i + 1].value;
      i += 2;
      continue;
    }
    if (g.code == 9 && g.value == "$INSUNITS" && i + 1 < gs.size()) {
      doc.insunits = std::stoi(gs[i + 1].value);
      i += 2;
      continue;
    }
    if (g.code == 0 && g.value == "LAYER") {
      DxfLayer l;
      for (++i; !at_entity_start(i); ++i) {
        if (gs[i].code == 2) l.name = gs[i].value;
        if (gs[i].code == 62) l.color = std::stoi(gs[i].value);
      }
      doc.layers.push_back(l);
      continue;
    }
    if (g.code == 0 && g.value == "POLYLINE") {
      DxfPolyline p;
      for (++i; !at_entity_start(i); ++i) {
        if (gs[i].code == 8) p.layer = gs[i].value;
        if (gs[i].code == 30) p.z = to_real(gs[i], path);
        if (gs[i].code == 70) p.closed = (std::stoi(gs[i].value) & 1) != 0;
      }
      while (i < gs.size() && gs[i].code == 0 && gs[i].value == "VERTEX") {
        core::Vec2 q = core::Vec2::Zero();
        for (++i; !at_entity_start(i); ++i) {
          if (gs[i].code == 10) q.x() = to_real(gs[i], path);
          if (gs[i].code == 20) q.y() = to_real(gs[i], path);
        }
        p.points.push_back(q);
      }
      UMBRELLA_REQUIRE(i < gs.size() && gs[i].value == "SEQEND", "DXF ", path, ": POLYLINE on layer ",
                       p.layer, " without SEQEND");
      doc.polylines.push_back(std::move(p));
      continue;
    }
    if (g.code == 0 && g.value == "LWPOLYLINE") {
      // R2000: vertex count (90), flags (70, bit 1 = closed), elevation (38), then 10/20 pairs.
      DxfPolyline p;
      p.closed = false;
      long count = -1;
      for (++i; !at_entity_start(i); ++i) {
        const Group& e = gs[i];
        if (e.code == 8) p.layer = e.value;
        if (e.code == 38) p.z = to_real(e, path);
        if (e.code == 70) p.closed = (std::stoi(e.value) & 1) != 0;
        if (e.code == 90) count = std::stol(e.value);
        if (e.code == 10) p.points.emplace_back(to_real(e, path), 0.0);
        if (e.code == 20) {
          UMBRELLA_REQUIRE(!p.points.empty(), "DXF ", path, ": LWPOLYLINE on layer ", p.layer,
                           ": y (20) before x (10)");
          p.points.back().y() = to_real(e, path);
        }
      }
      UMBRELLA_REQUIRE(count == static_cast<long>(p.points.size()), "DXF ", path, ": LWPOLYLINE on layer ",
                       p.layer, " declares ", count, " vertices (group 90) but has ", p.points.size());
      doc.polylines.push_back(std::move(p));
      continue;
    }
    if (g.code == 0 && g.value == "TEXT") {
      DxfText t;
      for (++i; !at_entity_start(i); ++i) {
        if (gs[i].code == 8) t.layer = gs[i].value;
        if (gs[i].code == 10) t.position.x() = to_real(gs[i], path);
        if (gs[i].code == 20) t.position.y() = to_real(gs[i], path);
        if (gs[i].code == 40) t.height = to_real(gs[i], path);
        if (gs[i].code == 1) t.text = gs[i].value;
        if (gs[i].code == 50) t.rotation_deg = to_real(gs[i], path);
      }
      doc.texts.push_back(std::move(t));
      continue;
    }
    ++i;
  }
  return doc;
}

}  // namespace umbrella::io
