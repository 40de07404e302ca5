// File formats of the fabrication export on small known solids: STEP names/colours/volumes,
// STL closedness and volume, DXF and CSV round trips.
#include <gtest/gtest.h>

#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/io/csv.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/step_solid.hpp"
#include "umbrella/io/step_writer.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

io::Region2 square_with_hole(double a, double h) {
  io::Region2 r;
  r.outer.points = {{0, 0}, {a, 0}, {a, a}, {0, a}};
  const double c = 0.5 * a;
  r.holes.push_back(io::Polygon2{{{c - h, c - h}, {c - h, c + h}, {c + h, c + h}, {c + h, c - h}}});  // CW
  return r;
}

io::Placement tilted() {
  io::Placement p;
  p.origin = {10, -5, 3};
  p.x_axis = core::Vec3(1, 1, 0).normalized();
  p.y_axis = core::Vec3(0, 0, 1);
  return p;
}

TEST(IoSolid, ExtrudedRegionHasTheShoelaceVolumeAndIsValid) {
  const io::Region2 r = square_with_hole(10, 2);
  EXPECT_DOUBLE_EQ(io::area(r), 100 - 16);
  const io::Solid s = io::extrude(r, tilted(), -1.5, 1.5, "plate");
  EXPECT_TRUE(s.valid());
  EXPECT_EQ(s.solid_count(), 1);
  EXPECT_NEAR(s.volume(), 84 * 3, 1e-9 * 252);
}

TEST(IoSolid, DegenerateInputNamesThePart) {
  io::Region2 r;
  r.outer.points = {{0, 0}, {1, 0}};
  try {
    io::extrude(r, {}, 0, 1, "U007/plate-top");
    FAIL() << "expected GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("U007/plate-top"), std::string::npos) << e.what();
  }
  io::Region2 cw;
  cw.outer.points = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  EXPECT_THROW(io::extrude(cw, {}, 0, 1, "cw"), GeometryError);
  EXPECT_THROW(io::extrude(square_with_hole(4, 1), {}, 1, 1, "flat"), GeometryError);
}

TEST(IoSolid, SubtractRemovesThePocketVolume) {
  io::Region2 bar;
  bar.outer.points = {{0, 0}, {20, 0}, {20, 5}, {0, 5}};
  const io::Solid a = io::extrude(bar, {}, 0, 3, "bar");
  io::Region2 pocket;
  pocket.outer.points = {{8, -1}, {12, -1}, {12, 6}, {8, 6}};  // open on both long sides
  const io::Solid t = io::extrude(pocket, {}, 0.4, 4, "pocket");
  const io::Solid s = io::subtract(a, {t}, "bar");
  EXPECT_TRUE(s.valid());
  EXPECT_NEAR(s.volume(), 20 * 5 * 3 - 4 * 5 * 2.6, 1e-9 * 300);
}

TEST(IoStep, RoundTripKeepsNamesColoursVolumesAndMillimetres) {
  test::TempDir tmp;
  std::vector<io::StepPart> parts;
  parts.push_back({"U000/plate-top",
                   io::extrude(square_with_hole(10, 2), tilted(), 0, 6, "a"),
                   "PMMA",
                   {0.6, 0.85, 0.95}});
  io::Region2 tri;
  tri.outer.points = {{0, 0}, {30, 0}, {15, 25.980762}};
  parts.push_back({"X001/arm-pair", io::extrude(tri, {}, -1.5, 1.5, "b"), "PP", {0.95, 0.95, 0.9}});
  const std::string path = tmp.file("two.step");
  const io::StepReport rep = io::write_step(path, parts);
  EXPECT_EQ(rep.parts, 2);
  EXPECT_EQ(io::step_file_length_unit(path), "millimetre");
  const std::string text = test::read_text(path);
  EXPECT_NE(text.find("SI_UNIT(.MILLI.,.METRE.)"), std::string::npos);
  EXPECT_NE(text.find("AUTOMOTIVE_DESIGN"), std::string::npos) << "AP214 schema expected";
  const auto back = io::read_step(path);
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].name, parts[i].name);
    EXPECT_TRUE(back[i].solid.valid());
    EXPECT_EQ(back[i].solid.solid_count(), 1);
    EXPECT_NEAR(back[i].solid.volume(), parts[i].solid.volume(), 1e-6 * parts[i].solid.volume());
    ASSERT_TRUE(back[i].has_color) << back[i].name;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[i].color[k], parts[i].color[k], 0.02);
  }
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"two.step"}) << "no temporary files left";
}

TEST(IoStep, BadSchemaAndUnwritablePathAreErrors) {
  test::TempDir tmp;
  std::vector<io::StepPart> parts{{"p", io::extrude(square_with_hole(4, 1), {}, 0, 1, "p"), "PP", {1, 1, 1}}};
  io::StepOptions o;
  o.schema = "AP999";
  try {
    io::write_step(tmp.file("x.step"), parts, o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("schema"), std::string::npos);
  }
  test::write_text(tmp.file("a-file"), "x");  // a file where a folder is needed
  EXPECT_THROW(io::write_step(tmp.file("a-file/x.step"), parts), IoError);
}

TEST(IoStl, MeshOfASolidIsWatertightWithTheSolidsVolume) {
  test::TempDir tmp;
  const io::Solid s = io::extrude(square_with_hole(10, 2), tilted(), 0, 3, "s");
  const core::TriangleMesh m = io::triangulate(s, {}, "s");
  const io::MeshCheck c = io::check_mesh(m);
  EXPECT_TRUE(c.watertight());
  EXPECT_TRUE(c.consistently_oriented());
  EXPECT_NEAR(c.volume_mm3, s.volume(), 1e-9 * s.volume());  // planar faces: exact
  const std::string path = tmp.file("s.stl");
  io::write_stl_binary(path, m, "s");
  std::string header;
  const core::TriangleMesh back = io::read_stl_binary(path, &header);
  EXPECT_NE(header.find("units=mm"), std::string::npos);
  const io::MeshCheck cb = io::check_mesh(back);
  EXPECT_TRUE(cb.ok());
  EXPECT_EQ(cb.triangles, c.triangles);
  EXPECT_NEAR(cb.volume_mm3, s.volume(), 1e-4 * s.volume());  // float32 coordinates
}

TEST(IoStl, CheckFindsHolesAndFlippedTriangles) {
  core::TriangleMesh tet;
  tet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  EXPECT_TRUE(io::check_mesh(tet).ok());
  EXPECT_NEAR(io::check_mesh(tet).volume_mm3, 1.0 / 6, 1e-15);
  auto open = tet;
  open.faces.pop_back();
  EXPECT_EQ(io::check_mesh(open).boundary_edges, 3);
  auto flipped = tet;
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_EQ(io::check_mesh(flipped).misoriented_edges, 3);
  io::MeshOptions bad;
  bad.linear_deflection_mm = -1;
  try {
    bad.validate();
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("linear_deflection_mm"), std::string::npos);
  }
}

TEST(IoDxf, R12RoundTripKeepsLayersColoursClosedPolylinesAndText) {
  test::TempDir tmp;
  io::DxfDocument doc;
  doc.layers = {{"CUT_OUTSIDE_T3_0", 1}, {"POCKET_D2_60", 3}, {"ENGRAVE_LABEL", 2}};
  doc.polylines.push_back({"CUT_OUTSIDE_T3_0", {{0, 0}, {10, 0}, {10, 5}, {0, 5}}, -3.0, true});
  doc.polylines.push_back({"POCKET_D2_60", {{1, 1}, {2, 1}, {2, 2}}, -2.6, true});
  doc.texts.push_back({"ENGRAVE_LABEL", {5, 2.5}, 1.5, "X001/arm-pair"});
  const std::string path = tmp.file("a.dxf");
  io::write_dxf_r12(path, doc);
  const std::string text = test::read_text(path);
  EXPECT_NE(text.find("AC1009"), std::string::npos);
  EXPECT_EQ(text.find("LWPOLYLINE"), std::string::npos);
  EXPECT_EQ(text.find("SPLINE"), std::string::npos);
  const io::DxfDocument back = io::read_dxf(path);
  EXPECT_EQ(back.insunits, 4);
  ASSERT_EQ(back.layers.size(), 3u);
  EXPECT_EQ(back.find_layer("POCKET_D2_60")->color, 3);
  ASSERT_EQ(back.polylines.size(), 2u);
  EXPECT_TRUE(back.polylines[0].closed);
  EXPECT_EQ(back.polylines[0].points.size(), 4u);
  EXPECT_DOUBLE_EQ(back.polylines[1].z, -2.6);
  EXPECT_EQ(back.polylines[1].layer, "POCKET_D2_60");
  ASSERT_EQ(back.texts.size(), 1u);
  EXPECT_EQ(back.texts[0].text, "X001/arm-pair");
}

TEST(IoDxf, UndeclaredLayerIsRejected) {
  test::TempDir tmp;
  io::DxfDocument doc;
  doc.polylines.push_back({"NOPE", {{0, 0}, {1, 0}, {1, 1}}, 0, true});
  try {
    io::write_dxf_r12(tmp.file("b.dxf"), doc);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("NOPE"), std::string::npos);
  }
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(IoCsv, QuotedCellsRoundTrip) {
  test::TempDir tmp;
  io::CsvTable t;
  t.header = {"part", "note"};
  t.add({"U000/plate-top", "a, \"b\""});
  EXPECT_THROW(t.add({"x"}), InvalidInput);
  io::write_csv(tmp.file("t.csv"), t);
  const io::CsvTable b = io::read_csv(tmp.file("t.csv"));
  EXPECT_EQ(b.header, t.header);
  ASSERT_EQ(b.rows.size(), 1u);
  EXPECT_EQ(b.rows[0], t.rows[0]);
  EXPECT_EQ(io::csv_number(1.23456, 2), "1.23");
}

}  // namespace
}  // namespace umbrella
