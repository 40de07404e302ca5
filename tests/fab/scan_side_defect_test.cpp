// Issue 20: the side of the surface and coherent local defects. Seeded synthetic scans, randomly
// posed, with a bump or a dent covering 10–20 % of the target's area, 7σ of the noise high (the
// issue's 6 mm on its saddle): the robust final fit must read the defect at ≥ 90 % of its height
// with the right sign, and a symmetric target that cannot tell its two sides apart must be
// reported as ambiguous unless --side decides.
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>

#include "scan_test_support.hpp"
#include "scan_test_targets.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"

namespace umbrella {
namespace {
using core::Vec3;
using ::umbrella::test::make_scan;
using ::umbrella::test::ScanRecipe;

const core::TriangleMesh& dome() {
  return ::umbrella::test::reference_dome_target();
}
const core::TriangleMesh& asymmetric_saddle() {
  return ::umbrella::test::default_analytic_saddle();
}
const core::TriangleMesh& symmetric_saddle() {
  static const core::TriangleMesh m = ::umbrella::test::symmetric_saddle();
  return m;
}

struct DefectCase {  // printed by the test names below
  const char* target;
  unsigned seed;
  double area_share;
  double height_sigmas;  ///< signed: > 0 a bump, < 0 a dent
};

void PrintTo(const DefectCase& c, std::ostream* os) {
  *os << c.target << " seed " << c.seed << " share " << c.area_share << " height " << c.height_sigmas << "σ";
}

const core::TriangleMesh& target_named(const std::string& name) {
  if (name == "dome") return dome();
  if (name == "saddle") return symmetric_saddle();
  return asymmetric_saddle();
}

/// Mean signed deviation of the defect's points / the defect's height.
double defect_reading(const fab::ScanValidationReport& r, const ::umbrella::test::SyntheticScan& s) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    if (s.in_defect[i]) {
      sum += r.signed_distance[i];
      ++n;
    }
  EXPECT_GT(n, 0u);
  return sum / static_cast<double>(std::max<std::size_t>(n, 1)) / s.defect_height_mm;
}

ScanRecipe defect_recipe(const DefectCase& c) {
  ScanRecipe rc;
  // The whole surface seen, so that the defect is 10–20 % of the scan as well as of the target (at
  // the default 60 % coverage a 20 % defect is a third of the scan: see the README on the limits).
  rc.coverage = 1.0;
  rc.defect_area_share = c.area_share;
  rc.defect_height_rel = c.height_sigmas * rc.noise_rel;
  return rc;
}

/// Whether the true pose keeps the scan's input orientation (the target's up axis z turned by less
/// than 90°): then --side keep is the right answer on the symmetric saddle, else --side flip.
bool truth_keeps_up(const ::umbrella::test::SyntheticScan& s) {
  return Vec3::UnitZ().dot(s.truth.rotation * Vec3::UnitZ()) > 0;
}

class DefectScan : public ::testing::TestWithParam<DefectCase> {};

TEST_P(DefectScan, ReadsAtItsHeightWithTheRightSign) {
  const DefectCase c = GetParam();
  const core::TriangleMesh& target = target_named(c.target);
  const auto s = make_scan(target, defect_recipe(c), c.seed);
  ASSERT_EQ(s.in_defect.size(), s.points.size());
  fab::ScanValidationOptions o;
  if (std::string(c.target) == "saddle") {
    // Its two sides fit alike (a symmetry that reverses the normal): ambiguous by itself ...
    try {
      fab::validate_scan(s.points, target, o);
      ADD_FAILURE() << "the symmetric saddle was not reported as ambiguous";
    } catch (const fab::AmbiguousSide& e) {
      EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos);
      // ... and one of the two poses named is the truth, up to the half turn about z that keeps
      // the saddle's orientation (an equivalent pose).
      double nearest = 360;
      for (const auto& pose : e.poses)
        for (const double turn : {0.0, M_PI}) {
          const core::Mat3 Rz = Eigen::AngleAxisd(turn, Vec3::UnitZ()).toRotationMatrix();
          nearest =
              std::min(nearest, ::umbrella::test::angle_between_deg(pose.rotation, Rz * s.truth.rotation));
        }
      EXPECT_LT(nearest, 1.0);
    }
    // ... and resolved by --side.
    const bool keep = truth_keeps_up(s);
    o.side = keep ? fab::SidePolicy::Keep : fab::SidePolicy::Flip;
    const auto r = fab::validate_scan(s.points, target, o);
    EXPECT_EQ(r.registration.side_decision, keep ? "keep" : "flip");
    const double reading = defect_reading(r, s);
    RecordProperty("defect_reading", std::to_string(reading));
    EXPECT_GE(reading, 0.9);
    EXPECT_LE(reading, 1.1);
    // The other side reads the defect with the wrong sign: the choice matters.
    o.side = keep ? fab::SidePolicy::Flip : fab::SidePolicy::Keep;
    EXPECT_LT(defect_reading(fab::validate_scan(s.points, target, o), s), -0.9);
    return;
  }
  const auto r = fab::validate_scan(s.points, target, o);
  const double reading = defect_reading(r, s);
  RecordProperty("defect_reading", std::to_string(reading));
  EXPECT_EQ(r.registration.side_decision, "data");
  EXPECT_GE(reading, 0.9);
  EXPECT_LE(reading, 1.1);
  EXPECT_NEAR(r.registration.transform.scale / s.truth.scale, 1.0, 0.01);
  // The report's signed extremes: the defect's side holds the extreme of its sign.
  const double extreme = c.height_sigmas > 0 ? r.deviation_all.max_signed : -r.deviation_all.min_signed;
  EXPECT_GT(extreme, 0.9 * std::abs(s.defect_height_mm));
}

// Asymmetric seed 3 at 20 %: the pose stayed in the compromise the defect pulls it into (read
// 0.26) until the patch hypotheses were settled by IRLS before being judged.
INSTANTIATE_TEST_SUITE_P(
    Targets, DefectScan,
    ::testing::Values(DefectCase{"asymmetric", 3, 0.20, +7}, DefectCase{"asymmetric", 7, 0.15, -7},
                      DefectCase{"asymmetric", 11, 0.10, +7}, DefectCase{"dome", 11, 0.20, +7},
                      DefectCase{"dome", 13, 0.15, -7}, DefectCase{"dome", 18, 0.10, -7},
                      DefectCase{"saddle", 5, 0.20, +7}, DefectCase{"saddle", 8, 0.12, -7}),
    [](const ::testing::TestParamInfo<DefectCase>& info) {
      const DefectCase& c = info.param;
      return std::string(c.target) + "_seed" + std::to_string(c.seed) + "_share" +
             std::to_string(static_cast<int>(std::lround(100 * c.area_share))) +
             (c.height_sigmas > 0 ? "_bump" : "_dent");
    });

}  // namespace
}  // namespace umbrella
