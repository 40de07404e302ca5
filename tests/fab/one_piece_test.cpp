// The fused one-piece SLS print (fab::fuse_one_piece, export --fuse) on a 4-umbrella cap: how
// the parts meet, one valid solid, its volume against the parts', the STL and STEP written from it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "fab_test_designs.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/parts/one_piece.hpp"
#include "umbrella/io/step_writer.hpp"
#include "umbrella/io/stl_io.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella {
namespace {

using test::sls_profile;

// A centre cell and its three neighbours on a shallow cap (4 umbrellas, 3 arm pairs, 8 plates):
// every part is joined to the others through the flexures.
const core::Design& four_cap() {
  static const core::Design d = [] {
    design::DesignOptions o;
    o.grid.clip = design::GridOptions::Clip::Centroid;
    o.grid.cells_across = 2;
    o.grid.anchor = design::GridOptions::Anchor::Cell;
    o.name = "cap-four";
    return design::design_from_target(design::spherical_cap(500.0, 0.3, 16), o).design;
  }();
  return d;
}
const fab::PartSet& four_parts() {
  static const fab::PartSet s = fab::build_parts(four_cap(), sls_profile());
  return s;
}
const std::vector<io::Solid>& four_solids() {
  static const std::vector<io::Solid> s = fab::build_solids(four_parts());
  return s;
}
const fab::OnePiece& four_fused() {
  static const fab::OnePiece p = fab::fuse_one_piece(four_parts(), four_solids());
  return p;
}

double printed_volume(const fab::PartSet& set, const std::vector<io::Solid>& solids) {
  double v = 0;
  for (std::size_t i : fab::printed_parts(set)) v += solids[i].volume();
  return v;
}

TEST(FabOnePiece, TonguesFillTheirBeamWindowsExactlyAndNothingElseTouches) {
  const fab::PartSet& set = four_parts();
  ASSERT_EQ(four_cap().umbrellas.size(), 4u);
  const auto contacts = fab::part_contacts(set, four_solids());
  // The designed joins: each beam's arm pair with its top plate and its bottom plate.
  std::set<std::pair<std::string, std::string>> joins;
  std::map<std::string, const fab::Beam*> beam_of_join;
  for (const auto& b : set.beams) {
    const std::string top = fab::umbrella_label(b.top_umbrella) + "/plate-top";
    const std::string bot = fab::umbrella_label(b.bottom_umbrella) + "/plate-bottom";
    for (const auto& plate : {top, bot}) {
      joins.insert({b.part, plate});
      beam_of_join[b.part + " " + plate] = &b;
    }
  }
  const auto& prof = sls_profile();
  ASSERT_EQ(prof.slot_fit_mm, 0.0) << "the SLS default fuses tongue and window without a gap";
  std::set<std::pair<std::string, std::string>> touching;
  for (const auto& c : contacts) {
    EXPECT_NEAR(c.overlap_mm3, 0.0, 1e-9) << c.a << " / " << c.b;
    std::pair<std::string, std::string> key{c.a, c.b};
    if (!joins.count(key)) std::swap(key.first, key.second);
    if (joins.count(key)) {
      // The tongue passes through the t-thick beam and touches the window on its four faces:
      // two of plate thickness, two of window width (beam width − 2 slot walls).
      const fab::Beam& b = *beam_of_join.at(key.first + " " + key.second);
      const double window = b.width_mm - 2 * prof.slot_wall_mm;
      const double area = 2 * b.thickness_mm * (prof.plate_thickness_mm + window);
      EXPECT_NEAR(c.shared_area_mm2, area, 1e-6 * area) << c.a << " / " << c.b;
      EXPECT_EQ(c.distance_mm, 0.0);
      touching.insert(key);
    } else {
      EXPECT_EQ(c.shared_area_mm2, 0.0) << c.a << " / " << c.b << " touch but are not joined";
      EXPECT_GE(c.distance_mm, prof.clearance_mm - 1e-9) << c.a << " / " << c.b;
    }
  }
  EXPECT_EQ(touching, joins) << "every designed join touches";
}

TEST(FabOnePiece, FusedCapIsOneValidSolidWithThePartsVolume) {
  const fab::OnePiece& op = four_fused();
  const double sum = printed_volume(four_parts(), four_solids());
  double overlap = 0;
  for (const auto& c : fab::part_contacts(four_parts(), four_solids())) overlap += c.overlap_mm3;
  EXPECT_TRUE(op.solid.valid());
  EXPECT_EQ(op.solid.solid_count(), 1);
  EXPECT_EQ(op.solid.shell_count(), 1);
  ASSERT_EQ(op.bodies.size(), 1u);
  EXPECT_EQ(op.designed_bodies, 1);
  EXPECT_TRUE(op.connected_as_designed());
  EXPECT_EQ(op.bodies[0].parts.size(), fab::printed_parts(four_parts()).size());
  EXPECT_EQ(op.parts, 11);
  EXPECT_NEAR(op.parts_volume_mm3, sum, 1e-12 * sum);
  // Union ≤ Σ parts, and ≥ Σ parts − Σ pairwise overlaps (no three parts share a volume here).
  // The upper bound allows the volume integration's round-off (observed ~1e-9 relative).
  EXPECT_LE(op.volume_mm3, sum * (1 + 1e-8));
  EXPECT_GE(op.volume_mm3, sum - overlap - 1e-6 * sum);
  EXPECT_NEAR(op.solid.volume(), op.volume_mm3, 1e-12 * sum);
}

TEST(FabOnePiece, ADetachedPlateIsReportedAsAnotherBodyAndAnUnmadeJoin) {
  fab::PartSet set = four_parts();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < set.parts.size(); ++i)
    if (set.parts[i].name == "U000/plate-top") {
      set.parts[i].placement.origin.z() += 10.0;  // lifted off its tongue window
      moved = i;
    }
  ASSERT_EQ(set.parts[moved].name, "U000/plate-top");
  const fab::OnePiece op = fab::fuse_one_piece(set, fab::build_solids(set));
  EXPECT_TRUE(op.solid.valid());
  EXPECT_FALSE(op.connected_as_designed());
  EXPECT_EQ(op.designed_bodies, 1);
  ASSERT_EQ(op.bodies.size(), 2u);
  EXPECT_EQ(op.solid.solid_count(), 2);
  ASSERT_FALSE(op.unjoined.empty());
  for (const auto& j : op.unjoined) EXPECT_NE(j.find("U000/plate-top"), std::string::npos) << j;
  const auto lone = std::find_if(op.bodies.begin(), op.bodies.end(),
                                 [](const fab::OnePieceBody& b) { return b.parts.size() == 1; });
  ASSERT_NE(lone, op.bodies.end());
  EXPECT_EQ(lone->parts[0], "U000/plate-top");
}

TEST(FabOnePiece, FusedStlIsWatertightAndFusedStepHasOneValidProduct) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.fuse = true;
  o.stl_path = tmp.file("cap.stl");
  o.step_path = tmp.file("cap.step");
  const fab::ExportReport rep = fab::export_design(four_cap(), sls_profile(), o);
  ASSERT_TRUE(rep.fused);
  const double fused = rep.one_piece.volume_mm3;
  EXPECT_EQ(rep.one_piece.bodies.size(), 1u);

  const core::TriangleMesh m = io::read_stl_binary(o.stl_path);
  const io::MeshCheck c = io::check_mesh(m);
  EXPECT_EQ(c.boundary_edges, 0);
  EXPECT_EQ(c.non_manifold_edges, 0) << "each edge in exactly two triangles";
  EXPECT_TRUE(c.consistently_oriented());
  EXPECT_EQ(c.triangles, rep.stl_triangles);
  EXPECT_NEAR(c.volume_mm3, fused, 0.01 * fused);

  const auto back = io::read_step(o.step_path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].name, "one-piece");
  EXPECT_TRUE(back[0].solid.valid());
  EXPECT_EQ(back[0].solid.solid_count(), 1);
  EXPECT_NEAR(back[0].solid.volume(), fused, 1e-6 * fused);
}

TEST(FabOnePiece, FuseIsRefusedForCncAndWithSplitOrWithoutAPrintOutput) {
  test::TempDir tmp;
  fab::ExportOptions o;
  o.fuse = true;
  o.stl_path = tmp.file("x.stl");
  try {
    fab::export_design(four_cap(), test::cnc_profile(), o);
    ADD_FAILURE() << "--fuse accepted with a CNC profile";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("--fuse"), std::string::npos) << e.what();
  }
  o.split_stl = true;
  EXPECT_THROW(o.validate(), InvalidInput);
  o.split_stl = false;
  o.stl_path.clear();
  o.bom_csv_path = tmp.file("bom.csv");
  EXPECT_THROW(o.validate(), InvalidInput);
  EXPECT_FALSE(std::filesystem::exists(tmp.file("x.stl")));
}

}  // namespace
}  // namespace umbrella
