// spatial::TriangleTree: the tree's closest point is the exhaustive minimum over all triangles,
// and a hint (a nearby query's answer) changes nothing but the search.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "umbrella/spatial/triangle_tree.hpp"

namespace umbrella {
namespace {

using core::Vec3;

// A wavy 12 x 9 grid surface (two triangles per cell), 100 x 80 mm.
core::TriangleMesh wavy_grid() {
  core::TriangleMesh m;
  const int nx = 12, ny = 9;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = 100.0 * i / nx, y = 80.0 * j / ny;
      m.vertices.emplace_back(x, y, 6 * std::sin(x / 17) * std::cos(y / 13));
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

TEST(SpatialTriangleTree, ClosestIsTheExhaustiveMinimumWithOrWithoutAHint) {
  const core::TriangleMesh m = wavy_grid();
  const spatial::TriangleTree tree(m.vertices, m.faces);
  ASSERT_EQ(tree.faces(), static_cast<int>(m.faces.size()));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-20, 120), y(-20, 100), z(-15, 15);
  spatial::TriangleTree::Hit previous;
  for (int k = 0; k < 300; ++k) {
    const Vec3 q(x(rng), y(rng), z(rng));
    const spatial::TriangleTree::Hit h = tree.closest(q);
    ASSERT_GE(h.face, 0);
    double best = 1e300;
    for (int f = 0; f < tree.faces(); ++f) best = std::min(best, (tree.closest_on_face(f, q) - q).norm());
    EXPECT_NEAR((h.point - q).norm(), best, 1e-9) << "query " << q.transpose();
    EXPECT_LT((tree.closest_on_face(h.face, q) - h.point).norm(), 1e-9) << "the point lies on its face";
    if (k > 0) {
      const spatial::TriangleTree::Hit hinted = tree.closest(q, previous.face, previous.point);
      EXPECT_NEAR((hinted.point - q).norm(), best, 1e-9) << "hinted query " << q.transpose();
    }
    previous = h;
  }
}

}  // namespace
}  // namespace umbrella
