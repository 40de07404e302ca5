// The whole initialisation (paper §5.1) on the acceptance targets of issue #4.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include "umbrella/core/design_json.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/design/flat_svg.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/heights.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/design/sample_surfaces.hpp"

namespace umbrella::design {
namespace {

const core::Design& reference_dome() {
  static const core::Design d =
      import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz");
  return d;
}

DesignOptions dome_options() {
  DesignOptions o;
  o.params = reference_dome().params;
  o.grid.cell_size = 190.0;  // 37 cells, like the authors' dome
  o.grid.anchor = GridOptions::Anchor::Cell;
  o.grid.clip = GridOptions::Clip::Centroid;
  return o;
}

TEST(FromTarget, DomeAtTheAuthorsResolutionMatchesTheirScaleFactors) {
  const DesignResult r = design_from_target(reference_dome().target, dome_options());
  const auto& rep = r.report;
  EXPECT_EQ(rep.cells, 37);
  EXPECT_EQ(r.design.joints.size(), reference_dome().joints.size());
  EXPECT_EQ(r.design.segments.size(), reference_dome().segments.size());
  EXPECT_EQ(rep.flatten.flipped_triangles, 0);
  // The authors: σ 3.95 .. 7.24 (ratio 1.835).
  EXPECT_NEAR(rep.sigma_min, 3.946, 0.001);
  EXPECT_NEAR(rep.sigma_max, 7.24, 0.3);
  EXPECT_NEAR(rep.sigma_ratio(), 1.835, 0.07);
  EXPECT_TRUE(rep.clamped_cells.empty());
  EXPECT_NEAR(rep.target_scale, 1.0, 0.1);  // the authors' target size is nearly reproduced
  EXPECT_NO_THROW(core::validate(r.design));
  // Targets are centred: the plate targets' mean is the origin (where the rest structure is).
  core::Vec3 mean = core::Vec3::Zero();
  for (const auto& u : r.design.umbrellas) mean += *u.plate_target;
  EXPECT_LT((mean / 37.0).norm(), 1e-9);
  // The target mesh moved with its targets: a plate target lies on the target surface's bbox.
  const auto box = core::bounding_box(r.design.target.vertices);
  EXPECT_LE(r.design.umbrellas[0].plate_target->z(), box.hi.z() + 1e-9);
  EXPECT_GE(r.design.umbrellas[0].plate_target->z(), box.lo.z() - 1e-9);
  // Heights follow σ; targets exist for every X-joint and umbrella.
  for (const auto& u : r.design.umbrellas) {
    EXPECT_NEAR(u.top_height, 0.5 * full_height_from_scale(u.scale_factor, r.design.params), 1e-9);
    EXPECT_TRUE(u.plate_target.has_value());
  }
  for (const auto& j : r.design.joints) {
    if (j.kind == core::JointKind::XJoint) {
      EXPECT_TRUE(j.target.has_value());
    }
  }
}

TEST(FromTarget, CornerClipStaysInsideAndCoversLess) {
  DesignOptions o = dome_options();
  o.grid.clip = GridOptions::Clip::Corners;
  o.grid.cell_size = 150.0;
  const DesignResult r = design_from_target(reference_dome().target, o);
  EXPECT_EQ(r.report.cells, 37);
  EXPECT_LT(r.report.sigma_ratio(), 1.7);
  EXPECT_GT(r.report.sigma_ratio(), 1.4);
}

TEST(FromTarget, CapBeyondAHemisphereDesignsWithoutFlips) {
  DesignOptions o;
  o.grid.cells_across = 8;
  o.grid.clip = GridOptions::Clip::Centroid;
  const DesignResult r = design_from_target(spherical_cap(600.0, 0.7, 24), o);
  EXPECT_EQ(r.report.flatten.flipped_triangles, 0);
  EXPECT_GT(r.report.sigma_ratio(), 2.0);  // a hemisphere's rim/centre ratio is 2; 0.7 goes beyond it
  EXPECT_LT(r.report.sigma_ratio(), 4.5);
  EXPECT_NO_THROW(core::validate(r.design));
  std::cout << "cap 0.7: " << r.report.cells << " cells, sigma " << r.report.sigma_min << " .. "
            << r.report.sigma_max << " ratio " << r.report.sigma_ratio() << "\n";
}

TEST(FromTarget, BoundaryArmsAndSaddle) {
  DesignOptions o;
  o.grid.cells_across = 7;
  o.boundary_arms = BoundaryArms::Keep;
  const DesignResult r = design_from_target(saddle(500.0, 80.0, 20), o);
  EXPECT_NO_THROW(core::validate(r.design));
  EXPECT_EQ(r.design.count(core::JointKind::PlateEdgeRigid), 0u);
  int boundary = 0;
  for (const auto& j : r.design.joints) boundary += j.boundary;
  EXPECT_GT(boundary, 0);
  // Round trip through the design file.
  const std::string path = testing::TempDir() + "/saddle_design.json";
  core::write_design(r.design, path);
  const core::Design back = core::read_design(path);
  EXPECT_EQ(back.joints.size(), r.design.joints.size());
  EXPECT_EQ(back.count(core::JointKind::XJoint), r.design.count(core::JointKind::XJoint));
}

TEST(FromTarget, KeepTargetSizeClampsAndNamesLowCells) {
  DesignOptions o;
  o.scale_policy = ScalePolicy::KeepTargetSize;
  o.grid.cells_across = 6;
  // A 300 mm cap with 6 cells across: footprints expand by only ~1.4, far below σ(H_min) ≈ 3.9.
  const DesignResult r = design_from_target(spherical_cap(300.0, 0.3, 16), o);
  EXPECT_EQ(static_cast<int>(r.report.clamped_cells.size()), r.report.cells);
  ASSERT_FALSE(r.report.warnings.empty());
  EXPECT_NE(r.report.warnings.back().find("were raised to it: 0, 1, 2"), std::string::npos)
      << r.report.warnings.back();
  EXPECT_DOUBLE_EQ(r.report.target_scale, 1.0);
}

TEST(FromTarget, SvgStatesUnitsAndScaleFactors) {
  DesignOptions o;
  o.grid.cells_across = 5;
  const DesignResult r = design_from_target(spherical_cap(400.0, 0.5, 12), o);
  const std::string path = testing::TempDir() + "/flat.svg";
  write_flat_svg(path, r);
  std::ifstream in(path);
  const std::string svg((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(svg.find("units: mm"), std::string::npos);
  EXPECT_NE(svg.find("umbrella 0: sigma"), std::string::npos);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
}

TEST(FromTarget, WithoutPivotsArmsAreFullHeight) {
  DesignOptions o;
  o.params.pivots = false;
  o.grid.cells_across = 5;
  const DesignResult r = design_from_target(spherical_cap(400.0, 0.5, 12), o);
  EXPECT_NO_THROW(core::validate(r.design));
  EXPECT_NEAR(r.report.rest_edge, 30.0, 1e-12);
  for (std::size_t s = 0; s < r.design.segments.size(); ++s) {
    const auto& seg = r.design.segments[s];
    if (seg.label != "TA") continue;
    const int u = r.design.joints[seg.joints[0]].umbrellas[0];
    EXPECT_NEAR(core::segment_rest_length(r.design, static_cast<int>(s)), r.design.umbrellas[u].top_height,
                1e-9);
  }
}

TEST(FromTarget, BadOptionsAreRejected) {
  DesignOptions o;
  o.params.thickness = -1;
  try {
    design_from_target(spherical_cap(400.0, 0.5, 6), o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "thickness must be > 0 mm, got -1");
  }
}

}  // namespace
}  // namespace umbrella::design
