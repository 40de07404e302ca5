// DXF R2000 (structure, handles, round trip against R12, read back by dxflib) and 3MF through
// lib3mf (unit, names, triangles, vertices, closed meshes).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "umbrella/core/error.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/io/threemf.hpp"
#include "umbrella_test/dxflib_reader.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

io::DxfDocument sample_document() {
  io::DxfDocument doc;
  doc.layers = {{"CUT_OUTSIDE_T3_0", 1}, {"POCKET_D2_60", 3}, {"ENGRAVE_LABEL", 2}};
  doc.polylines.push_back({"CUT_OUTSIDE_T3_0", {{0, 0}, {10, 0}, {10, 5}, {0, 5}}, -3.0, true});
  doc.polylines.push_back({"POCKET_D2_60", {{1, 1}, {2, 1}, {2.123456789, 2}}, -2.6, true});
  doc.polylines.push_back({"CUT_OUTSIDE_T3_0", {{20, 0}, {30, 1}}, 0.0, false});
  doc.texts.push_back({"ENGRAVE_LABEL", {5, 2.5}, 1.5, "X001/arm-pair"});
  doc.texts.push_back({"ENGRAVE_LABEL", {25, 2.5}, 1.2, "U000T", 33.5});
  return doc;
}

struct Group {
  int code;
  std::string value;
};
std::vector<Group> groups_of(const std::string& text) {
  std::istringstream in(text);
  std::vector<Group> out;
  std::string c, v;
  while (std::getline(in, c) && std::getline(in, v)) out.push_back({std::stoi(c), v});
  return out;
}

void expect_same_geometry(const io::DxfDocument& a, const io::DxfDocument& b, const std::string& what) {
  ASSERT_EQ(a.polylines.size(), b.polylines.size()) << what;
  for (std::size_t i = 0; i < a.polylines.size(); ++i) {
    const auto &p = a.polylines[i], &q = b.polylines[i];
    EXPECT_EQ(p.layer, q.layer) << what << " polyline " << i;
    EXPECT_EQ(p.closed, q.closed) << what << " polyline " << i;
    EXPECT_NEAR(p.z, q.z, 1e-9) << what << " polyline " << i;
    ASSERT_EQ(p.points.size(), q.points.size()) << what << " polyline " << i;
    for (std::size_t k = 0; k < p.points.size(); ++k)
      EXPECT_LT((p.points[k] - q.points[k]).norm(), 1e-9) << what << " polyline " << i << " vertex " << k;
  }
  ASSERT_EQ(a.texts.size(), b.texts.size()) << what;
  for (std::size_t i = 0; i < a.texts.size(); ++i) {
    EXPECT_EQ(a.texts[i].text, b.texts[i].text) << what;
    EXPECT_EQ(a.texts[i].layer, b.texts[i].layer) << what;
    EXPECT_NEAR(a.texts[i].rotation_deg, b.texts[i].rotation_deg, 1e-6) << what;
    EXPECT_LT((a.texts[i].position - b.texts[i].position).norm(), 1e-9) << what;
  }
}

TEST(IoDxf, R2000HasTheStructureAutoCadRequires) {
  test::TempDir tmp;
  const std::string path = tmp.file("a.dxf");
  io::write_dxf(path, sample_document(), io::DxfVersion::R2000);
  const auto gs = groups_of(test::read_text(path));
  std::map<std::string, std::string> header;  // $VAR -> first value
  std::vector<std::string> sections, tables, block_records, blocks;
  std::set<std::string> handles;
  std::string model_space, section;
  unsigned long max_handle = 0;
  int lwpolylines = 0;
  for (std::size_t i = 0; i + 1 < gs.size(); ++i) {
    if (gs[i].code == 0 && gs[i].value == "SECTION") sections.push_back(section = gs[i + 1].value);
    if (gs[i].code == 9) header[gs[i].value] = gs[i + 1].value;
    if (gs[i].code == 0 && gs[i].value == "TABLE") tables.push_back(gs[i + 1].value);
    if (gs[i].code == 0 && gs[i].value == "BLOCK_RECORD") {
      block_records.push_back(gs[i + 5].value);  // 5, 330, 100, 100, 2 name
      if (gs[i + 5].value == "*Model_Space") model_space = gs[i + 1].value;
    }
    if (gs[i].code == 0 && gs[i].value == "BLOCK") {
      std::size_t k = i + 1;
      while (k < gs.size() && gs[k].code != 2) ++k;
      blocks.push_back(gs[k].value);
    }
    if ((gs[i].code == 5 || gs[i].code == 105) && section != "HEADER") {
      EXPECT_TRUE(handles.insert(gs[i].value).second) << "handle " << gs[i].value << " used twice";
      max_handle = std::max(max_handle, std::stoul(gs[i].value, nullptr, 16));
    }
    if (section == "ENTITIES" && gs[i].code == 0 && gs[i].value != "ENDSEC" && gs[i].value != "SECTION") {
      // Every entity: handle, owner = *Model_Space's block record, AcDbEntity, layer.
      EXPECT_EQ(gs[i + 1].code, 5);
      EXPECT_EQ(gs[i + 2].code, 330);
      EXPECT_EQ(gs[i + 2].value, model_space);
      EXPECT_EQ(gs[i + 3].value, "AcDbEntity");
      EXPECT_EQ(gs[i + 4].code, 8);
      if (gs[i].value == "LWPOLYLINE") {
        ++lwpolylines;
        EXPECT_EQ(gs[i + 5].value, "AcDbPolyline");
        EXPECT_EQ(gs[i + 6].code, 90);
        EXPECT_EQ(gs[i + 7].code, 70);
      }
    }
  }
  EXPECT_EQ(header["$ACADVER"], "AC1015");
  EXPECT_EQ(header["$INSUNITS"], "4");
  ASSERT_TRUE(header.count("$HANDSEED"));
  EXPECT_GT(std::stoul(header["$HANDSEED"], nullptr, 16), max_handle);
  EXPECT_EQ(sections,
            (std::vector<std::string>{"HEADER", "CLASSES", "TABLES", "BLOCKS", "ENTITIES", "OBJECTS"}));
  EXPECT_EQ(tables, (std::vector<std::string>{"VPORT", "LTYPE", "LAYER", "STYLE", "VIEW", "UCS", "APPID",
                                              "DIMSTYLE", "BLOCK_RECORD"}));
  EXPECT_EQ(block_records, (std::vector<std::string>{"*Model_Space", "*Paper_Space"}));
  EXPECT_EQ(blocks, (std::vector<std::string>{"*Model_Space", "*Paper_Space"}));
  EXPECT_EQ(lwpolylines, 3);
  const std::string text = test::read_text(path);
  EXPECT_NE(text.find("ACAD_GROUP"), std::string::npos);
  EXPECT_EQ(text.find("\nPOLYLINE\n"), std::string::npos);
  EXPECT_EQ(text.find("SPLINE"), std::string::npos);
}

TEST(IoDxf, R2000ReadsBackAsTheR12File) {
  test::TempDir tmp;
  const io::DxfDocument doc = sample_document();
  io::write_dxf(tmp.file("r12.dxf"), doc);  // default: R12
  io::write_dxf(tmp.file("r2000.dxf"), doc, io::DxfVersion::R2000);
  const io::DxfDocument a = io::read_dxf(tmp.file("r12.dxf")), b = io::read_dxf(tmp.file("r2000.dxf"));
  EXPECT_EQ(a.acadver, "AC1009");
  EXPECT_EQ(b.acadver, "AC1015");
  EXPECT_EQ(b.insunits, 4);
  expect_same_geometry(a, b, "R12 vs R2000");
  // Same layers and colours; R2000 adds the mandatory layer 0.
  ASSERT_EQ(b.layers.size(), a.layers.size() + 1);
  EXPECT_EQ(b.layers[0].name, "0");
  for (const auto& l : a.layers) {
    ASSERT_NE(b.find_layer(l.name), nullptr) << l.name;
    EXPECT_EQ(b.find_layer(l.name)->color, l.color) << l.name;
  }
}

TEST(IoDxf, DxflibReadsBothVersionsLikeOurReader) {
  test::TempDir tmp;
  const io::DxfDocument doc = sample_document();
  for (const auto v : {io::DxfVersion::R12, io::DxfVersion::R2000}) {
    const std::string path = tmp.file(std::string(io::to_string(v)) + ".dxf");
    io::write_dxf(path, doc, v);
    const io::DxfDocument ours = io::read_dxf(path), lib = test::read_dxf_with_dxflib(path);
    EXPECT_EQ(lib.acadver, ours.acadver);
    EXPECT_EQ(lib.insunits, 4) << io::to_string(v);
    expect_same_geometry(ours, lib, std::string("dxflib ") + io::to_string(v));
    for (const auto& l : ours.layers) {
      ASSERT_NE(lib.find_layer(l.name), nullptr) << l.name;
      EXPECT_EQ(lib.find_layer(l.name)->color, l.color) << l.name;
    }
  }
}

TEST(IoDxf, VersionNamesParseAndBadOnesAreNamed) {
  EXPECT_EQ(io::parse_dxf_version("r12"), io::DxfVersion::R12);
  EXPECT_EQ(io::parse_dxf_version("R2000"), io::DxfVersion::R2000);
  EXPECT_EQ(io::parse_dxf_version("AC1015"), io::DxfVersion::R2000);
  try {
    io::parse_dxf_version("r14");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("--dxf-version"), std::string::npos) << e.what();
  }
}

core::TriangleMesh box(const core::Vec3& lo, const core::Vec3& hi) {
  core::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TEST(Io3mf, RoundTripKeepsMillimetresNamesTrianglesAndVertices) {
  test::TempDir tmp;
  const std::vector<io::NamedMesh> objects = {
      {"U000/plate-top", box({0.1, 0.2, 0.3}, {14.123456789, 3.3333333, 3.3})},
      {"X001/arm-pair", box({-250.7654321, 69.4317398, -3.0}, {-120.0, 112.25, 0.0})}};
  ASSERT_TRUE(io::check_mesh(objects[0].mesh).ok());
  const std::string path = tmp.file("parts.3mf");
  io::write_3mf(path, objects);
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"parts.3mf"});  // no temporary left
  const io::ThreeMfModel back = io::read_3mf(path);
  EXPECT_EQ(back.unit, "millimeter");
  EXPECT_EQ(back.build_items, 2);
  ASSERT_EQ(back.objects.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto &a = objects[i].mesh, &b = back.objects[i].mesh;
    EXPECT_EQ(back.objects[i].name, objects[i].name);
    ASSERT_EQ(b.faces.size(), a.faces.size());
    ASSERT_EQ(b.vertices.size(), a.vertices.size());
    EXPECT_EQ(b.faces, a.faces);
    // lib3mf stores 32-bit floats and prints x·10⁶ computed in single precision with 6 decimals:
    // within 1e-6 below |x| ≈ 17 mm, within 1e-6 + 2⁻²³·|x| beyond.
    for (std::size_t k = 0; k < a.vertices.size(); ++k)
      for (int c = 0; c < 3; ++c) {
        const double x = a.vertices[k][c];
        EXPECT_NEAR(b.vertices[k][c], x, std::abs(x) < 16 ? 1e-6 : 1e-6 + std::ldexp(std::abs(x), -23)) << x;
      }
    EXPECT_TRUE(io::check_mesh(b).ok()) << objects[i].name;
  }
}

TEST(Io3mf, BadInputAndUnwritablePathAreErrors) {
  test::TempDir tmp;
  EXPECT_THROW(io::write_3mf(tmp.file("a.3mf"), {}), InvalidInput);
  io::NamedMesh bad{"broken", box({0, 0, 0}, {1, 1, 1})};
  bad.mesh.faces[3][1] = 8;
  try {
    io::write_3mf(tmp.file("a.3mf"), {bad});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("broken"), std::string::npos) << e.what();
  }
  // A regular file where the folder should be: nothing can be written, nothing is left behind.
  { std::ofstream(tmp.file("f")) << "x"; }
  EXPECT_THROW(io::write_3mf(tmp.file("f/a.3mf"), {{"ok", box({0, 0, 0}, {1, 1, 1})}}), IoError);
  EXPECT_THROW(io::read_3mf(tmp.file("missing.3mf")), IoError);
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"f"});
}

TEST(Dxf, LayerNamesMustFollowTheR12RuleInBothVersions) {
  test::TempDir tmp;
  for (io::DxfVersion v : {io::DxfVersion::R12, io::DxfVersion::R2000}) {
    for (const char* bad : {"CUT_OUTSIDE_T3.0", "engrave", "TWO WORDS"}) {
      io::DxfDocument doc = sample_document();
      doc.layers.push_back({bad, 4});
      try {
        io::write_dxf(tmp.file("bad.dxf"), doc, v);
        FAIL() << bad;
      } catch (const InvalidInput& e) {
        EXPECT_EQ(std::string(e.what()), std::string("DXF layer name '") + bad +
                                             "' is not a valid R12 name (A-Z, 0-9, '_', '-', '$')");
      }
      EXPECT_FALSE(std::filesystem::exists(tmp.file("bad.dxf"))) << "nothing written";
    }
    io::DxfDocument ok = sample_document();
    ok.layers.push_back({"TABS_H1_0-$", 8});
    EXPECT_NO_THROW(io::write_dxf(tmp.file("ok.dxf"), ok, v));
  }
}

}  // namespace
}  // namespace umbrella
