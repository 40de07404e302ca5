#pragma once
// Small designs made from the analytic sample targets (design::design_from_target), for tests
// that must deploy in seconds: 1, 2 or 4 umbrellas on a shallow cap, and variants with extreme
// parameters (heights, thickness, separation, very tall umbrellas).
#include <cmath>
#include <string>

#include "umbrella/core/design.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate::test_designs {

/// How the grid is laid over the flattened cap (all with centroid clipping).
enum class Layout {
  One,   ///< one cell centred on the cap (1 umbrella)
  Two,   ///< two cells sharing an edge through the centre (2 umbrellas)
  Four,  ///< a centre cell and its three neighbours (4 umbrellas)
};

inline design::DesignOptions cap_options(Layout layout) {
  design::DesignOptions o;
  o.grid.clip = design::GridOptions::Clip::Centroid;
  switch (layout) {
    case Layout::One:
      o.grid.cells_across = 1;
      o.grid.anchor = design::GridOptions::Anchor::Cell;
      break;
    case Layout::Two:
      // A grid vertex at the centre shifted by half an edge: the shared edge's midpoint sits at
      // the centre, and only the two cells on either side of it have their centroids inside.
      o.grid.cell_size = 400.0;
      o.grid.offset = core::Vec2(-200.0, 0.0);
      break;
    case Layout::Four:
      o.grid.cells_across = 2;
      o.grid.anchor = design::GridOptions::Anchor::Cell;
      break;
  }
  return o;
}

/// A design on a spherical cap of a 500 mm sphere (the sample targets' cap_<ratio>.obj).
inline core::Design cap_design(const design::DesignOptions& o, double height_ratio = 0.3) {
  return design::design_from_target(design::spherical_cap(500.0, height_ratio, 16), o).design;
}
inline core::Design cap_design(Layout layout, double height_ratio = 0.3) {
  return cap_design(cap_options(layout), height_ratio);
}

/// Plate separation of umbrella u along its axis a = (n_t − n_b)/|n_t − n_b|, mm.
inline double plate_separation_mm(const Model& m, int u) {
  const auto& um = m.design().umbrellas[u];
  const Vec3 a = (m.joint_normal(um.top_joint) - m.joint_normal(um.bottom_joint)).normalized();
  return m.length_scale() * a.dot(m.joint_position(um.top_joint) - m.joint_position(um.bottom_joint));
}

}  // namespace umbrella::simulate::test_designs
