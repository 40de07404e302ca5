// io::fuse and io::contact on boxes whose answers are known exactly: touching, overlapping and
// separated blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "umbrella/core/error.hpp"
#include "umbrella/io/step_solid.hpp"

namespace umbrella {
namespace {

// Axis-aligned box [x0, x1] × [y0, y1] × [z0, z1], mm.
io::Solid box(double x0, double y0, double z0, double x1, double y1, double z1) {
  io::Region2 r;
  r.outer.points = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  return io::extrude(r, io::Placement{}, z0, z1, "box");
}

TEST(IoContact, TouchingBoxesShareTheirCommonFacePatchAndDoNotOverlap) {
  // b sits on a's top face, shifted so that only a 6 × 4 patch coincides.
  const io::Solid a = box(0, 0, 0, 10, 4, 2);
  const io::Solid b = box(4, 0, 2, 14, 4, 5);
  const io::SolidContact c = io::contact(a, b, 1e-4, "touch");
  EXPECT_NEAR(c.overlap_mm3, 0.0, 1e-9);
  EXPECT_NEAR(c.shared_area_mm2, 6.0 * 4.0, 1e-9);
  EXPECT_EQ(c.distance_mm, 0.0);
}

TEST(IoContact, OverlappingBoxesReportTheIntersectionVolume) {
  const io::Solid a = box(0, 0, 0, 10, 10, 10);
  const io::Solid b = box(7, 8, 9, 20, 20, 20);
  const io::SolidContact c = io::contact(a, b, 1e-4, "overlap");
  EXPECT_NEAR(c.overlap_mm3, 3.0 * 2.0 * 1.0, 1e-9);
  EXPECT_NEAR(c.shared_area_mm2, 0.0, 1e-12);
}

TEST(IoContact, SeparatedBoxesReportTheirDistance) {
  const io::Solid a = box(0, 0, 0, 1, 1, 1);
  const io::Solid b = box(1.8, 0, 0, 3, 1, 1);
  const io::SolidContact c = io::contact(a, b, 1e-4, "apart");
  EXPECT_EQ(c.overlap_mm3, 0.0);
  EXPECT_EQ(c.shared_area_mm2, 0.0);
  EXPECT_NEAR(c.distance_mm, 0.8, 1e-9);
}

TEST(IoFuse, TouchingAndOverlappingBoxesBecomeOneValidSolid) {
  const io::Solid a = box(0, 0, 0, 10, 4, 2);
  const io::Solid b = box(4, 0, 2, 14, 4, 5);   // touches a on a face patch
  const io::Solid c = box(12, 1, 4, 16, 3, 8);  // overlaps b by 2 × 2 × 1
  const io::FuseResult r = io::fuse({a, b, c}, {}, "boxes");
  ASSERT_EQ(r.bodies.size(), 1u);
  EXPECT_TRUE(r.shape.valid());
  EXPECT_EQ(r.shape.solid_count(), 1);
  EXPECT_EQ(r.bodies[0].shells, 1);
  EXPECT_EQ(r.bodies[0].inputs, (std::vector<int>{0, 1, 2}));
  const double sum = a.volume() + b.volume() + c.volume();
  EXPECT_NEAR(r.shape.volume(), sum - 4.0, 1e-9 * sum);
}

TEST(IoFuse, GluedTouchingBoxesGiveTheSameSolid) {
  // Gluing skips the face/face intersection: valid here because a and b only touch.
  const io::Solid a = box(0, 0, 0, 10, 4, 2);
  const io::Solid b = box(4, 0, 2, 14, 4, 5);
  io::FuseOptions o;
  o.glue = true;
  const io::FuseResult r = io::fuse({a, b}, o, "glued");
  ASSERT_EQ(r.bodies.size(), 1u);
  EXPECT_TRUE(r.shape.valid());
  EXPECT_EQ(r.bodies[0].shells, 1);
  EXPECT_NEAR(r.shape.volume(), a.volume() + b.volume(), 1e-9);
}

TEST(IoFuse, SeparateBoxesStaySeparateBodiesEachWithItsInputs) {
  const io::Solid a = box(0, 0, 0, 1, 1, 1);
  const io::Solid b = box(5, 0, 0, 6, 1, 1);
  const io::Solid c = box(1, 0, 0, 2, 1, 1);  // touches a
  const io::FuseResult r = io::fuse({a, b, c}, {}, "boxes");
  ASSERT_EQ(r.bodies.size(), 2u);
  EXPECT_TRUE(r.shape.valid());
  EXPECT_EQ(r.shape.solid_count(), 2);
  std::vector<std::vector<int>> inputs;
  for (const auto& body : r.bodies) inputs.push_back(body.inputs);
  std::sort(inputs.begin(), inputs.end());
  EXPECT_EQ(inputs, (std::vector<std::vector<int>>{{0, 2}, {1}}));
  EXPECT_NEAR(r.shape.volume(), 3.0, 1e-9);
}

TEST(IoFuse, BadFuzzyValueIsRefusedNamingTheField) {
  io::FuseOptions o;
  o.fuzzy_mm = 0;
  try {
    io::fuse({box(0, 0, 0, 1, 1, 1)}, o, "x");
    FAIL() << "fuzzy 0 accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("fuzzy_mm"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace umbrella
