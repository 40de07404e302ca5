// The dome designed from samples/targets/hemisphere.obj (37 umbrellas) reaches a state at the
// default tolerance 1e-8 where no trial step can show an energy decrease (|g| ≈ 2.5e-8, the
// predicted decrease below the energy's precision). The solver must call that convergence to
// round-off, say so, and keep a genuine line-search failure a failure.
#include <gtest/gtest.h>

#include "umbrella/design/from_target.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {
namespace {

TEST(NewtonRoundOff, DesignedDomeConvergesAtTheDefaultTolerance) {
  design::DesignOptions o;
  o.grid.cell_size = 190;
  o.grid.anchor = design::GridOptions::Anchor::Cell;
  o.grid.clip = design::GridOptions::Clip::Centroid;
  const core::Design d = design::design_from_target(
                             io::read_triangle_mesh(UMBRELLA_SOURCE_DIR "/samples/targets/hemisphere.obj"), o)
                             .design;
  ASSERT_EQ(d.umbrellas.size(), 37u);
  Model m(d);
  const DeploymentOptions opt;  // tolerance 1e-8
  const DeploymentReport r = deploy(m, opt);
  ASSERT_TRUE(r.converged) << r.reason;
  for (const auto& round : r.rounds) {
    EXPECT_TRUE(round.converged) << round.reason;
    if (round.reason.find("round-off") != std::string::npos) {
      EXPECT_LT(round.gradient_norm, 100 * opt.newton.gradient_tolerance);
    }
  }
  EXPECT_NEAR(r.deviation.max_rel, 0.01862, 2e-4);
}

}  // namespace
}  // namespace umbrella::simulate
