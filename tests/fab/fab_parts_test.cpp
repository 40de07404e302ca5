// Part geometry from the rest state: names, counts, dimensions and exact solid volumes.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "fab_test_designs.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/fab/parts/design_rules.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella {
namespace {

using test::cnc_profile;
using test::fab_dome;
using test::fab_saddle;
using test::sls_profile;

std::size_t count_kind(const fab::PartSet& s, fab::PartKind k) {
  std::size_t n = 0;
  for (const auto& p : s.parts) n += p.kind == k;
  return n;
}

TEST(FabParts, DomeHasPlatesSpacersAndOneArmPairPerXJoint) {
  const auto& d = fab_dome();
  const fab::PartSet s = fab::build_parts(d, sls_profile());
  EXPECT_EQ(count_kind(s, fab::PartKind::PlateTop), 37u);
  EXPECT_EQ(count_kind(s, fab::PartKind::PlateBottom), 37u);
  EXPECT_EQ(count_kind(s, fab::PartKind::Spacer), 37u);
  EXPECT_EQ(count_kind(s, fab::PartKind::ArmPair), 48u);
  EXPECT_EQ(s.beams.size(), 96u);  // 96 TA + 96 ANB segments = 96 beams
  std::set<std::string> names;
  for (const auto& p : s.parts) names.insert(p.name);
  EXPECT_EQ(names.size(), s.parts.size()) << "part names must be unique";
  EXPECT_TRUE(names.count("U012/plate-top"));
  EXPECT_TRUE(names.count("U036/spacer"));
  EXPECT_TRUE(names.count("X047/arm-pair"));
  EXPECT_FALSE(names.count("X048/arm-pair"));
}

TEST(FabParts, BeamLengthsFollowTheHeights) {
  const auto& d = fab_dome();
  const auto& prof = sls_profile();
  const fab::PartSet s = fab::build_parts(d, prof);
  for (const auto& b : s.beams) {
    const double Ht = d.umbrellas[b.top_umbrella].top_height;
    const double Hb = d.umbrellas[b.bottom_umbrella].bottom_height;
    // slot_wall beyond both outer plate faces: H^t + H^b + plate thickness + 2 walls.
    EXPECT_NEAR(b.piece_length_mm, Ht + Hb + prof.plate_thickness_mm + 2 * prof.slot_wall_mm, 1e-9) << b.name;
    // design rest lengths with pivots: H − t/2 (method-notes 1.5)
    EXPECT_NEAR(b.top_rest_length_mm, Ht - 1.5, 1e-6) << b.name;
    EXPECT_NEAR(b.bottom_rest_length_mm, Hb - 1.5, 1e-6) << b.name;
    EXPECT_NE(b.top_umbrella, b.bottom_umbrella) << b.name;
  }
}

TEST(FabParts, SpacerHoldsTargetSeparationBetweenPlateMidPlanes) {
  const auto& d = fab_dome();
  const fab::PartSet s = fab::build_parts(d, cnc_profile());
  EXPECT_NEAR(s.spacer_length_mm, d.params.target_spacing() - 6.0, 1e-12);  // 15 − 6 mm
  const fab::Part* sp = s.find("U000/spacer");
  ASSERT_NE(sp, nullptr);
  EXPECT_NEAR(sp->thickness(), 9.0, 1e-12);
}

// The spacers are located (issue 18's spacer check: the arms push the plates sideways by up to
// about 7x the compression, beyond friction): each plate of the SLS profile has a round socket in its
// inner face around the spacer's hexagon, and the spacer is longer by both sockets' depths.
TEST(FabParts, SlsPlatesHaveSocketsThatLocateBothEndsOfTheSpacer) {
  const auto& d = fab_dome();
  const fab::ProcessProfile prof = sls_profile();
  const double depth = prof.spacer_socket_depth_mm, Tp = prof.plate_thickness_mm;
  ASSERT_GT(depth, 0);
  const fab::PartSet s = fab::build_parts(d, prof);
  EXPECT_NEAR(s.spacer_length_mm, d.params.target_spacing() - Tp + 2 * depth, 1e-12);
  const double corner = prof.spacer_width_mm / std::sqrt(3.0);
  int plates = 0;
  for (const auto& p : s.parts) {
    if (p.kind == fab::PartKind::Spacer) {
      // Its foot sits at the bottom of the bottom plate's socket.
      const fab::Part* bottom = s.find(fab::umbrella_label(p.umbrella) + "/plate-bottom");
      ASSERT_NE(bottom, nullptr);
      EXPECT_NEAR(p.placement.origin.z() + p.z0, bottom->placement.origin.z() + bottom->z1 - depth, 1e-9);
      EXPECT_NEAR(p.thickness(), s.spacer_length_mm, 1e-12);
      continue;
    }
    if (p.kind != fab::PartKind::PlateTop && p.kind != fab::PartKind::PlateBottom) continue;
    ++plates;
    ASSERT_EQ(p.pockets.size(), 1u) << p.name;
    const fab::Pocket& pk = p.pockets.front();
    EXPECT_EQ(pk.kind, "spacer-socket");
    EXPECT_EQ(pk.from_positive_face, p.kind == fab::PartKind::PlateBottom) << p.name << ": the inner face";
    EXPECT_NEAR(pk.depth_mm, depth, 1e-12);
    // Round, centred on the plate centre, around the hexagon's corners with the clearance.
    double rmin = 1e300, rmax = 0;
    for (const auto& q : pk.region.outer.points)
      rmin = std::min(rmin, q.norm()), rmax = std::max(rmax, q.norm());
    EXPECT_GE(rmin, corner + prof.spacer_socket_clearance_mm - 1e-9) << p.name;
    EXPECT_LT(rmax, corner + prof.spacer_socket_clearance_mm + 0.05) << p.name;
    EXPECT_NEAR(pk.removed_area_mm2, io::area(pk.region), 1e-9);
  }
  EXPECT_EQ(plates, 2 * static_cast<int>(d.umbrellas.size()));
  // The socket's floor is checked as a wall; a socket deeper than half the plate is refused.
  const fab::DesignRuleReport rules = fab::check_design_rules(s, prof);
  int floors = 0;
  for (const auto& c : rules.checks)
    if (c.rule == "socket_floor") {
      ++floors;
      EXPECT_TRUE(c.pass) << c.part;
      EXPECT_NEAR(c.measured_mm, Tp - depth, 1e-12);
    }
  EXPECT_EQ(floors, plates);
  fab::ProcessProfile deep = prof;
  deep.spacer_socket_depth_mm = 0.6 * Tp;
  EXPECT_THROW(deep.validate(), InvalidInput);
  fab::ProcessProfile none = prof;
  none.spacer_socket_depth_mm = 0;
  for (const auto& p : fab::build_parts(d, none).parts) {
    if (p.kind == fab::PartKind::PlateTop || p.kind == fab::PartKind::PlateBottom) {
      EXPECT_TRUE(p.pockets.empty());
    }
  }
}

TEST(FabParts, ArmPairsHaveOneClipWindowPerBeamEndAndPlatesOneTonguePerArm) {
  const auto& d = fab_dome();
  const fab::PartSet s = fab::build_parts(d, cnc_profile());
  std::map<std::string, int> beams;
  for (const auto& b : s.beams) ++beams[b.part];
  for (const auto& p : s.parts) {
    if (p.kind == fab::PartKind::ArmPair) {
      EXPECT_EQ(static_cast<int>(p.outline.holes.size()), 2 * beams[p.name]) << p.name;
    }
    if (p.kind == fab::PartKind::PlateTop || p.kind == fab::PartKind::PlateBottom) {
      EXPECT_TRUE(p.outline.holes.empty()) << p.name;
      EXPECT_NEAR(p.thickness(), 6.0, 1e-12);
    }
  }
}

class FabSolids : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(FabSolids, EverySolidIsValidWithTheAnalyticVolume) {
  const auto& [design_name, profile_name] = GetParam();
  const auto& d = design_name == "dome" ? fab_dome() : fab_saddle();
  const auto& prof = profile_name == "sls" ? sls_profile() : cnc_profile();
  const fab::PartSet s = fab::build_parts(d, prof);
  const std::vector<io::Solid> solids = fab::build_solids(s);
  ASSERT_EQ(solids.size(), s.parts.size());
  // build_solids already ran BRepCheck_Analyzer on every solid (it throws naming an invalid part).
  for (std::size_t i = 0; i < solids.size(); ++i) {
    EXPECT_EQ(solids[i].solid_count(), 1) << s.parts[i].name;
    const double va = s.parts[i].analytic_volume();
    EXPECT_NEAR(solids[i].volume(), va, 1e-6 * va) << s.parts[i].name;
  }
}

// dome/sls is covered after a STEP round trip (FabExport.StepRoundTrip...), saddle/cnc through the CLI.
INSTANTIATE_TEST_SUITE_P(DomeSaddle, FabSolids,
                         ::testing::Values(std::make_tuple("dome", "cnc"), std::make_tuple("saddle", "sls")));

TEST(FabParts, XHingePocketLeavesTheFlexureThickness) {
  const fab::PartSet s = fab::build_parts(fab_dome(), cnc_profile());
  const fab::Part* a = s.find("X000/arm-pair");
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->pockets.size(), 1u);  // cnc-pp-pmma mills only the X flexure
  EXPECT_EQ(a->pockets[0].kind, "x-hinge");
  EXPECT_NEAR(a->pockets[0].depth_mm, 2.6, 1e-12);
  EXPECT_NEAR(a->thickness() - a->pockets[0].depth_mm, 0.4, 1e-12);
  // bridge between the beams: 2·arm_joint_offset − w = 15 mm long, x_hinge_length = 4 mm high
  EXPECT_NEAR(a->pockets[0].removed_area_mm2, 15.0 * 4.0, 1e-6);
}

}  // namespace
}  // namespace umbrella
