// Every exported file read back: STEP (OpenCASCADE), STL (closed, volume), DXF (layers, offsets,
// pocket depth), BOM/assembly map; profile validation and design-rule checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "fab_test_designs.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/parts/bom.hpp"
#include "umbrella/fab/parts/design_rules.hpp"
#include "umbrella/io/csv.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/step_writer.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella_test/run_command.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

using test::cnc_profile;
using test::fab_dome;
using test::fab_saddle;
using test::sls_profile;

TEST(FabExport, StepRoundTripHasEveryPartNamedValidWithAnalyticVolume) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.step_path = tmp.file("dome.step");
  const fab::ExportReport rep = fab::export_design(fab_dome(), sls_profile(), o);
  const fab::PartSet set = fab::build_parts(fab_dome(), sls_profile());
  const auto back = io::read_step(o.step_path);
  ASSERT_EQ(back.size(), set.parts.size());
  EXPECT_EQ(rep.parts, set.parts.size());
  EXPECT_EQ(io::step_file_length_unit(o.step_path), "millimetre");
  std::map<std::string, const fab::Part*> by_name;
  for (const auto& p : set.parts) by_name[p.name] = &p;
  std::set<std::string> seen;
  for (const auto& b : back) {
    ASSERT_TRUE(by_name.count(b.name)) << "unexpected product " << b.name;
    seen.insert(b.name);
    EXPECT_TRUE(b.solid.valid()) << b.name;
    EXPECT_EQ(b.solid.solid_count(), 1) << b.name;
    const double va = by_name[b.name]->analytic_volume();
    EXPECT_NEAR(b.solid.volume(), va, 1e-6 * va) << b.name;
    EXPECT_TRUE(b.has_color) << b.name;
  }
  EXPECT_EQ(seen.size(), set.parts.size());
}

TEST(FabExport, SplitStlFilesAreWatertightWithTheSolidsVolume) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.stl_path = tmp.file("saddle.stl");
  o.split_stl = true;
  o.spacers_stl_path = tmp.file("spacers.stl");
  fab::export_design(fab_saddle(), sls_profile(), o);
  // The solids' volumes equal the analytic ones to 1e-6 (FabSolids, FabExport.StepRoundTrip...).
  const fab::PartSet set = fab::build_parts(fab_saddle(), sls_profile());
  int files = 0;
  double spacer_volume = 0;
  for (std::size_t i = 0; i < set.parts.size(); ++i) {
    const auto& p = set.parts[i];
    const double v = p.analytic_volume();
    if (p.kind == fab::PartKind::Spacer) {
      spacer_volume += v;
      continue;
    }
    const std::string path = fab::split_stl_path(o.stl_path, p.name);
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const io::MeshCheck c = io::check_mesh(io::read_stl_binary(path));
    EXPECT_TRUE(c.watertight()) << p.name;
    EXPECT_TRUE(c.consistently_oriented()) << p.name;
    EXPECT_NEAR(c.volume_mm3, v, 0.01 * v) << p.name;
    ++files;
  }
  EXPECT_EQ(files, 2 * 32 + static_cast<int>(set.beams.size() / 2));
  const io::MeshCheck sc = io::check_mesh(io::read_stl_binary(o.spacers_stl_path));
  EXPECT_TRUE(sc.ok());
  EXPECT_NEAR(sc.volume_mm3, spacer_volume, 0.01 * spacer_volume);
}

TEST(FabExport, OnePieceStlHoldsEveryPrintedPartsVolume) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.stl_path = tmp.file("dome.stl");
  fab::export_design(fab_dome(), sls_profile(), o);
  const fab::PartSet set = fab::build_parts(fab_dome(), sls_profile());
  double v = 0;
  for (const auto& p : set.parts)
    if (p.kind != fab::PartKind::Spacer) v += p.analytic_volume();
  std::string header;
  const io::MeshCheck c = io::check_mesh(io::read_stl_binary(o.stl_path, &header));
  EXPECT_NE(header.find("units=mm"), std::string::npos);
  EXPECT_NEAR(c.volume_mm3, v, 0.01 * v);
  EXPECT_EQ(c.boundary_edges, 0);
  EXPECT_EQ(c.misoriented_edges, 0);
}

double nearest_polyline_distance(const core::Vec2& p, const std::vector<const io::DxfPolyline*>& lines) {
  double d = 1e300;
  for (const auto* l : lines)
    for (std::size_t i = 0; i < l->points.size(); ++i) {
      const core::Vec2 a = l->points[i], b = l->points[(i + 1) % l->points.size()];
      const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-300), 0.0, 1.0);
      d = std::min(d, (a + t * (b - a) - p).norm());
    }
  return d;
}

double signed_area(const io::DxfPolyline& l) {
  return io::signed_area(io::Polygon2{l.points});
}

TEST(FabExport, DxfSheetsHaveClosedOrientedOutlinesToolOffsetAndPocketDepth) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.dxf_dir = tmp.file("sheets");
  const auto& prof = cnc_profile();
  const fab::ExportReport rep = fab::export_design(fab_dome(), prof, o);
  const fab::PartSet set = fab::build_parts(fab_dome(), prof);
  ASSERT_FALSE(rep.toolpaths.sheets.empty());
  const double r = 0.5 * prof.tool.diameter_mm;
  std::size_t outlines = 0, pockets = 0;
  std::set<std::string> files;
  for (const auto& sheet : rep.toolpaths.sheets) {
    files.insert(std::filesystem::path(sheet.file).filename().string());
    const io::DxfDocument doc = io::read_dxf(sheet.file);
    EXPECT_EQ(doc.insunits, 4);
    const std::string T = sheet.thickness_mm == 3.0 ? "3_0" : "6_0";
    std::set<int> colours;
    for (const auto& l : doc.layers)
      EXPECT_TRUE(colours.insert(l.color).second) << "colour reused by " << l.name;
    ASSERT_NE(doc.find_layer("CUT_OUTSIDE_T" + T), nullptr);
    ASSERT_NE(doc.find_layer("TOOLPATH_OUTSIDE_T" + T), nullptr);
    ASSERT_NE(doc.find_layer("ENGRAVE_LABEL"), nullptr);
    std::vector<const io::DxfPolyline*> outside, inside;
    for (const auto& l : doc.polylines) {
      EXPECT_TRUE(l.closed) << l.layer;
      if (l.layer == "CUT_OUTSIDE_T" + T) {
        EXPECT_GT(signed_area(l), 0) << "outer contours counter-clockwise";
        outside.push_back(&l);
      }
      if (l.layer == "CUT_INSIDE_T" + T) {
        EXPECT_LT(signed_area(l), 0) << "holes clockwise";
        inside.push_back(&l);
      }
      if (l.layer.rfind("POCKET_", 0) == 0) {
        EXPECT_EQ(l.layer, "POCKET_D2_60");
        EXPECT_NEAR(l.z, -2.6, 1e-9);
        ++pockets;
      }
    }
    outlines += outside.size();
    EXPECT_EQ(doc.texts.size(), outside.size());
    // Tool-centre paths lie exactly one tool radius from the part geometry.
    for (const auto& l : doc.polylines) {
      if (l.layer == "TOOLPATH_OUTSIDE_T" + T) {
        for (const auto& p : l.points) EXPECT_NEAR(nearest_polyline_distance(p, outside), r, 2e-3);
      }
      if (l.layer == "TOOLPATH_INSIDE_T" + T) {
        for (const auto& p : l.points) EXPECT_NEAR(nearest_polyline_distance(p, inside), r, 2e-3);
      }
    }
  }
  EXPECT_TRUE(files.count("PP-T3.0-sheet01.dxf"));
  EXPECT_TRUE(files.count("PMMA-T6.0-sheet01.dxf"));
  EXPECT_EQ(outlines, 48u + 74u);  // arm pairs and plates; spacers are printed
  EXPECT_EQ(pockets, 48u);         // one X flexure per arm pair
}

TEST(FabExport, DxfNeedsACncProfile) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.dxf_dir = tmp.file("sheets");
  try {
    fab::export_design(fab_saddle(), sls_profile(), o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("cnc profile"), std::string::npos) << e.what();
  }
}

TEST(FabExport, BomCountsPartsSpacersAndMapsEveryBeam) {
  test::TempDir tmp;
  const auto& d = fab_dome();
  const fab::PartSet set = fab::build_parts(d, cnc_profile());
  const auto files = fab::write_bom(tmp.file("bom.csv"), set, cnc_profile());
  ASSERT_EQ(files.size(), 3u);
  const io::CsvTable bom = io::read_csv(tmp.file("bom.csv"));
  EXPECT_EQ(bom.rows.size(), set.parts.size());
  EXPECT_EQ(bom.header[0], "part");
  const io::CsvTable asmb = io::read_csv(tmp.file("bom-assembly.csv"));
  ASSERT_EQ(asmb.rows.size(), 96u);
  for (const auto& row : asmb.rows) EXPECT_NE(row[3], row[5]) << row[0] << ": a beam joins two umbrellas";
  const nlohmann::json j = io::read_json(tmp.file("bom.json"));
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["part_counts"]["arm-pair"], 48);
  EXPECT_EQ(j["part_counts"]["plate-top"], 37);
  EXPECT_EQ(j["spacer_heights"].size(), 37u);
  EXPECT_NEAR(j["spacer_heights"][0]["height_mm"].get<double>(), d.params.target_spacing() - 6.0, 1e-9);
  EXPECT_GT(j["part_area_mm2_by_sheet_material"]["PP-T3.0"].get<double>(), 0);
  EXPECT_GT(j["part_area_mm2_by_sheet_material"]["PMMA-T6.0"].get<double>(), 0);
}

fab::ProcessProfile profile_with(const std::string& base, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = io::read_json(fab::builtin_profile_dir() + "/" + base + ".json");
  edit(j);
  return fab::profile_from_json(j, "edited.json");
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

TEST(FabProfiles, ShippedProfilesLoadWithTheirDocumentedValues) {
  const auto& s = sls_profile();
  EXPECT_EQ(s.process, fab::Process::Sls);
  EXPECT_DOUBLE_EQ(s.hinge_thickness_mm, 0.4);
  const auto& c = cnc_profile();
  EXPECT_EQ(c.process, fab::Process::Cnc);
  EXPECT_DOUBLE_EQ(c.arm_thickness_mm, 3.0);
  EXPECT_DOUBLE_EQ(c.plate_thickness_mm, 6.0);
  EXPECT_DOUBLE_EQ(c.arm_thickness_mm - c.hinge_thickness_mm, 2.6);  // milled depth (paper 6.1)
  EXPECT_EQ(c.plate_material.name, "PMMA");
  // Round trip through JSON.
  const auto back = fab::profile_from_json(fab::profile_to_json(c), "round-trip");
  EXPECT_DOUBLE_EQ(back.tool.diameter_mm, c.tool.diameter_mm);
  EXPECT_EQ(back.tabs.count, c.tabs.count);
}

TEST(FabProfiles, InvalidProfilesNameTheBadField) {
  EXPECT_NE(error_of([] {
              profile_with("cnc-pp-pmma", [](auto& j) { j["plate_thickness_mm"] = -6.0; });
            }).find("edited.json: plate_thickness_mm: must be > 0 (got -6)"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              profile_with("cnc-pp-pmma", [](auto& j) { j["hinge_thickness_mm"] = 3.5; });
            }).find("hinge_thickness_mm: flexure (3.5 mm) must be thinner than the arm"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              profile_with("sls-pa12", [](auto& j) { j["hinge_thickness"] = 0.4; });
            }).find("edited.json: hinge_thickness: unknown field"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              profile_with("cnc-pp-pmma", [](auto& j) { j["tool"]["diameter_mm"] = "2"; });
            }).find("tool.diameter_mm: expected a number"),
            std::string::npos);
  // Design-dependent checks: the SLS flexure against the design's 3 mm arms, the tool against slots.
  const auto thick = profile_with("sls-pa12", [](auto& j) { j["hinge_thickness_mm"] = 3.0; });
  EXPECT_NE(error_of([&] { fab::build_parts(fab_saddle(), thick); }).find("hinge_thickness_mm"),
            std::string::npos);
  const auto wide = profile_with("cnc-pp-pmma", [](auto& j) { j["tool"]["diameter_mm"] = 3.175; });
  EXPECT_NE(error_of([&] {
              fab::build_parts(fab_saddle(), wide);
            }).find("tool.diameter_mm: tool (3.175 mm) is wider than the narrowest slot"),
            std::string::npos);
  const auto sheet = profile_with("cnc-pp-pmma", [](auto& j) { j["arm_thickness_mm"] = 4.0; });
  EXPECT_NE(error_of([&] { fab::build_parts(fab_saddle(), sheet); }).find("arm_thickness_mm: 4 mm sheet"),
            std::string::npos);
  EXPECT_NE(error_of([] { fab::load_profile("laser-mdf"); }).find("unknown profile 'laser-mdf'"),
            std::string::npos);
}

TEST(FabDesignRules, ShippedSlsProfilePassesOnTheDome) {
  const fab::PartSet set = fab::build_parts(fab_dome(), sls_profile());
  const fab::DesignRuleReport r = fab::check_design_rules(set, sls_profile());
  EXPECT_EQ(r.failures(), 0);
  std::map<std::string, int> rules;
  for (const auto& c : r.checks) ++rules[c.rule];
  EXPECT_EQ(rules["min_wall"], static_cast<int>(set.parts.size()));
  EXPECT_EQ(rules["living_hinge"], 48);
  EXPECT_GT(rules["clearance"], 74);  // every plate has passing beams
  for (const auto& c : r.checks)
    if (c.rule == "clearance") {
      EXPECT_GE(c.measured_mm, 0.8 - 1e-6) << c.part << " vs " << c.against;
    }
}

TEST(FabDesignRules, ThickHingeAndTightClearanceFailWithTheMeasuredValue) {
  const auto bad = profile_with("sls-pa12", [](auto& j) {
    j["hinge_thickness_mm"] = 0.7;
    j["clearance_mm"] = 0.3;
  });
  const fab::DesignRuleReport r = fab::check_design_rules(fab::build_parts(fab_saddle(), bad), bad);
  bool hinge = false, clear = false;
  for (const auto& c : r.checks) {
    if (c.rule == "living_hinge" && !c.pass) {
      hinge = true;
      EXPECT_NEAR(c.measured_mm, 0.7, 1e-9);
    }
    if (c.rule == "clearance" && !c.pass) {
      clear = true;
      EXPECT_NEAR(c.measured_mm, 0.3, 0.05);
    }
  }
  EXPECT_TRUE(hinge);
  EXPECT_TRUE(clear);
}

int run(const std::string& cmd, std::string* out) {
  return test::run_command(cmd, out);
}

TEST(FabCli, ExportWritesFilesAndKeepsOcctQuiet) {
  test::TempDir tmp;
  const std::string design = tmp.file("saddle.json");
  core::write_design(fab_saddle(), design);
  std::string out;
  const int rc =
      run(std::string(UMBRELLA_CLI) + " export " + design + " --process cnc-pp-pmma --dxf-dir " +
              tmp.file("sheets") + " --bom " + tmp.file("bom.csv") + " --step " + tmp.file("s.step"),
          &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(std::filesystem::exists(tmp.file("s.step")));
  EXPECT_TRUE(std::filesystem::exists(tmp.file("bom-assembly.csv")));
  EXPECT_TRUE(std::filesystem::exists(tmp.file("sheets/PP-T3.0-sheet01.dxf")));
  EXPECT_EQ(out.find("*******"), std::string::npos) << "OCCT statistics leaked:\n" << out;
  EXPECT_EQ(out.find("Step File"), std::string::npos) << out;
  const int bad = run(std::string(UMBRELLA_CLI) + " export " + design + " --process " +
                          tmp.file("nope.json") + " --bom " + tmp.file("b.csv"),
                      &out);
  EXPECT_EQ(bad, 2) << out;
  EXPECT_NE(out.find("nope.json"), std::string::npos) << out;
}

}  // namespace
}  // namespace umbrella
