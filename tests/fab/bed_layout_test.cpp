// SLS build-volume layouts (issue #7): gap, containment and once-each checked here independently
// of the library's validator (own prism distances), a shelf-packing baseline, spill-over into
// bands and beds, error naming, injected overlaps, STL/3MF/JSON/SVG parse-back with a mesh-level
// check.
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
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/io/json_io.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella/io/threemf.hpp"
#include "umbrella_test/run_command.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

using core::Vec2;
using core::Vec3;

const core::Design& small_design() {
  return test::fab_small_cap();
}
const fab::PartSet& small_parts() {
  static const fab::PartSet s = fab::build_parts(small_design(), test::sls_profile());
  return s;
}
int spacer_count(const fab::PartSet& s) {
  return static_cast<int>(std::count_if(s.parts.begin(), s.parts.end(),
                                        [](const fab::Part& p) { return p.kind == fab::PartKind::Spacer; }));
}

// Independent check of a bed layout: each body of each copy once, inside the bed, 3-D distance of
// the hull prisms (own polygon distance, own box pruning) at least the gap. Returns the smallest
// distance found between two bodies of one bed.
double check_bed_independently(const fab::PartSet& set, const fab::BedLayout& L) {
  std::map<std::pair<std::string, int>, int> count;
  for (const auto& p : L.placed) ++count[{L.bodies[p.body].name, p.copy}];
  EXPECT_EQ(L.bodies.size(), 1u + spacer_count(set));
  for (const auto& b : L.bodies)
    for (int c = 1; c <= L.copies; ++c) EXPECT_EQ((count[{b.name, c}]), 1) << b.name << " #" << c;
  EXPECT_EQ(L.placed.size(), L.bodies.size() * static_cast<std::size_t>(L.copies));
  std::vector<fab::HullPrism> prisms;
  for (const auto& pp : L.placed) {
    prisms.push_back(fab::placed_hull_prism(set, L, pp));
    const auto& h = prisms.back();
    const test::Box2 b = test::box_of(h.hull);
    const std::string who = fab::placement_label(L, pp);
    EXPECT_GE(b.x0, L.margin_mm - 1e-3) << who;
    EXPECT_GE(b.y0, L.margin_mm - 1e-3) << who;
    EXPECT_GE(h.z0, L.margin_mm - 1e-3) << who;
    EXPECT_LE(b.x1, L.width_mm - L.margin_mm + 1e-3) << who;
    EXPECT_LE(b.y1, L.depth_mm - L.margin_mm + 1e-3) << who;
    EXPECT_LE(h.z1, L.height_mm - L.margin_mm + 1e-3) << who;
    // The stored bounds are the prism's bounds.
    EXPECT_NEAR(pp.lo.z(), h.z0, 1e-9) << who;
    EXPECT_NEAR(pp.hi.z(), h.z1, 1e-9) << who;
    // Rigid motion, no mirror.
    EXPECT_NEAR((pp.matrix.transpose() * pp.matrix - core::Mat3::Identity()).norm(), 0.0, 1e-12);
    EXPECT_GT(pp.matrix.determinant(), 0.0);
  }
  double dmin = 1e300;
  for (std::size_t i = 0; i < prisms.size(); ++i)
    for (std::size_t j = i + 1; j < prisms.size(); ++j) {
      if (L.placed[i].bed != L.placed[j].bed) continue;
      const double dz = std::max({0.0, prisms[i].z0 - prisms[j].z1, prisms[j].z0 - prisms[i].z1});
      const test::Box2 a = test::box_of(prisms[i].hull), b = test::box_of(prisms[j].hull);
      const double bx = std::max({0.0, a.x0 - b.x1, b.x0 - a.x1}),
                   by = std::max({0.0, a.y0 - b.y1, b.y0 - a.y1});
      if (std::sqrt(bx * bx + by * by + dz * dz) > L.gap_mm + 5) continue;
      const double d = std::hypot(test::polygon_distance(prisms[i].hull, prisms[j].hull), dz);
      EXPECT_GE(d, L.gap_mm - 2e-3) << fab::placement_label(L, L.placed[i]) << " / "
                                    << fab::placement_label(L, L.placed[j]);
      dmin = std::min(dmin, d);
    }
  return dmin;
}

double total_used_height(const fab::BedLayout& L) {
  double h = 0;
  for (const auto& b : L.beds) h += b.used_height_mm;
  return h + L.gap_mm * static_cast<double>(L.beds.size() - 1);
}

TEST(FabBedLayout, OneCopyInDefaultBedIsValidAndReportsDensity) {
  const auto& set = small_parts();
  const auto t0 = std::chrono::steady_clock::now();
  const fab::BedLayout L = fab::arrange_sls_bed(set, test::sls_profile(), {});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Profile defaults: 340 x 340 x 600 mm, 3 mm gap.
  EXPECT_EQ(L.width_mm, 340);
  EXPECT_EQ(L.depth_mm, 340);
  EXPECT_EQ(L.height_mm, 600);
  EXPECT_EQ(L.gap_mm, 3);
  ASSERT_EQ(L.beds.size(), 1u);
  const double dmin = check_bed_independently(set, L);
  EXPECT_GE(dmin, L.gap_mm - 2e-3);
  EXPECT_NO_THROW(fab::validate_bed(set, L));
  // The piece is every non-spacer part, printed as built; the spacers stand (their smallest
  // footprint) in the piece's band, which is as tall as the piece anyway.
  ASSERT_EQ(L.bodies.front().name, "piece");
  EXPECT_EQ(L.bodies.front().parts.size(), set.parts.size() - spacer_count(set));
  for (const auto& pp : L.placed) EXPECT_EQ(pp.orientation, "as-built") << fab::placement_label(L, pp);
  // Density from its definition.
  double vol = 0;
  for (const auto& p : set.parts) vol += p.analytic_volume();
  EXPECT_NEAR(L.parts_volume_mm3, vol, 1e-6 * vol);
  double top = 0;
  for (const auto& p : L.placed) top = std::max(top, p.hi.z());
  EXPECT_NEAR(L.beds[0].used_height_mm, top, 1e-9);
  EXPECT_NEAR(L.density_used, vol / (340.0 * 340.0 * top), 1e-12);
  EXPECT_NEAR(L.density_full, vol / (340.0 * 340.0 * 600.0), 1e-12);
  EXPECT_GT(L.density_used, L.density_full);
  // One copy of a small design fits one band: everything stands on the floor.
  EXPECT_EQ(L.bands.size(), 1u);
  const double piece_h = L.placed.front().hi.z() - L.placed.front().lo.z();
  EXPECT_NEAR(L.beds[0].used_height_mm, piece_h, 1e-9);
  std::printf("small cap: %zu bodies, piece %.1f mm high, density %.4f used / %.5f full, %.2f s\n",
              L.placed.size(), piece_h, L.density_used, L.density_full, sec);
}

TEST(FabBedLayout, CopiesSpillIntoBandsAndBeds) {
  const auto& set = small_parts();
  fab::BedOptions o;
  o.copies = 3;
  // A bed that holds one piece per band and two bands: three copies need a second bed.
  const fab::BedLayout one = fab::arrange_sls_bed(set, test::sls_profile(), {});
  const Vec3 size = one.placed.front().hi - one.placed.front().lo;
  o.width_mm = std::max(size.x(), size.y()) + 10;  // one piece across, whichever rotation
  o.depth_mm = o.width_mm;
  o.height_mm = 2 * size.z() + 3 + 20;
  const fab::BedLayout L = fab::arrange_sls_bed(set, test::sls_profile(), o);
  check_bed_independently(set, L);
  int pieces = 0;
  for (const auto& p : L.placed) pieces += p.body == 0;
  EXPECT_EQ(pieces, 3);
  EXPECT_EQ(L.copies, 3);
  EXPECT_GE(L.bands.size(), 3u);
  EXPECT_EQ(L.beds.size(), 2u);
  for (const auto& band : L.bands) {
    EXPECT_GE(band.z0_mm, 0.0);
    EXPECT_LE(band.z0_mm + band.height_mm, L.height_mm + 1e-9);
  }
}

const fab::PartSet& dome_parts() {
  static const fab::PartSet s = fab::build_parts(test::fab_dome(), test::sls_profile());
  return s;
}

TEST(FabBedLayout, DomeCopiesOnAGridBeatShelfBaseline) {
  // Four dome pieces (168 x 148 mm hexagonal footprints) fit the default bed 2 x 2; their 148
  // spacers stand around them in the same band.
  const auto& set = dome_parts();
  fab::BedOptions o;
  o.copies = 4;
  const auto t0 = std::chrono::steady_clock::now();
  const fab::BedLayout L = fab::arrange_sls_bed(set, test::sls_profile(), o);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  check_bed_independently(set, L);
  // The shelf baseline (fab::shelf_pack_bed_baseline: boxes as built, tallest first, in layers) on
  // the same options; its layout is checked here like the arrangement's.
  const fab::BedLayout B = fab::shelf_pack_bed_baseline(set, test::sls_profile(), o);
  check_bed_independently(set, B);
  for (const auto& p : B.placed) EXPECT_EQ(p.orientation, "as-built") << fab::placement_label(B, p);
  const double shelf = total_used_height(B), used = total_used_height(L);
  EXPECT_LT(B.density_used, L.density_used);
  std::printf(
      "dome, 4 copies, default bed: %zu bands, used height %.1f mm (shelf baseline %.1f mm), density "
      "%.4f used / %.4f full, %.2f s\n",
      L.bands.size(), used, shelf, L.density_used, L.density_full, sec);
  EXPECT_EQ(L.bands.size(), 1u);
  EXPECT_LT(used, shelf);
}

TEST(FabBedLayout, SpacersThatSpillLieOnTheirLargestFace) {
  // A bed just larger than the dome piece: few spacers stand in its corners, the others go into
  // bands of their own, laid on a side face (8 mm high) when that is lower than standing.
  const auto& set = dome_parts();
  const fab::BedLayout one = fab::arrange_sls_bed(set, test::sls_profile(), {});
  const Vec3 size = one.placed.front().hi - one.placed.front().lo;
  fab::BedOptions o;
  o.width_mm = size.x() + 1;
  o.depth_mm = size.y() + 1;
  o.copies = 2;
  const fab::BedLayout L = fab::arrange_sls_bed(set, test::sls_profile(), o);
  check_bed_independently(set, L);
  ASSERT_GE(L.bands.size(), 2u);
  const double flats = test::sls_profile().spacer_width_mm;
  int laid = 0;
  for (const auto& pp : L.placed) {
    const bool piece_band = std::any_of(L.placed.begin(), L.placed.end(), [&](const fab::BedPlacement& q) {
      return q.body == 0 && q.band == pp.band;
    });
    if (piece_band) continue;
    const fab::Part& p = *set.find(L.bodies[pp.body].parts[0]);
    const double h = pp.hi.z() - pp.lo.z();
    // A side face (flats/√3 × length) is at least as large as the hexagon (√3/2 · flats²) when the
    // spacer is at least 1.5 flats long; lying on it, the spacer is `flats` high.
    const double L_s = p.thickness();
    const double side = flats / std::sqrt(3.0) * L_s, cap = std::sqrt(3.0) / 2 * flats * flats;
    const double expected = side >= cap * (1 - 1e-3) ? std::min(flats, L_s) : L_s;
    EXPECT_NEAR(h, expected, 1e-6) << fab::placement_label(L, pp);
    EXPECT_EQ(pp.orientation, expected < L_s - 1e-6 ? "on-face" : "as-built") << fab::placement_label(L, pp);
    laid += pp.orientation == "on-face";
  }
  EXPECT_GT(laid, 0);
}

TEST(FabBedLayout, DeterministicPlacements) {
  fab::BedOptions o;
  o.copies = 2;
  const auto a = fab::arrange_sls_bed(small_parts(), test::sls_profile(), o);
  const auto b = fab::arrange_sls_bed(small_parts(), test::sls_profile(), o);
  ASSERT_EQ(a.placed.size(), b.placed.size());
  for (std::size_t i = 0; i < a.placed.size(); ++i) {
    EXPECT_EQ(a.placed[i].body, b.placed[i].body);
    EXPECT_EQ(a.placed[i].copy, b.placed[i].copy);
    EXPECT_EQ(a.placed[i].band, b.placed[i].band);
    EXPECT_EQ(a.placed[i].translation, b.placed[i].translation);
    EXPECT_EQ(a.placed[i].rotation_deg, b.placed[i].rotation_deg);
  }
}

TEST(FabBedLayout, ValidatorRejectsInjectedOverlapsNamingBoth) {
  const auto& set = small_parts();
  fab::BedOptions o;
  o.copies = 2;
  const fab::BedLayout L0 = fab::arrange_sls_bed(set, test::sls_profile(), o);
  {  // Copy 2's piece moved onto copy 1's.
    fab::BedLayout L = L0;
    int a = -1, b = -1;
    for (std::size_t i = 0; i < L.placed.size(); ++i)
      if (L.placed[i].body == 0) (L.placed[i].copy == 1 ? a : b) = static_cast<int>(i);
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    L.placed[b].matrix = L.placed[a].matrix;
    L.placed[b].translation = L.placed[a].translation + Vec3(0.5 * L.gap_mm, 0, 0);  // closer than the gap
    L.placed[b].bed = L.placed[a].bed;
    L.placed[b].band = L.placed[a].band;
    try {
      fab::validate_bed(set, L);
      FAIL() << "overlap not detected";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("piece #1"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("piece #2"), std::string::npos) << e.what();
    }
  }
  {  // A spacer lifted by less than the gap above another body in the same column.
    fab::BedLayout L = L0;
    fab::BedPlacement& s = L.placed[1];
    const fab::BedPlacement& t = L.placed[2];
    const Vec3 to(0.5 * (t.lo.x() + t.hi.x()), 0.5 * (t.lo.y() + t.hi.y()), t.hi.z() + 0.5 * L.gap_mm);
    const Vec3 from(0.5 * (s.lo.x() + s.hi.x()), 0.5 * (s.lo.y() + s.hi.y()), s.lo.z());
    s.translation += to - from;
    s.band = t.band;
    s.bed = t.bed;
    EXPECT_THROW(fab::validate_bed(set, L), Error);
  }
  fab::BedLayout twice = L0;
  twice.placed.push_back(twice.placed.front());
  EXPECT_THROW(fab::validate_bed(set, twice), Error);
  fab::BedLayout missing = L0;
  missing.placed.pop_back();
  EXPECT_THROW(fab::validate_bed(set, missing), Error);
  fab::BedLayout outside = L0;
  outside.placed.front().translation.z() += outside.height_mm;
  EXPECT_THROW(fab::validate_bed(set, outside), Error);
  fab::BedLayout mirrored = L0;
  mirrored.placed.front().matrix.row(0) *= -1;
  EXPECT_THROW(fab::validate_bed(set, mirrored), Error);
}

TEST(FabBedLayout, TooBigPieceNamesItAndItsSize) {
  fab::BedOptions o;
  o.width_mm = 60;
  o.depth_mm = 60;
  o.height_mm = 600;
  try {
    fab::arrange_sls_bed(small_parts(), test::sls_profile(), o);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("piece: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("does not fit the 60 x 60 x 600 mm bed"), std::string::npos) << msg;
    EXPECT_NE(msg.find(" mm (as built)"), std::string::npos) << msg;
  }
  // A CNC profile is refused.
  EXPECT_THROW(fab::arrange_sls_bed(small_parts(), test::cnc_profile(), {}), InvalidInput);
  fab::BedOptions bad;
  bad.copies = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

TEST(FabBedLayout, WrittenFilesParseBack) {
  test::TempDir tmp;
  const auto& set = small_parts();
  fab::BedOptions o;
  o.copies = 3;
  {  // An earlier layout with two beds in the same folder: its second bed must not stay behind.
    const fab::BedLayout one = fab::arrange_sls_bed(set, test::sls_profile(), {});
    const Vec3 size = one.placed.front().hi - one.placed.front().lo;
    fab::BedOptions low = o;  // one piece per bed
    low.width_mm = low.depth_mm = std::max(size.x(), size.y()) + 10;
    low.height_mm = size.z() + 10;
    fab::BedLayout two = fab::arrange_sls_bed(set, test::sls_profile(), low);
    ASSERT_GE(two.beds.size(), 2u);
    fab::write_bed_layout(set, test::sls_profile(), two, tmp.file("bed"));
    ASSERT_TRUE(std::filesystem::exists(tmp.file("bed/bed02.stl")));
  }
  fab::BedLayout L = fab::arrange_sls_bed(set, test::sls_profile(), o);
  fab::write_bed_layout(set, test::sls_profile(), L, tmp.file("bed"));
  ASSERT_EQ(L.beds.size(), 1u);
  EXPECT_FALSE(std::filesystem::exists(tmp.file("bed/bed02.stl")));
  EXPECT_FALSE(std::filesystem::exists(tmp.file("bed/bed02.svg")));
  EXPECT_FALSE(std::filesystem::exists(tmp.file("bed/bed02.3mf")));
  // STL: units in the header, every triangle inside the bed and inside exactly one placed hull
  // prism; each placement's triangles form a closed, consistently oriented mesh of its volume.
  std::string header;
  const core::TriangleMesh m = io::read_stl_binary(tmp.file("bed/bed01.stl"), &header);
  EXPECT_NE(header.find("units=mm"), std::string::npos) << header;
  EXPECT_EQ(static_cast<int>(m.faces.size()), L.triangles);
  std::vector<fab::HullPrism> prisms;
  for (const auto& pp : L.placed) prisms.push_back(fab::placed_hull_prism(set, L, pp));
  const double tol = 1e-3;  // float coordinates
  auto in_prism = [&](const Vec3& v, const fab::HullPrism& h) {
    if (v.z() < h.z0 - tol || v.z() > h.z1 + tol) return false;
    if (test::inside(v.head<2>(), h.hull)) return true;
    const auto& P = h.hull.points;
    for (std::size_t i = 0; i < P.size(); ++i)
      if (test::segment_distance_point(v.head<2>(), P[i], P[(i + 1) % P.size()]) < tol) return true;
    return false;
  };
  std::vector<core::TriangleMesh> per(L.placed.size());
  std::vector<std::map<int, int>> remap(L.placed.size());
  for (const auto& v : m.vertices) {
    EXPECT_GE(v.minCoeff(), -tol);
    EXPECT_LE(v.x(), L.width_mm + tol);
    EXPECT_LE(v.y(), L.depth_mm + tol);
    EXPECT_LE(v.z(), L.height_mm + tol);
  }
  for (const auto& f : m.faces) {
    int owner = -1, owners = 0;
    for (std::size_t k = 0; k < prisms.size(); ++k)
      if (in_prism(m.vertices[f[0]], prisms[k]) && in_prism(m.vertices[f[1]], prisms[k]) &&
          in_prism(m.vertices[f[2]], prisms[k])) {
        owner = static_cast<int>(k);
        ++owners;
      }
    ASSERT_EQ(owners, 1) << "triangle outside every placed body, or in two";
    std::array<int, 3> g{};
    for (int c = 0; c < 3; ++c) {
      auto [it, fresh] = remap[owner].emplace(f[c], static_cast<int>(per[owner].vertices.size()));
      if (fresh) per[owner].vertices.push_back(m.vertices[f[c]]);
      g[c] = it->second;
    }
    per[owner].faces.push_back(g);
  }
  for (std::size_t k = 0; k < per.size(); ++k) {
    const io::MeshCheck c = io::check_mesh(per[k]);
    const auto& body = L.bodies[L.placed[k].body];
    const std::string who = fab::placement_label(L, L.placed[k]);
    EXPECT_EQ(c.boundary_edges, 0) << who;
    if (body.parts.size() == 1) {
      EXPECT_TRUE(c.ok()) << who;  // one closed shell per spacer
    }
    EXPECT_NEAR(c.volume_mm3, body.volume_mm3, 0.01 * body.volume_mm3) << who;
  }
  // Copies carry the same triangles.
  EXPECT_EQ(per[0].faces.size(), per[L.bodies.size()].faces.size());

  // JSON round trip, and the validator runs on the file's content.
  const nlohmann::json j = io::read_json(tmp.file("bed/bed.json"));
  EXPECT_EQ(j.at("units"), "mm");
  EXPECT_EQ(j.at("beds")[0].at("stl"), "bed01.stl");
  fab::BedLayout R = fab::bed_layout_from_json(j);
  ASSERT_EQ(R.placed.size(), L.placed.size());
  EXPECT_EQ(R.copies, 3);
  EXPECT_DOUBLE_EQ(R.density_used, L.density_used);
  EXPECT_DOUBLE_EQ(R.density_full, L.density_full);
  EXPECT_EQ(R.triangles, L.triangles);
  EXPECT_EQ(R.beds[0].threemf, "bed01.3mf");
  for (std::size_t i = 0; i < L.placed.size(); ++i) {
    EXPECT_EQ(R.placed[i].body, L.placed[i].body);
    EXPECT_EQ(R.placed[i].copy, L.placed[i].copy);
    EXPECT_EQ(R.placed[i].band, L.placed[i].band);
    EXPECT_EQ(R.placed[i].matrix, L.placed[i].matrix);
    EXPECT_EQ(R.placed[i].translation, L.placed[i].translation);
    EXPECT_EQ(R.placed[i].rotation_deg, L.placed[i].rotation_deg);
  }
  EXPECT_NO_THROW(fab::validate_bed(set, R));

  // 3MF, read back by lib3mf: unit millimetre, one object per placement named as bed.json names
  // it, the STL's triangles, each object's bounds the placement's bounds in bed.json (lib3mf
  // stores floats: 2^-23 |x| on top of 1e-4 mm). Objects do not overlap: their axis-aligned
  // boxes may (a rotated piece's box reaches past its hexagonal footprint, spacers stand in the
  // corners), so each object's own hull prism (convex hull of its 3MF vertices in xy × its z
  // range, which contains it) is checked to be the gap away from every other one.
  ASSERT_EQ(j.at("beds")[0].at("3mf"), "bed01.3mf");
  const io::ThreeMfModel tm = io::read_3mf(tmp.file("bed/bed01.3mf"));
  EXPECT_EQ(tm.unit, "millimeter");
  const nlohmann::json& pj = j.at("placements");
  ASSERT_EQ(tm.objects.size(), pj.size());
  EXPECT_EQ(tm.build_items, static_cast<int>(pj.size()));
  std::map<std::string, std::size_t> by_name;
  for (std::size_t k = 0; k < pj.size(); ++k) {
    const std::string name = pj[k].at("object").get<std::string>();
    EXPECT_EQ(name, "copy" + std::to_string(pj[k].at("copy").get<int>()) + "/" +
                        pj[k].at("body").get<std::string>());
    EXPECT_TRUE(by_name.emplace(name, k).second) << "object name used twice: " << name;
  }
  EXPECT_EQ(pj[L.bodies.size()].at("object"), "copy2/piece");
  std::size_t triangles = 0;
  std::vector<fab::HullPrism> hulls;
  for (const auto& ob : tm.objects) {
    const auto it = by_name.find(ob.name);
    ASSERT_NE(it, by_name.end()) << "3MF object not in bed.json (or twice): " << ob.name;
    const nlohmann::json& p = pj[it->second];
    by_name.erase(it);
    triangles += ob.mesh.faces.size();
    ASSERT_FALSE(ob.mesh.vertices.empty()) << ob.name;
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    std::vector<Vec2> xy;
    for (const auto& v : ob.mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
      xy.push_back(v.head<2>());
    }
    for (int c = 0; c < 3; ++c) {
      const double want_lo = p.at("min")[c].get<double>(), want_hi = p.at("max")[c].get<double>();
      EXPECT_NEAR(lo[c], want_lo, 1e-4 + std::ldexp(std::abs(want_lo), -23)) << ob.name << " axis " << c;
      EXPECT_NEAR(hi[c], want_hi, 1e-4 + std::ldexp(std::abs(want_hi), -23)) << ob.name << " axis " << c;
    }
    hulls.push_back({test::convex_hull(xy), lo.z(), hi.z()});
  }
  EXPECT_TRUE(by_name.empty());
  EXPECT_EQ(triangles, m.faces.size());
  int box_overlaps = 0;
  for (std::size_t a = 0; a < hulls.size(); ++a)
    for (std::size_t b = a + 1; b < hulls.size(); ++b) {
      const test::Box2 A = test::box_of(hulls[a].hull), B = test::box_of(hulls[b].hull);
      const double bx = std::max({0.0, A.x0 - B.x1, B.x0 - A.x1}),
                   by = std::max({0.0, A.y0 - B.y1, B.y0 - A.y1});
      const double dz = std::max({0.0, hulls[a].z0 - hulls[b].z1, hulls[b].z0 - hulls[a].z1});
      if (bx == 0 && by == 0 && dz == 0) ++box_overlaps;
      if (std::sqrt(bx * bx + by * by + dz * dz) > L.gap_mm + 5) continue;
      const double d = std::hypot(test::polygon_distance(hulls[a].hull, hulls[b].hull), dz);
      EXPECT_GE(d, L.gap_mm - 2e-3) << tm.objects[a].name << " / " << tm.objects[b].name;
    }
  // The reason for the hull check: this layout has boxes that overlap (13 pairs of 210).
  EXPECT_GT(box_overlaps, 0);

  R.placed[1].translation = R.placed[0].translation;
  R.placed[1].matrix = R.placed[0].matrix;
  EXPECT_THROW(fab::validate_bed(set, R), Error);
  // SVG: units, a label per body.
  std::ifstream in(tmp.file("bed/bed01.svg"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string svg = ss.str();
  EXPECT_NE(svg.find("units: mm"), std::string::npos);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  for (const auto& pp : L.placed)
    EXPECT_NE(svg.find(">" + fab::placement_label(L, pp) + "</text>"), std::string::npos)
        << fab::placement_label(L, pp);
}

std::string run_layout_cli(const std::string& args, int& rc) {
  std::string out;
  rc = test::run_command(std::string(UMBRELLA_CLI) + " layout " + args, &out);
  return out;
}

TEST(FabBedLayoutCli, TooSmallBedExits2NamingPieceThenWritesCopies) {
  test::TempDir tmp;
  const std::string design = tmp.file("cap.json");
  core::write_design(small_design(), design);
  int rc = 0;
  std::string out =
      run_layout_cli(design + " --process sls-pa12 --bed 50x50x600 -o " + tmp.file("small"), rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("piece: "), std::string::npos) << out;
  EXPECT_NE(out.find("does not fit the 50 x 50 x 600 mm bed"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("small/bed.json")));
  out = run_layout_cli(design + " --process sls-pa12 --sheet 300x200 -o " + tmp.file("x"), rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--sheet: only for cnc profiles"), std::string::npos) << out;
  out = run_layout_cli(
      design + " --process sls-pa12 --bed 300x300x200 --copies 2 --gap 4 -o " + tmp.file("out"), rc);
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json j = io::read_json(tmp.file("out/bed.json"));
  EXPECT_EQ(j.at("gap").get<double>(), 4.0);
  EXPECT_EQ(j.at("bed").at("height").get<double>(), 200.0);
  EXPECT_EQ(j.at("copies").get<int>(), 2);
  EXPECT_EQ(j.at("placements").size(), 2u * (1 + spacer_count(small_parts())));
  for (const auto& b : j.at("beds")) {
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out/" + b.at("stl").get<std::string>())));
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out/" + b.at("svg").get<std::string>())));
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out/" + b.at("3mf").get<std::string>())));
  }
}

}  // namespace
}  // namespace umbrella
