// Issue 19, "files a shop can use unchanged": every DXF sheet that `export` and `layout` write for
// the bundled dome and saddle (R12 and R2000; the shipped CNC profile and one that also mills the
// T-hinge pockets) is parsed back and checked by check_cnc_sheet (labels inside their part and a
// tool radius clear of edges, holes, pockets and tabs; no repeated points; simple, oriented
// contours; R12 layer names), and every nested sheet's G-code program is parsed back against the
// sheet's DXF toolpaths.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "cnc_file_checks.hpp"
#include "fab_test_designs.hpp"
#include "umbrella/fab/cnc/toolpaths.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

// The shipped profile and one that mills the T-hinge pockets too (POCKET_BACK layers: more to
// keep labels clear of).
std::vector<std::pair<std::string, fab::ProcessProfile>> cnc_profiles() {
  fab::ProcessProfile t = test::cnc_profile();
  t.t_hinge_pockets = true;
  t.name = "cnc-pp-pmma+t-pockets";
  return {{"cnc-pp-pmma", test::cnc_profile()}, {"t-pockets", t}};
}

std::vector<std::pair<std::string, const core::Design*>> designs() {
  return {{"dome", &test::fab_dome()}, {"saddle", &test::fab_saddle()}};
}

TEST(FabShopFiles, ExportSheetsInBothVersionsAreShopReady) {
  for (const auto& [dname, design] : designs())
    for (const auto& [pname, prof] : cnc_profiles()) {
      SCOPED_TRACE(dname + ", " + pname);
      const fab::PartSet parts = fab::build_parts(*design, prof);
      int flat = 0;
      for (const auto& p : parts.parts) flat += p.kind != fab::PartKind::Spacer;
      for (io::DxfVersion v : {io::DxfVersion::R12, io::DxfVersion::R2000}) {
        test::TempDir tmp;
        fab::CncOutputOptions out;
        out.dxf_dir = tmp.file("sheets");
        out.dxf_version = v;
        const fab::ToolpathReport rep = fab::write_cnc_sheets(parts, prof, out);
        int labels = 0, outlines = 0;
        for (const auto& s : rep.sheets) {
          const test::SheetCheck c = test::check_cnc_sheet(s.file, 0.5 * prof.tool.diameter_mm);
          labels += c.labels;
          outlines += c.outlines;
        }
        EXPECT_EQ(outlines, flat);
        EXPECT_EQ(labels, flat) << "every part of these designs has room for its label";
      }
    }
}

TEST(FabShopFiles, LayoutSheetsAreShopReadyAndEachHasItsProgram) {
  for (const auto& [dname, design] : designs())
    for (const auto& [pname, prof] : cnc_profiles()) {
      SCOPED_TRACE(dname + ", " + pname);
      const fab::PartSet parts = fab::build_parts(*design, prof);
      fab::LayoutOptions opt;
      opt.accuracy = 0.1;  // a quick nest: these checks hold for any placement
      fab::LayoutReport L = fab::nest_cnc_sheets(parts, prof, opt);
      test::TempDir tmp;
      const fab::GcodeReport g = fab::write_layout_gcode(parts, prof, L, tmp.file("nc"));
      fab::write_layout(parts, prof, L, tmp.file("sheets"));
      EXPECT_GT(g.contours, 0);
      int labels = 0;
      for (const auto& S : L.sheets) {
        SCOPED_TRACE(S.dxf);
        const test::SheetCheck c = test::check_cnc_sheet(S.dxf, L.tool_radius_mm);
        EXPECT_EQ(c.outlines, static_cast<int>(S.parts.size()));
        labels += c.labels;
        ASSERT_TRUE(std::filesystem::exists(S.gcode));
        EXPECT_EQ(std::filesystem::path(S.gcode).stem(), std::filesystem::path(S.dxf).stem());
        const test::GcodeProgram p = test::parse_gcode(S.gcode);
        test::expect_clean_program(p);
        test::expect_program_follows_dxf(p, io::read_dxf(S.dxf),
                                         -(S.thickness_mm + prof.gcode.breakthrough_mm));
      }
      EXPECT_EQ(labels, static_cast<int>(L.placed.size()));
    }
}

TEST(FabShopFiles, LabelsTurnWithTheirPartAndNeverReadUpsideDown) {
  const fab::PartSet parts = fab::build_parts(test::fab_dome(), test::cnc_profile());
  const fab::Part* arm = nullptr;
  for (const auto& p : parts.parts)
    if (p.kind == fab::PartKind::ArmPair) arm = &p;
  ASSERT_NE(arm, nullptr);
  ASSERT_TRUE(arm->label.placed());
  for (double rot : {0.0, 90.0, 180.0, 270.0, 33.0})
    for (bool mirrored : {false, true}) {
      const fab::PartLabel l = fab::placed_label(arm->label, mirrored, rot, core::Vec2(100, 50));
      EXPECT_GE(l.direction.x(), -1e-12) << rot;
      // The box covers the turned local box (same centre, same two axes).
      const double a = rot * 3.14159265358979323846 / 180;
      const core::Vec2 c0(mirrored ? -arm->label.centre.x() : arm->label.centre.x(), arm->label.centre.y());
      const core::Vec2 c(std::cos(a) * c0.x() - std::sin(a) * c0.y() + 100,
                         std::sin(a) * c0.x() + std::cos(a) * c0.y() + 50);
      EXPECT_LT((l.centre - c).norm(), 1e-9);
      EXPECT_EQ(l.text, arm->label.text);
    }
  EXPECT_EQ(fab::abbreviated_label("U000/plate-bottom"), "U000B");
  EXPECT_EQ(fab::abbreviated_label("U012/plate-top"), "U012T");
  EXPECT_EQ(fab::abbreviated_label("X034/arm-pair"), "X034");
}

TEST(FabShopFiles, LabelThatFitsNowhereIsLeftOut) {
  // A 3 x 3 mm part: no 1 mm text fits 1.5 mm clear of its edges.
  fab::Part p;
  p.name = "U000/plate-top";
  p.outline.outer.points = {{0, 0}, {3, 0}, {3, 3}, {0, 3}};
  EXPECT_FALSE(fab::place_label(p, 1.5).placed());
  // A long strip takes the abbreviation once the full name no longer fits.
  p.outline.outer.points = {{0, 0}, {12, 0}, {12, 5}, {0, 5}};
  const fab::PartLabel l = fab::place_label(p, 1.0);
  ASSERT_TRUE(l.placed());
  EXPECT_EQ(l.text, "U000T");
}

}  // namespace
}  // namespace umbrella
