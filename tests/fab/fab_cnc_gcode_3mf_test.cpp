// The export's DXF R2000 sheets (same geometry as R12, read back by dxflib too), G-code parsed
// back (depth bounds, pocket depth, final pass on the DXF toolpath, tabs over the TABS layer) and
// 3MF read back with lib3mf against the STL.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cnc_file_checks.hpp"
#include "fab_test_designs.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/cnc/gcode.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/io/threemf.hpp"
#include "umbrella_test/dxflib_reader.hpp"
#include "umbrella_test/run_command.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

using core::Vec2;
using test::cnc_profile;
using test::fab_dome;
using test::fab_saddle;
using test::sls_profile;

using test::distance_to_closed;
using test::GcodeMove;
using test::GcodeProgram;
using test::inside;
using test::parse_gcode;

std::string toolpath_layer(const std::string& op, const std::string& T) {
  if (op == "pocket") return "TOOLPATH_POCKET_D2_60";
  return (op == "inside" ? "TOOLPATH_INSIDE_T" : "TOOLPATH_OUTSIDE_T") + T;
}

TEST(FabGcode, ProgramsFollowTheDxfToolpathsWithinTheDepthLimitsAndLiftOverTabs) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.dxf_dir = tmp.file("sheets");
  o.gcode_dir = tmp.file("nc");
  const auto& prof = cnc_profile();
  const fab::ExportReport rep = fab::export_design(fab_dome(), prof, o);
  ASSERT_EQ(rep.toolpaths.sheets.size(), 2u);
  const double breakthrough = prof.gcode.breakthrough_mm;
  ASSERT_GT(breakthrough, 0);
  int outside_total = 0;
  for (const auto& sheet : rep.toolpaths.sheets) {
    SCOPED_TRACE(sheet.gcode_file);
    ASSERT_EQ(std::filesystem::path(sheet.gcode_file).stem(), std::filesystem::path(sheet.file).stem());
    const double T = sheet.thickness_mm, floor_z = -(T + breakthrough), tab_z = -(T - prof.tabs.height_mm);
    const std::string Ts = T == 3.0 ? "3_0" : "6_0";
    const io::DxfDocument dxf = io::read_dxf(sheet.file);
    const GcodeProgram g = parse_gcode(sheet.gcode_file);
    test::expect_clean_program(g);
    EXPECT_NE(std::find(g.lines.begin(), g.lines.end(), "G21 G90"), g.lines.end());
    EXPECT_NE(std::find(g.lines.begin(), g.lines.end(), "M3 S18000"), g.lines.end());
    ASSERT_GE(g.lines.size(), 2u);
    EXPECT_EQ(g.lines[g.lines.size() - 2], "M5");
    EXPECT_EQ(g.lines.back(), "M30");
    EXPECT_NE(g.comments[1].find("dialect grbl; units mm"), std::string::npos) << g.comments[1];
    // Every move at or above the through-cut floor, and the floor reached.
    double lowest = 1e300;
    for (const auto& m : g.moves) lowest = std::min(lowest, m.z);
    EXPECT_NEAR(lowest, floor_z, 1e-9);
    for (const auto& m : g.moves) EXPECT_GE(m.z, floor_z - 1e-9);
    for (const auto& m : g.moves)
      if (m.rapid && m.has_xy) {
        EXPECT_NEAR(m.z, prof.gcode.safe_z_mm, 1e-9) << "rapid XY below safe Z";
      }

    std::map<std::string, int> dxf_count, nc_count;
    for (const auto& l : dxf.polylines) ++dxf_count[l.layer];
    std::vector<std::vector<Vec2>> tabs;
    for (const auto& l : dxf.polylines)
      if (l.layer == "TABS_H1_0") tabs.push_back(l.points);
    auto rank = [](const std::string& op) { return op == "pocket" ? 0 : op == "inside" ? 1 : 2; };
    int previous_rank = 0;
    for (const auto& c : g.contours) {
      SCOPED_TRACE(c.op + " " + c.part);
      ASSERT_TRUE(c.op == "pocket" || c.op == "inside" || c.op == "outside");
      EXPECT_GE(rank(c.op), previous_rank) << "pockets, then inside, then outside contours";
      previous_rank = rank(c.op);
      const std::string layer = toolpath_layer(c.op, Ts);
      ++nc_count[layer];
      double deepest = 1e300;
      for (const auto& m : c.moves) deepest = std::min(deepest, m.z);
      EXPECT_NEAR(deepest, c.op == "pocket" ? -2.6 : floor_z, 1e-9);
      // The final pass starts with the move down to the deepest Z and ends at the retract.
      std::size_t k = 0;
      while (k < c.moves.size() && !(c.moves[k].has_z && std::abs(c.moves[k].z - deepest) < 1e-12)) ++k;
      ASSERT_LT(k, c.moves.size());
      std::vector<Vec2> pass{Vec2(c.moves[k].x, c.moves[k].y)};
      int lifts_final = 0;
      for (std::size_t j = k + 1; j < c.moves.size() && !c.moves[j].rapid; ++j) {
        const GcodeMove& m = c.moves[j];
        if (m.has_xy) {
          const Vec2 a = pass.back(), b(m.x, m.y);
          if (std::abs(m.z - tab_z) < 1e-9) {
            // Over a tab: the segment's middle lies on a TABS_H rectangle of the DXF.
            bool on_tab = false;
            for (const auto& t : tabs) on_tab = on_tab || inside(0.5 * (a + b), t);
            EXPECT_TRUE(on_tab) << "lift at " << a.transpose() << " not over a DXF tab";
          } else {
            EXPECT_NEAR(m.z, deepest, 1e-12);
          }
          pass.push_back(b);
        }
        if (m.has_z && !m.has_xy && m.z > c.moves[j - 1].z) ++lifts_final;
      }
      // Lifts over all passes: only on the passes below the tab top.
      int lifts_all = 0;
      for (std::size_t j = 1; j < c.moves.size(); ++j)
        if (!c.moves[j].rapid && c.moves[j].has_z && c.moves[j].z > c.moves[j - 1].z) ++lifts_all;
      if (c.op == "outside" && prof.tabs.enabled) {
        const int n = static_cast<int>(std::ceil(-floor_z / prof.tool.step_down_mm - 1e-9));
        int below = 0;
        for (int p = 1; p <= n; ++p) below += floor_z * p / n < tab_z;
        EXPECT_EQ(lifts_final, prof.tabs.count);
        EXPECT_EQ(lifts_all, prof.tabs.count * below);
        ++outside_total;
      } else {
        EXPECT_EQ(lifts_all, 0);
      }
      // The final pass's XY path is the DXF tool-centre polyline (both ways within 1e-3 mm).
      const io::DxfPolyline* match =
          test::matching_polyline(pass, dxf, [&](const std::string& l) { return l == layer; });
      EXPECT_NE(match, nullptr) << "final pass matches no " << layer << " polyline";
      EXPECT_LT((pass.back() - pass.front()).norm(), 1e-9) << "the pass closes the contour";
    }
    // One G-code contour per DXF toolpath polyline.
    for (const auto& [layer, n] : nc_count) EXPECT_EQ(n, dxf_count[layer]) << layer;
    EXPECT_EQ(nc_count["TOOLPATH_OUTSIDE_T" + Ts], dxf_count["TOOLPATH_OUTSIDE_T" + Ts]);
  }
  EXPECT_EQ(outside_total, 48 + 74);
  EXPECT_EQ(rep.toolpaths.gcode_tab_lifts, outside_total * prof.tabs.count * 2);
  EXPECT_EQ(rep.toolpaths.gcode_skipped_back_pockets, 0);
}

TEST(FabGcode, LinuxCncWithoutTabsAndWithoutDxf) {
  test::TempDir tmp;
  fab::ProcessProfile prof = cnc_profile();
  prof.tabs.enabled = false;
  prof.gcode.breakthrough_mm = 0;
  fab::ExportOptions o;
  o.gcode_dir = tmp.file("nc");
  o.gcode_dialect = fab::GcodeDialect::LinuxCnc;
  const fab::ExportReport rep = fab::export_design(fab_saddle(), prof, o);
  ASSERT_FALSE(rep.toolpaths.sheets.empty());
  EXPECT_FALSE(std::filesystem::exists(tmp.file("sheets")));
  for (const auto& sheet : rep.toolpaths.sheets) {
    SCOPED_TRACE(sheet.gcode_file);
    EXPECT_TRUE(sheet.file.empty());
    const GcodeProgram g = parse_gcode(sheet.gcode_file);
    test::expect_clean_program(g);
    EXPECT_NE(std::find(g.lines.begin(), g.lines.end(), "G21 G90 G17 G40 G49 G80 G64 P0.01"), g.lines.end());
    EXPECT_EQ(g.lines.back(), "M2");
    double lowest = 1e300;
    for (const auto& m : g.moves) lowest = std::min(lowest, m.z);
    EXPECT_NEAR(lowest, -sheet.thickness_mm, 1e-9);
    for (std::size_t j = 1; j < g.moves.size(); ++j)
      if (!g.moves[j].rapid) {
        EXPECT_LE(g.moves[j].z, g.moves[j - 1].z + 1e-12) << "no lifts without tabs";
      }
  }
  EXPECT_EQ(rep.toolpaths.gcode_tab_lifts, 0);
  EXPECT_THROW(fab::parse_gcode_dialect("fanuc"), InvalidInput);
  EXPECT_EQ(fab::parse_gcode_dialect("LinuxCNC"), fab::GcodeDialect::LinuxCnc);
}

TEST(FabGcode, NeedsACncProfile) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.gcode_dir = tmp.file("nc");
  try {
    fab::export_design(fab_saddle(), sls_profile(), o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("--gcode"), std::string::npos) << e.what();
  }
}

TEST(FabProfiles, GcodeFieldsAreValidatedByName) {
  const nlohmann::json base = fab::profile_to_json(cnc_profile());
  EXPECT_EQ(base["gcode"]["safe_z_mm"], 5.0);
  EXPECT_EQ(base["gcode"]["breakthrough_mm"], 0.2);
  const std::vector<std::pair<std::string, double>> bad = {
      {"safe_z_mm", 0.0}, {"breakthrough_mm", 1.5}, {"breakthrough_mm", -0.1}, {"spindle_dwell_s", -1}};
  for (const auto& [key, value] : bad) {
    nlohmann::json j = base;
    j["gcode"][key] = value;
    try {
      fab::profile_from_json(j, "p.json");
      FAIL() << key;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("gcode." + key), std::string::npos) << e.what();
    }
  }
  nlohmann::json j = base;
  j["gcode"]["safe_z"] = 5;
  try {
    fab::profile_from_json(j, "p.json");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("gcode.safe_z: unknown field"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------------------------------------

TEST(FabExport, DxfR2000SheetsHoldTheR12GeometryAndDxflibReadsThem) {
  test::TempDir tmp;
  fab::ExportOptions a, b;
  a.dxf_dir = tmp.file("r12");
  b.dxf_dir = tmp.file("r2000");
  b.dxf_version = io::DxfVersion::R2000;
  const auto& prof = cnc_profile();
  const fab::ExportReport ra = fab::export_design(fab_dome(), prof, a),
                          rb = fab::export_design(fab_dome(), prof, b);
  ASSERT_EQ(ra.toolpaths.sheets.size(), rb.toolpaths.sheets.size());
  for (std::size_t s = 0; s < ra.toolpaths.sheets.size(); ++s) {
    const io::DxfDocument r12 = io::read_dxf(ra.toolpaths.sheets[s].file);
    const io::DxfDocument r2000 = io::read_dxf(rb.toolpaths.sheets[s].file);
    const io::DxfDocument lib = test::read_dxf_with_dxflib(rb.toolpaths.sheets[s].file);
    SCOPED_TRACE(rb.toolpaths.sheets[s].file);
    EXPECT_EQ(r12.acadver, "AC1009");
    EXPECT_EQ(r2000.acadver, "AC1015");
    EXPECT_EQ(lib.acadver, "AC1015");
    EXPECT_EQ(r2000.insunits, 4);
    EXPECT_EQ(lib.insunits, 4);
    ASSERT_EQ(r2000.layers.size(), r12.layers.size() + 1);  // + layer 0
    for (const auto& l : r12.layers) {
      ASSERT_NE(r2000.find_layer(l.name), nullptr) << l.name;
      EXPECT_EQ(r2000.find_layer(l.name)->color, l.color) << l.name;
      ASSERT_NE(lib.find_layer(l.name), nullptr) << l.name;
      EXPECT_EQ(lib.find_layer(l.name)->color, l.color) << l.name;
    }
    for (const io::DxfDocument* d : {&r2000, &lib}) {
      ASSERT_EQ(d->polylines.size(), r12.polylines.size());
      for (std::size_t i = 0; i < r12.polylines.size(); ++i) {
        const auto &p = r12.polylines[i], &q = d->polylines[i];
        ASSERT_EQ(p.layer, q.layer);
        EXPECT_TRUE(q.closed) << q.layer;
        EXPECT_NEAR(p.z, q.z, 1e-9) << q.layer;
        ASSERT_EQ(p.points.size(), q.points.size()) << q.layer;
        for (std::size_t k = 0; k < p.points.size(); ++k) EXPECT_LT((p.points[k] - q.points[k]).norm(), 1e-9);
      }
      EXPECT_EQ(d->texts.size(), r12.texts.size());
    }
  }
}

TEST(FabExport, ThreeMfHoldsTheStlTrianglesInMillimetres) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.stl_path = tmp.file("dome.stl");
  o.threemf_path = tmp.file("dome.3mf");
  const fab::ExportReport rep = fab::export_design(fab_dome(), sls_profile(), o);
  const core::TriangleMesh stl = io::read_stl_binary(o.stl_path);
  const io::ThreeMfModel m = io::read_3mf(o.threemf_path);
  EXPECT_EQ(m.unit, "millimeter");
  ASSERT_EQ(m.objects.size(), 1u);
  EXPECT_EQ(m.build_items, 1);
  EXPECT_EQ(m.objects[0].name, fab_dome().name);
  const core::TriangleMesh& mesh = m.objects[0].mesh;
  ASSERT_EQ(mesh.faces.size(), stl.faces.size());
  EXPECT_EQ(static_cast<int>(mesh.faces.size()), rep.stl_triangles);
  // Both files hold 32-bit floats, but lib3mf 1.8 prints x·10⁶ computed in single precision:
  // beyond |x| ≈ 17 mm its 6 decimals carry up to 2⁻²⁴·|x| of error, so the bound is
  // 1e-6 + 2⁻²³·|x| (7.6e-6 mm measured at ~100 mm), not 1e-6.
  double worst = 0, worst_excess = -1;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const core::Vec3 &a = mesh.vertices[mesh.faces[f][k]], &b = stl.vertices[stl.faces[f][k]];
      for (int c = 0; c < 3; ++c) {
        const double e = std::abs(a[c] - b[c]);
        worst = std::max(worst, e);
        worst_excess = std::max(worst_excess, e - (1e-6 + std::ldexp(std::abs(b[c]), -23)));
      }
    }
  EXPECT_LE(worst_excess, 0) << "worst vertex difference " << worst << " mm";
  EXPECT_LE(worst, 2e-5);
  const io::MeshCheck c = io::check_mesh(mesh), cs = io::check_mesh(stl);
  EXPECT_TRUE(c.watertight());
  EXPECT_TRUE(c.consistently_oriented());
  EXPECT_NEAR(c.volume_mm3, cs.volume_mm3, 1e-6 * cs.volume_mm3);
}

TEST(FabExport, ThreeMfWithSplitHasOneNamedClosedObjectPerPart) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.threemf_path = tmp.file("saddle.3mf");
  o.split_stl = true;
  const fab::ExportReport rep = fab::export_design(fab_saddle(), sls_profile(), o);
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"saddle.3mf"});
  const fab::PartSet set = fab::build_parts(fab_saddle(), sls_profile());
  std::vector<std::string> names;
  for (const auto& p : set.parts)
    if (p.kind != fab::PartKind::Spacer) names.push_back(p.name);
  const io::ThreeMfModel m = io::read_3mf(o.threemf_path);
  EXPECT_EQ(m.unit, "millimeter");
  ASSERT_EQ(m.objects.size(), names.size());
  EXPECT_EQ(m.build_items, static_cast<int>(names.size()));
  int triangles = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(m.objects[i].name, names[i]);
    EXPECT_TRUE(io::check_mesh(m.objects[i].mesh).ok()) << names[i];
    const double v = set.find(names[i])->analytic_volume();
    EXPECT_NEAR(io::check_mesh(m.objects[i].mesh).volume_mm3, v, 0.01 * v) << names[i];
    triangles += static_cast<int>(m.objects[i].mesh.faces.size());
  }
  EXPECT_EQ(triangles, rep.stl_triangles);
}

int run(const std::string& cmd, std::string* out) {
  return test::run_command(cmd, out);
}

TEST(FabCli, ExportWritesR2000GcodeAnd3mf) {
  test::TempDir tmp;
  const std::string design = tmp.file("saddle.json");
  core::write_design(fab_saddle(), design);
  std::string out;
  int rc = run(std::string(UMBRELLA_CLI) + " export " + design + " --process cnc-pp-pmma --dxf-dir " +
                   tmp.file("sheets") + " --dxf-version r2000 --gcode " + tmp.file("nc") +
                   " --gcode-dialect linuxcnc --3mf " + tmp.file("parts.3mf") + " --split",
               &out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(io::read_dxf(tmp.file("sheets/PP-T3.0-sheet01.dxf")).acadver, "AC1015");
  EXPECT_NE(test::read_text(tmp.file("nc/PP-T3.0-sheet01.nc")).find("G64 P0.01"), std::string::npos);
  EXPECT_EQ(io::read_3mf(tmp.file("parts.3mf")).unit, "millimeter");
  rc = run(std::string(UMBRELLA_CLI) + " export " + design + " --process cnc-pp-pmma --gcode " +
               tmp.file("g") + " --gcode-dialect fanuc",
           &out);
  EXPECT_NE(rc, 0) << out;
  EXPECT_NE(out.find("gcode-dialect"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("g")));
}

}  // namespace
}  // namespace umbrella
