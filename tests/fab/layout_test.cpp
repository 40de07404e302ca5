// CNC stock-sheet nesting (issue #7): overlap/spacing/containment checked here independently of
// the library's validator, a shelf-packing baseline, determinism, error naming, file parse-back.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fab_test_designs.hpp"
#include "layout_test_geometry.hpp"
#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella_test/run_command.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

using core::Vec2;
using test::Box2;
using test::box_of;
using test::polygon_distance;

const fab::PartSet& dome_parts() {
  static const fab::PartSet s = fab::build_parts(test::fab_dome(), test::cnc_profile());
  return s;
}
const fab::PartSet& saddle_parts() {
  static const fab::PartSet s = fab::build_parts(test::fab_saddle(), test::cnc_profile());
  return s;
}
fab::LayoutOptions sheet_options() {
  fab::LayoutOptions o;
  // Small sheets: several per material, so sheet counts compare, and nesting stays fast.
  o.sheet_width_mm = 300;
  o.sheet_height_mm = 200;
  return o;
}
struct Nested {
  fab::LayoutReport report;
  double seconds = 0;
};
const Nested& dome_layout() {
  static const Nested n = [] {
    const auto t0 = std::chrono::steady_clock::now();
    Nested r{fab::nest_cnc_sheets(dome_parts(), test::cnc_profile(), sheet_options()), 0};
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }();
  return n;
}

// Checks a layout without the library's validator: returns the smallest footprint distance
// found between parts of one sheet (pairs whose boxes are farther than the spacing are skipped).
double check_layout_independently(const fab::PartSet& set, const fab::LayoutReport& L) {
  std::map<std::string, int> count;
  for (const auto& pp : L.placed) ++count[pp.part];
  int flat = 0;
  for (const auto& p : set.parts) {
    if (p.kind == fab::PartKind::Spacer) continue;
    ++flat;
    EXPECT_EQ(count[p.name], 1) << p.name;
  }
  EXPECT_EQ(static_cast<int>(L.placed.size()), flat);
  std::vector<io::Polygon2> fps;
  std::vector<Box2> boxes;
  for (const auto& pp : L.placed) {
    fps.push_back(fab::placed_footprint(*set.find(pp.part), pp, L.tool_radius_mm));
    boxes.push_back(box_of(fps.back()));
    const Box2& b = boxes.back();
    EXPECT_GE(b.x0, L.margin_mm - 1e-3) << pp.part;
    EXPECT_GE(b.y0, L.margin_mm - 1e-3) << pp.part;
    EXPECT_LE(b.x1, L.sheet_width_mm - L.margin_mm + 1e-3) << pp.part;
    EXPECT_LE(b.y1, L.sheet_height_mm - L.margin_mm + 1e-3) << pp.part;
  }
  double dmin = 1e300;
  for (std::size_t i = 0; i < fps.size(); ++i)
    for (std::size_t j = i + 1; j < fps.size(); ++j) {
      if (L.placed[i].sheet != L.placed[j].sheet) continue;
      const Box2 &a = boxes[i], &b = boxes[j];
      const double s = L.spacing_mm;
      if (a.x1 + s < b.x0 || b.x1 + s < a.x0 || a.y1 + s < b.y0 || b.y1 + s < a.y0) continue;
      const double d = polygon_distance(fps[i], fps[j]);
      EXPECT_GE(d, L.spacing_mm - 2e-3) << L.placed[i].part << " / " << L.placed[j].part;
      dmin = std::min(dmin, d);
    }
  return dmin;
}

// The shelf-packing baseline (fab::shelf_pack_baseline: unrotated footprint boxes, as milled,
// tallest first) on the same options; its layout is checked here like the nesting's.
fab::LayoutReport shelf_baseline(const fab::PartSet& set, const fab::LayoutOptions& o) {
  const fab::LayoutReport b = fab::shelf_pack_baseline(set, test::cnc_profile(), o);
  check_layout_independently(set, b);
  for (const auto& p : b.placed) EXPECT_EQ(p.rotation_deg, 0.0) << p.part;
  return b;
}

TEST(FabLayout, DomeNestsWithoutOverlapInsideMarginsEachPartOnce) {
  const auto& L = dome_layout().report;
  ASSERT_FALSE(L.sheets.empty());
  const double dmin = check_layout_independently(dome_parts(), L);
  EXPECT_GE(dmin, L.spacing_mm - 2e-3);
  EXPECT_LT(dmin, L.spacing_mm + 5.0) << "nesting should pack parts close to the spacing";
  EXPECT_NO_THROW(fab::validate_layout(dome_parts(), L));
  // Materials are never mixed on a sheet.
  for (const auto& s : L.sheets)
    for (int i : s.parts) {
      const fab::Part& p = *dome_parts().find(L.placed[i].part);
      EXPECT_DOUBLE_EQ(p.thickness(), s.thickness_mm) << p.name;
    }
  std::printf("dome: %zu parts, %zu sheets, utilisation %.3f, %.2f s\n", L.placed.size(), L.sheets.size(),
              L.utilisation, dome_layout().seconds);
}

TEST(FabLayout, UtilisationBeatsShelfBaseline) {
  const auto& L = dome_layout().report;
  const fab::LayoutReport B = shelf_baseline(dome_parts(), sheet_options());
  const int shelf = static_cast<int>(B.sheets.size());
  double area = 0;
  for (const auto& p : L.placed) area += p.area_mm2;
  const double shelf_util = area / (shelf * L.sheet_width_mm * L.sheet_height_mm);
  EXPECT_NEAR(B.utilisation, shelf_util, 1e-12);
  std::printf("dome: nest %zu sheets (%.3f), shelf %d sheets (%.3f)\n", L.sheets.size(), L.utilisation, shelf,
              shelf_util);
  EXPECT_GT(L.utilisation, shelf_util);
  for (const auto& sh : L.sheets) {
    EXPECT_LE(sh.pile_width_mm, L.sheet_width_mm - 2 * L.margin_mm + 1e-3);
    EXPECT_LE(sh.pile_height_mm, L.sheet_height_mm - 2 * L.margin_mm + 1e-3);
    EXPECT_GE(sh.pile_utilisation, sh.utilisation);
  }
}

TEST(FabLayout, LargeSheetKeepsThePileCompact) {
  // On sheets much larger than the design the parts should stay together in one corner (one large
  // offcut), not spread over the sheet: libnest2d's default objective left the dome's piles at
  // 9.5 % (PMMA) and 12.6 % (PP) of their bounding boxes on 1000 x 600 mm.
  fab::LayoutOptions o;
  const auto L = fab::nest_cnc_sheets(dome_parts(), test::cnc_profile(), o);
  check_layout_independently(dome_parts(), L);
  ASSERT_EQ(L.sheets.size(), 2u);
  for (const auto& s : L.sheets) {
    std::printf("dome 1000 x 600: %s pile %.0f x %.0f mm, %.3f of it parts\n", s.material.c_str(),
                s.pile_width_mm, s.pile_height_mm, s.pile_utilisation);
    EXPECT_GT(s.pile_utilisation, 0.2) << s.material;
  }
}

TEST(FabLayout, DeterministicPlacements) {
  // Two runs on a 40-part subset (keeps the test fast), default seed and a shuffling seed.
  fab::PartSet subset = dome_parts();
  subset.parts.resize(40);
  for (unsigned seed : {0u, 7u}) {
    fab::LayoutOptions o = sheet_options();
    o.seed = seed;
    const auto a = fab::nest_cnc_sheets(subset, test::cnc_profile(), o);
    const auto b = fab::nest_cnc_sheets(subset, test::cnc_profile(), o);
    ASSERT_EQ(a.placed.size(), b.placed.size());
    for (std::size_t i = 0; i < a.placed.size(); ++i) {
      EXPECT_EQ(a.placed[i].part, b.placed[i].part);
      EXPECT_EQ(a.placed[i].sheet, b.placed[i].sheet);
      EXPECT_EQ(a.placed[i].offset.x(), b.placed[i].offset.x()) << a.placed[i].part;
      EXPECT_EQ(a.placed[i].offset.y(), b.placed[i].offset.y()) << a.placed[i].part;
      EXPECT_EQ(a.placed[i].rotation_deg, b.placed[i].rotation_deg) << a.placed[i].part;
    }
    check_layout_independently(subset, a);
  }
}

TEST(FabLayout, ValidatorRejectsMovedPartNamingBoth) {
  fab::LayoutReport L = dome_layout().report;
  // Put the second part of sheet 1 onto the first.
  const auto& s = L.sheets.front();
  ASSERT_GE(s.parts.size(), 2u);
  fab::PlacedPart& a = L.placed[s.parts[0]];
  fab::PlacedPart& b = L.placed[s.parts[1]];
  b = fab::PlacedPart{b.part, a.sheet, a.offset, a.rotation_deg, b.mirrored, b.area_mm2};
  try {
    fab::validate_layout(dome_parts(), L);
    FAIL() << "overlap not detected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(a.part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(b.part), std::string::npos) << e.what();
  }
  fab::LayoutReport twice = dome_layout().report;
  twice.placed.push_back(twice.placed.front());
  EXPECT_THROW(fab::validate_layout(dome_parts(), twice), Error);
  fab::LayoutReport outside = dome_layout().report;
  outside.placed.front().offset += Vec2(outside.sheet_width_mm, 0);
  EXPECT_THROW(fab::validate_layout(dome_parts(), outside), Error);
}

TEST(FabLayout, TooSmallSheetNamesAPart) {
  fab::LayoutOptions o = sheet_options();
  o.sheet_width_mm = 30;
  o.sheet_height_mm = 30;
  try {
    fab::nest_cnc_sheets(dome_parts(), test::cnc_profile(), o);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("does not fit on a 30 x 30 mm sheet"), std::string::npos) << msg;
    EXPECT_TRUE(msg.rfind("U", 0) == 0 || msg.rfind("X", 0) == 0)
        << "message starts with a part name: " << msg;
    EXPECT_NE(dome_parts().find(msg.substr(0, msg.find(':'))), nullptr) << msg;
  }
}

TEST(FabLayout, WrittenFilesParseBack) {
  test::TempDir tmp;
  fab::LayoutReport L = dome_layout().report;
  fab::write_layout(dome_parts(), test::cnc_profile(), L, tmp.file("layout"));
  const nlohmann::json j = io::read_json(tmp.file("layout/layout.json"));
  EXPECT_EQ(j.at("units"), "mm");
  ASSERT_EQ(j.at("parts").size(), L.placed.size());
  ASSERT_EQ(j.at("sheets").size(), L.sheets.size());
  for (std::size_t i = 0; i < L.placed.size(); ++i) {
    EXPECT_EQ(j["parts"][i]["part"], L.placed[i].part);
    EXPECT_DOUBLE_EQ(j["parts"][i]["x"].get<double>(), L.placed[i].offset.x());
    EXPECT_DOUBLE_EQ(j["parts"][i]["rotation_deg"].get<double>(), L.placed[i].rotation_deg);
  }
  for (std::size_t s = 0; s < L.sheets.size(); ++s) {
    const auto& S = L.sheets[s];
    EXPECT_NEAR(j["sheets"][s]["utilisation"].get<double>(), S.utilisation, 1e-12);
    EXPECT_NEAR(j["sheets"][s]["pile_utilisation"].get<double>(), S.pile_utilisation, 1e-12);
    const io::DxfDocument doc = io::read_dxf(S.dxf);
    EXPECT_EQ(doc.insunits, 4);
    const std::string layer = fab::layer_cut_outside(S.thickness_mm);
    int outlines = 0, labels = 0;
    for (const auto& pl : doc.polylines) {
      if (pl.layer != layer) continue;
      ++outlines;
      for (const auto& q : pl.points) {
        EXPECT_GE(q.x(), L.margin_mm - 1e-3);
        EXPECT_LE(q.x(), L.sheet_width_mm - L.margin_mm + 1e-3);
      }
    }
    for (const auto& t : doc.texts) labels += t.layer == "ENGRAVE_LABEL";
    EXPECT_EQ(outlines, static_cast<int>(S.parts.size())) << S.dxf;
    EXPECT_EQ(labels, static_cast<int>(S.parts.size())) << S.dxf;
    EXPECT_NE(doc.find_layer(fab::layer_toolpath_outside(S.thickness_mm)), nullptr);
    std::ifstream in(S.svg);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string svg = ss.str();
    EXPECT_NE(svg.find("units: mm"), std::string::npos);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    // The SVG marks each part with its engraved label (the full name, or its abbreviation).
    for (int i : S.parts) {
      const fab::PartLabel& label = dome_parts().find(L.placed[i].part)->label;
      ASSERT_TRUE(label.placed()) << L.placed[i].part;
      EXPECT_NE(svg.find(">" + label.text + "</text>"), std::string::npos) << L.placed[i].part;
    }
  }
}

TEST(FabLayout, SaddleNestsValid) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto L = fab::nest_cnc_sheets(saddle_parts(), test::cnc_profile(), sheet_options());
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  check_layout_independently(saddle_parts(), L);
  const int shelf = static_cast<int>(shelf_baseline(saddle_parts(), sheet_options()).sheets.size());
  std::printf("saddle: %zu parts, %zu sheets (shelf %d), utilisation %.3f, %.2f s\n", L.placed.size(),
              L.sheets.size(), shelf, L.utilisation, sec);
  EXPECT_LE(static_cast<int>(L.sheets.size()), shelf);
}

// ---- grain / orientation constraints (profile key "grain") ----

constexpr double kPi = 3.14159265358979323846;

// The first `arms` arm pairs and `plates` plates of the dome (fast, both kinds).
fab::PartSet mixed_subset(int arms, int plates) {
  fab::PartSet subset = dome_parts();
  std::vector<fab::Part> keep;
  int a = 0, b = 0;
  for (const auto& p : subset.parts) {
    if (p.kind == fab::PartKind::ArmPair && a < arms) {
      ++a;
      keep.push_back(p);
    } else if (p.kind != fab::PartKind::ArmPair && p.kind != fab::PartKind::Spacer && b < plates) {
      ++b;
      keep.push_back(p);
    }
  }
  EXPECT_EQ(a, arms);
  EXPECT_EQ(b, plates);
  subset.parts = keep;
  return subset;
}

fab::ProcessProfile cnc_with_grain(const nlohmann::json& grain) {
  nlohmann::json j = fab::profile_to_json(test::cnc_profile());
  j["grain"] = grain;
  return fab::profile_from_json(j, "grain.json");
}

// Direction of the longest edge of a polygon (an arm pair's outer beam side), as an angle in
// [0, π) to the x axis.
double longest_edge_angle(const io::Polygon2& p) {
  double best = -1, angle = 0;
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    const Vec2 d = p.points[(i + 1) % p.points.size()] - p.points[i];
    if (d.norm() > best) {
      best = d.norm();
      angle = std::atan2(d.y(), d.x());
    }
  }
  return angle < 0 ? angle + kPi : (angle >= kPi ? angle - kPi : angle);
}

TEST(FabLayoutGrain, ArmsAlongXStayParallelToTheSheetX) {
  const fab::ProcessProfile prof = cnc_with_grain({{"arm", "along_x"}});
  EXPECT_EQ(prof.grain.arm, fab::GrainDirection::AlongX);
  EXPECT_EQ(prof.grain.plate, fab::GrainDirection::Any);
  // A subset of the dome (arms and plates; fast) on small sheets.
  const fab::PartSet subset = mixed_subset(24, 16);
  // Unconstrained, some arm pairs are turned (their beams then run along y).
  const auto free = fab::nest_cnc_sheets(subset, test::cnc_profile(), sheet_options());
  int turned = 0;
  for (const auto& pp : free.placed)
    if (subset.find(pp.part)->kind == fab::PartKind::ArmPair)
      turned += std::abs(std::sin(longest_edge_angle(
                    fab::placed_footprint(*subset.find(pp.part), pp, free.tool_radius_mm)))) > 0.5;
  EXPECT_GT(turned, 0) << "the test needs a layout that turns arm pairs when it may";

  const auto L = fab::nest_cnc_sheets(subset, prof, sheet_options());
  check_layout_independently(subset, L);
  EXPECT_EQ(L.grain.arm, fab::GrainDirection::AlongX);
  int checked = 0;
  for (const auto& pp : L.placed) {
    const fab::Part& p = *subset.find(pp.part);
    if (p.kind != fab::PartKind::ArmPair) continue;
    // The beams (the longest straight edges of the placed tool-compensated outline) run along x.
    const double a = longest_edge_angle(fab::placed_footprint(p, pp, L.tool_radius_mm));
    EXPECT_LT(std::min(a, kPi - a), 1e-6) << pp.part << " rotation " << pp.rotation_deg;
    ++checked;
  }
  EXPECT_EQ(checked, 24);
  // The baseline honours the grain too (it is a valid layout of the same constraints).
  const auto B = fab::shelf_pack_baseline(subset, prof, sheet_options());
  for (const auto& pp : B.placed) {
    if (subset.find(pp.part)->kind != fab::PartKind::ArmPair) continue;
    EXPECT_EQ(pp.rotation_deg, 90.0) << pp.part;
  }
  std::printf("grain: %zu parts, %zu sheets (free rotations: %zu sheets, %d arm pairs turned), shelf %zu\n",
              L.placed.size(), L.sheets.size(), free.sheets.size(), turned, B.sheets.size());

  // The validator fails loudly when a placed arm breaks the constraint, naming it and the field.
  fab::LayoutReport bad = L;
  for (auto& pp : bad.placed)
    if (subset.find(pp.part)->kind == fab::PartKind::ArmPair) {
      pp.rotation_deg += 90;
      try {
        fab::validate_layout(subset, bad);
        FAIL() << "grain violation not detected";
      } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(pp.part), std::string::npos) << msg;
        EXPECT_NE(msg.find("grain.arm"), std::string::npos) << msg;
      }
      break;
    }
}

TEST(FabLayoutGrain, RotationsThatCannotHonourTheGrainNameTheField) {
  const fab::ProcessProfile prof = cnc_with_grain({{"arm", "along_x"}});
  const fab::PartSet subset = mixed_subset(6, 4);
  fab::LayoutOptions o = sheet_options();
  o.rotations_deg = {0, 180};  // arm pairs' beams run along local y: only 90/270 keep them along x
  try {
    fab::nest_cnc_sheets(subset, prof, o);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("grain.json: grain.arm: \"along_x\""), std::string::npos) << msg;
    EXPECT_NE(msg.find("--rotations 0,180"), std::string::npos) << msg;
    EXPECT_NE(msg.find("90,270 would"), std::string::npos) << msg;
  }
  // along_y keeps them as milled: 0 and 180 are allowed.
  const auto L = fab::nest_cnc_sheets(subset, cnc_with_grain({{"arm", "along_y"}}), o);
  check_layout_independently(subset, L);
}

TEST(FabLayoutGrain, ProfileValuesAreValidatedNamingTheField) {
  try {
    cnc_with_grain({{"arm", "diagonal"}});
    FAIL() << "unknown value accepted";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(),
                 "grain.json: grain.arm: unknown value \"diagonal\" (expected \"any\", \"along_x\" or "
                 "\"along_y\")");
  }
  try {
    cnc_with_grain({{"spacer", "along_x"}});
    FAIL() << "unknown key accepted";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "grain.json: grain.spacer: unknown field");
  }
  EXPECT_THROW(cnc_with_grain({{"arm", 1}}), InvalidInput);
  EXPECT_EQ(cnc_with_grain({{"plate", "along_y"}}).grain.plate, fab::GrainDirection::AlongY);
  // Round trip, and the default is unconstrained.
  const auto back = fab::profile_from_json(fab::profile_to_json(cnc_with_grain({{"arm", "along_x"}})), "rt");
  EXPECT_EQ(back.grain.arm, fab::GrainDirection::AlongX);
  EXPECT_FALSE(test::cnc_profile().grain.constrained());
  // SLS prints have no sheet to orient on.
  nlohmann::json j = fab::profile_to_json(test::sls_profile());
  j["grain"] = {{"arm", "along_x"}};
  try {
    fab::profile_from_json(j, "sls.json");
    FAIL() << "grain accepted on an SLS profile";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("sls.json: grain.arm: only CNC profiles"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace umbrella

namespace umbrella {
namespace {

std::string run_layout_cli(const std::string& args, int& rc) {
  std::string out;
  rc = test::run_command(std::string(UMBRELLA_CLI) + " layout " + args, &out);
  return out;
}

TEST(FabLayoutCli, TooSmallSheetExits2NamingPartThenRunsAndWritesFiles) {
  test::TempDir tmp;
  const std::string design = tmp.file("saddle.json");
  core::write_design(test::fab_saddle(), design);
  int rc = 0;
  std::string out =
      run_layout_cli(design + " --process cnc-pp-pmma --sheet 40x30 -o " + tmp.file("small"), rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("footprint does not fit on a 40 x 30 mm sheet"), std::string::npos) << out;
  EXPECT_NE(out.find("U0"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("small/layout.json")));
  out = run_layout_cli(
      design + " --sheet 300x200 --margin 6 --spacing 4 --rotations 0,180 -o " + tmp.file("out"), rc);
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json j = io::read_json(tmp.file("out/layout.json"));
  EXPECT_EQ(j.at("units"), "mm");
  EXPECT_EQ(j.at("margin").get<double>(), 6.0);
  EXPECT_EQ(j.at("spacing").get<double>(), 4.0);
  EXPECT_EQ(j.at("parts").size(), 105u);
  for (const auto& p : j.at("parts")) {
    const double r = p.at("rotation_deg").get<double>();
    EXPECT_TRUE(std::abs(r) < 1e-9 || std::abs(r - 180) < 1e-9) << r;
  }
  for (const auto& s : j.at("sheets")) {
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out/" + s.at("dxf").get<std::string>())));
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out/" + s.at("svg").get<std::string>())));
  }
}

TEST(FabLayoutCli, GcodeWritesOneProgramPerSheetNamedInLayoutJson) {
  test::TempDir tmp;
  const std::string design = tmp.file("cap.json");
  core::write_design(test::fab_small_cap(), design);
  int rc = 0;
  std::string out = run_layout_cli(design + " --process cnc-pp-pmma --sheet 600x400 --gcode " +
                                       tmp.file("nc") + " --gcode-dialect linuxcnc -o " + tmp.file("out"),
                                   rc);
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json j = io::read_json(tmp.file("out/layout.json"));
  ASSERT_FALSE(j.at("sheets").empty());
  for (const auto& s : j.at("sheets")) {
    const std::string nc = tmp.file("nc/" + s.at("gcode").get<std::string>());
    ASSERT_TRUE(std::filesystem::exists(nc)) << nc;
    EXPECT_EQ(std::filesystem::path(nc).stem(), std::filesystem::path(s.at("dxf").get<std::string>()).stem());
    const std::string text = test::read_text(nc);
    EXPECT_NE(text.find("G21 G90 G17 G40 G49 G80 G64 P0.01"), std::string::npos);
    EXPECT_EQ(text.substr(text.size() - 3), "M2\n");
  }
  // G-code is for CNC profiles only, and the dialect is checked.
  out = run_layout_cli(design + " --process sls-pa12 --gcode " + tmp.file("nc2") + " -o " + tmp.file("bed"),
                       rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--gcode: only for cnc profiles"), std::string::npos) << out;
  out = run_layout_cli(design + " --gcode " + tmp.file("nc3") + " --gcode-dialect fanuc -o " + tmp.file("o3"),
                       rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--gcode-dialect: expected grbl or linuxcnc (got 'fanuc')"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o3/layout.json")));
}

}  // namespace
}  // namespace umbrella
