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
#include "umbrella/fab/layout.hpp"
#include "umbrella/io/dxf.hpp"
#include "umbrella/io/json_io.hpp"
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

// Shelf packing of the (unrotated, as-milled) footprint boxes, tallest first: the baseline the
// nesting must beat. Returns the number of sheets per material group, summed.
int shelf_baseline_sheets(const fab::PartSet& set, const fab::LayoutReport& L) {
  std::map<std::pair<int, double>, std::vector<Box2>> groups;
  for (const auto& pp : L.placed) {
    fab::PlacedPart as_is = pp;
    as_is.rotation_deg = 0;
    as_is.offset = Vec2::Zero();
    const fab::Part& p = *set.find(pp.part);
    groups[{static_cast<int>(p.material), p.thickness()}].push_back(
        box_of(fab::placed_footprint(p, as_is, L.tool_radius_mm)));
  }
  int sheets = 0;
  for (auto& [key, boxes] : groups) {
    std::sort(boxes.begin(), boxes.end(),
              [](const Box2& a, const Box2& b) { return a.y1 - a.y0 > b.y1 - b.y0; });
    const double m = L.margin_mm, s = L.spacing_mm, W = L.sheet_width_mm, H = L.sheet_height_mm;
    double x = m, y = m, row = 0;
    ++sheets;
    for (const Box2& b : boxes) {
      const double w = b.x1 - b.x0, h = b.y1 - b.y0;
      if (x + w > W - m) {
        x = m;
        y += row + s;
        row = 0;
      }
      if (y + h > H - m) {
        ++sheets;
        x = m;
        y = m;
        row = 0;
      }
      x += w + s;
      row = std::max(row, h);
    }
  }
  return sheets;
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
  const int shelf = shelf_baseline_sheets(dome_parts(), L);
  double area = 0;
  for (const auto& p : L.placed) area += p.area_mm2;
  const double shelf_util = area / (shelf * L.sheet_width_mm * L.sheet_height_mm);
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

TEST(FabLayout, OptionParsing) {
  EXPECT_EQ(fab::parse_rotations("0,90"), (std::vector<double>{0, 90}));
  EXPECT_EQ(fab::parse_rotations("free").size(), 24u);
  EXPECT_EQ(fab::parse_dimensions("1000x600", 2, "--sheet"), (std::vector<double>{1000, 600}));
  try {
    fab::parse_rotations("0,ninety");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(),
                 "--rotations: 'ninety' is not an angle in degrees (expected e.g. 0,90,180,270 or free)");
  }
  EXPECT_THROW(fab::parse_dimensions("1000", 2, "--sheet"), InvalidInput);
  EXPECT_THROW(fab::parse_dimensions("1000x-5", 2, "--sheet"), InvalidInput);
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
    char layer[64];
    std::snprintf(layer, sizeof layer, "CUT_OUTSIDE_T%.1f", S.thickness_mm);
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
    EXPECT_NE(doc.find_layer(std::string("TOOLPATH_OUTSIDE_T") + (layer + 13)), nullptr);
    std::ifstream in(S.svg);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string svg = ss.str();
    EXPECT_NE(svg.find("units: mm"), std::string::npos);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    for (int i : S.parts) EXPECT_NE(svg.find(">" + L.placed[i].part + "</text>"), std::string::npos);
  }
}

TEST(FabLayout, SaddleNestsValid) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto L = fab::nest_cnc_sheets(saddle_parts(), test::cnc_profile(), sheet_options());
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  check_layout_independently(saddle_parts(), L);
  const int shelf = shelf_baseline_sheets(saddle_parts(), L);
  std::printf("saddle: %zu parts, %zu sheets (shelf %d), utilisation %.3f, %.2f s\n", L.placed.size(),
              L.sheets.size(), shelf, L.utilisation, sec);
  EXPECT_LE(static_cast<int>(L.sheets.size()), shelf);
}

}  // namespace
}  // namespace umbrella

namespace umbrella {
namespace {

std::string run_layout_cli(const std::string& args, int& rc) {
  const std::string cmd = std::string(UMBRELLA_CLI) + " layout " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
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

}  // namespace
}  // namespace umbrella
