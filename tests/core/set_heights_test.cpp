// Heights of the rest geometry (method-notes §1.5): OT.z = H^t, OB.z = -H^b, arm rest length
// = H - t/2 with pivots, and set_heights moves the plates so arms stay vertical (paper §3.3.4).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "reference_designs.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::core {
namespace {

// The plate an arm reaches is the plate of its T-joint end: PT = top plate, PB = bottom plate.
struct ArmEnd {
  int umbrella = -1;
  bool top = false;
};
ArmEnd plate_reached_by(const Design& d, int s) {
  for (int j : d.segments[s].joints) {
    const Joint& jt = d.joints[j];
    if (jt.kind == JointKind::TJoint) return {jt.umbrellas.at(0), jt.label == "PT"};
  }
  return {};
}

double height_of(const Design& d, const ArmEnd& e) {
  const Umbrella& u = d.umbrellas[e.umbrella];
  return e.top ? u.top_height : u.bottom_height;
}

/// Both terminal-edge midpoints of segment s, mm.
std::array<Vec3, 2> segment_ends(const Design& d, int s) {
  std::array<Vec3, 2> ends;
  for (int e = 0; e < 2; ++e) {
    const Joint& j = d.joints[d.segments[s].joints[e]];
    for (const auto* leaf : {&j.leaf_a, &j.leaf_b})
      for (const auto& a : *leaf)
        if (a.segment == s) ends[e] = j.position + a.offset;
  }
  return ends;
}

void expect_arms_are_h_minus_half_t(const Design& d) {
  ASSERT_TRUE(d.params.pivots);
  const double t = d.params.thickness;
  int arms = 0;
  for (int s = 0; s < static_cast<int>(d.segments.size()); ++s) {
    if (d.segments[s].kind != SegmentKind::Arm) continue;
    const ArmEnd e = plate_reached_by(d, s);
    ASSERT_GE(e.umbrella, 0) << "arm " << s << " has no T-joint end";
    EXPECT_NEAR(segment_rest_length(d, s), height_of(d, e) - 0.5 * t, 1e-9) << "arm " << s;
    const auto ends = segment_ends(d, s);
    EXPECT_NEAR((ends[1] - ends[0]).head<2>().norm(), 0.0, 1e-9) << "arm " << s << " is not vertical";
    ++arms;
  }
  EXPECT_GT(arms, 100);
}

TEST(RestHeights, ArmLengthIsHeightMinusHalfThicknessDome) {
  expect_arms_are_h_minus_half_t(test::dome());
}
TEST(RestHeights, ArmLengthIsHeightMinusHalfThicknessSaddle) {
  expect_arms_are_h_minus_half_t(test::saddle());
}

TEST(RestHeights, MeasuredHeightsAreStoredHeights) {
  const Design& d = test::dome();
  for (int u = 0; u < static_cast<int>(d.umbrellas.size()); ++u) {
    const RestHeights h = measured_heights(d, u);
    EXPECT_EQ(h.top, d.umbrellas[u].top_height);
    EXPECT_EQ(h.bottom, d.umbrellas[u].bottom_height);
  }
}

class SetHeights : public ::testing::Test {
 protected:
  Design d = test::dome();
  const Design& before = test::dome();
  std::vector<double> top, bottom;
  void SetUp() override {
    // Distinct heights per umbrella, some higher and some lower than the imported ones.
    for (std::size_t u = 0; u < d.umbrellas.size(); ++u) {
      top.push_back(35.0 + 0.75 * static_cast<double>(u));
      bottom.push_back(60.0 - 0.5 * static_cast<double>(u));
    }
  }
};

TEST_F(SetHeights, MeasuredHeightsEqualRequested) {
  set_heights(d, top, bottom);
  for (int u = 0; u < static_cast<int>(d.umbrellas.size()); ++u) {
    const RestHeights h = measured_heights(d, u);
    EXPECT_NEAR(h.top, top[u], 1e-12) << "umbrella " << u;
    EXPECT_NEAR(h.bottom, bottom[u], 1e-12) << "umbrella " << u;
    EXPECT_EQ(d.umbrellas[u].top_height, top[u]);
    EXPECT_EQ(d.umbrellas[u].bottom_height, bottom[u]);
  }
  validate(d);
}

TEST_F(SetHeights, ArmRestLengthsChangeByTheHeightChange) {
  set_heights(d, top, bottom);
  for (int s = 0; s < static_cast<int>(d.segments.size()); ++s) {
    const double change = segment_rest_length(d, s) - segment_rest_length(before, s);
    if (d.segments[s].kind == SegmentKind::Plate) {
      EXPECT_NEAR(change, 0.0, 1e-9) << "plate rod " << s;
      continue;
    }
    const ArmEnd e = plate_reached_by(d, s);
    EXPECT_NEAR(change, height_of(d, e) - height_of(before, e), 1e-9) << "arm " << s;
  }
  expect_arms_are_h_minus_half_t(d);
}

TEST_F(SetHeights, XJointsAndPlanPositionsDoNotMove) {
  set_heights(d, top, bottom);
  for (std::size_t i = 0; i < d.joints.size(); ++i) {
    const Vec3 delta = d.joints[i].position - before.joints[i].position;
    EXPECT_EQ(delta.head<2>().norm(), 0.0) << "joint " << i << " moved in plan";
    if (d.joints[i].kind == JointKind::XJoint) {
      EXPECT_EQ(delta.z(), 0.0) << "X-joint " << i << " moved";
    }
  }
}

TEST_F(SetHeights, CurrentHeightsAreAFixedPoint) {
  std::vector<double> t0, b0;
  for (const auto& u : before.umbrellas) {
    t0.push_back(u.top_height);
    b0.push_back(u.bottom_height);
  }
  set_heights(d, t0, b0);
  for (std::size_t i = 0; i < d.joints.size(); ++i)
    EXPECT_NEAR((d.joints[i].position - before.joints[i].position).norm(), 0.0, 1e-12) << "joint " << i;
}

TEST_F(SetHeights, WrongSizeIsRefused) {
  top.pop_back();
  try {
    set_heights(d, top, bottom);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("expected 37"), std::string::npos) << e.what();
  }
}

TEST_F(SetHeights, BadHeightIsRefusedAndDesignUnchanged) {
  for (double bad : {1.0, -5.0, std::numeric_limits<double>::quiet_NaN()}) {
    std::vector<double> b = bottom;
    b.back() = bad;  // only the last umbrella is wrong: nothing may change before the check fails
    try {
      set_heights(d, top, b);
      FAIL() << "no error for height " << bad;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("umbrella 36"), std::string::npos) << e.what();
    }
    for (std::size_t u = 0; u < d.umbrellas.size(); ++u) {
      EXPECT_EQ(d.umbrellas[u].top_height, before.umbrellas[u].top_height) << "umbrella " << u;
      EXPECT_EQ(d.umbrellas[u].bottom_height, before.umbrellas[u].bottom_height) << "umbrella " << u;
    }
    for (std::size_t i = 0; i < d.joints.size(); ++i)
      EXPECT_TRUE(d.joints[i].position == before.joints[i].position);
  }
}

}  // namespace
}  // namespace umbrella::core
