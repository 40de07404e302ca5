// Grid overlay: equilateral cells, clip policy, controls (size, count, rotation, offset, anchor).
#include <gtest/gtest.h>

#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/design/flatten.hpp"
#include "umbrella/design/grid.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/design/target_surface.hpp"

namespace umbrella::design {
namespace {
using core::Vec2;

const Flattening& disk_flat() {
  static const Flattening f = flatten_conformal(prepare_target(saddle(400.0, 0.0, 16)));
  return f;
}

void expect_equilateral(const GridOverlay& g) {
  for (const auto& c : g.cells)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR((g.vertices[c[k]] - g.vertices[c[(k + 1) % 3]]).norm(), g.cell_size, 1e-9);
  for (const auto& c : g.cells) {
    const Vec2 a = g.vertices[c[0]], b = g.vertices[c[1]], d = g.vertices[c[2]];
    EXPECT_GT((b - a).x() * (d - a).y() - (b - a).y() * (d - a).x(), 0.0)
        << "cells must be counter-clockwise";
  }
}

TEST(Grid, CornersPolicyKeepsCellsInsideTheDisk) {
  const FlatMap map(disk_flat());
  GridOptions o;
  o.cell_size = 50.0;
  const GridOverlay g = overlay_grid(map, o);
  expect_equilateral(g);
  for (const auto& v : g.vertices) EXPECT_LE(v.norm(), 200.0 + 1e-9);
  EXPECT_GT(g.cells_outside, 0);
  // Adjacency: 3 edges per cell = 2 per shared edge + 1 per open edge.
  const auto adj = grid_adjacency(g.cells);
  EXPECT_EQ(3 * g.cells.size(), 2 * adj.neighbours.size() + adj.boundary_edges.size());
  // A vertex anchor: six cells meet at the centre.
  int at_centre = 0;
  for (const auto& c : g.cells)
    for (int v : c) at_centre += g.vertices[v].norm() < 1e-9;
  EXPECT_EQ(at_centre, 6);
}

TEST(Grid, CellsAcrossRotationOffsetAndAnchor) {
  const FlatMap map(disk_flat());
  GridOptions o;
  o.cells_across = 8;
  const GridOverlay g = overlay_grid(map, o);
  EXPECT_NEAR(g.cell_size, 400.0 * std::cos(M_PI / 60) / 8, 1.0);  // the 60-gon's width / 8
  o.rotation_deg = 17;
  const GridOverlay r = overlay_grid(map, o);
  expect_equilateral(r);
  const Vec2 e = r.vertices[r.cells[0][1]] - r.vertices[r.cells[0][0]];
  const double ang = std::fmod(std::atan2(e.y(), e.x()) * 180 / M_PI + 360.0, 60.0);
  EXPECT_NEAR(ang, 17.0, 1e-9);
  o.rotation_deg = 0;
  o.anchor = GridOptions::Anchor::Cell;
  o.offset = Vec2(3, -2);
  const GridOverlay c = overlay_grid(map, o);
  bool found = false;
  for (const auto& t : c.cells)
    found |= ((c.vertices[t[0]] + c.vertices[t[1]] + c.vertices[t[2]]) / 3.0 - Vec2(3, -2)).norm() < 1e-9;
  EXPECT_TRUE(found) << "a cell centroid must sit at the offset";
}

TEST(Grid, CentroidPolicyReachesFurther) {
  const FlatMap map(disk_flat());
  GridOptions o;
  o.cell_size = 60.0;
  const auto corners = overlay_grid(map, o);
  o.clip = GridOptions::Clip::Centroid;
  const auto centroid = overlay_grid(map, o);
  EXPECT_GT(centroid.cells.size(), corners.cells.size());
  for (const auto& t : centroid.cells)
    EXPECT_LE(((centroid.vertices[t[0]] + centroid.vertices[t[1]] + centroid.vertices[t[2]]) / 3.0).norm(),
              200.0);
}

TEST(Grid, TooLargeCellsAreAnError) {
  const FlatMap map(disk_flat());
  GridOptions o;
  o.cell_size = 1000.0;
  try {
    overlay_grid(map, o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(
        e.what(),
        "no grid cell of size 1000 fits inside the flattened surface; use a smaller cell size or more cells "
        "across");
  }
  o.cell_size = -1.0;
  EXPECT_THROW(overlay_grid(map, o), InvalidInput);
}

}  // namespace
}  // namespace umbrella::design
