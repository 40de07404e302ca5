// Every bad target gets a GeometryError whose message names the problem (issue #4).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "umbrella/core/error.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/design/target_surface.hpp"

namespace umbrella::design {
namespace {
using core::TriangleMesh;
using core::Vec3;

std::string error_of(const TriangleMesh& m) {
  try {
    prepare_target(m);
  } catch (const GeometryError& e) {
    return e.what();
  }
  return "<no error>";
}

TriangleMesh flat_disk() {
  return saddle(100.0, 0.0, 4);
}

TriangleMesh octahedron() {
  TriangleMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

/// Torus grid n×n, optionally with one quad removed (a punctured torus: one boundary, one handle).
TriangleMesh torus(int n, bool puncture) {
  TriangleMesh m;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / n;
      m.vertices.emplace_back((3 + std::cos(b)) * std::cos(a), (3 + std::cos(b)) * std::sin(a), std::sin(b));
    }
  auto id = [n](int i, int j) { return (i % n) * n + (j % n); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (puncture && i == 0 && j == 0) continue;
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TEST(TargetSurface, AcceptsADiskAndReportsIt) {
  TargetCheckReport rep;
  const TriangleMesh m = prepare_target(spherical_cap(200.0, 0.5, 8), {}, &rep);
  EXPECT_EQ(rep.faces, 6 * 64);
  EXPECT_EQ(rep.boundary_vertices, 48);
  EXPECT_FALSE(rep.flipped_to_plus_z);
  EXPECT_EQ(rep.faces_reoriented, 0);
  EXPECT_NEAR(rep.area, 2 * M_PI * 100.0 * 100.0, 0.03 * 2 * M_PI * 1e4);  // hemisphere 2πR²
  EXPECT_EQ(boundary_loop(m).size(), 48u);
}

TEST(TargetSurface, ClosedSurfaceNeedsACut) {
  EXPECT_EQ(error_of(octahedron()),
            "target surface: the surface is closed (it has no boundary); cut it open, e.g. remove a cap or a "
            "strip, so "
            "that it can be flattened to a disk");
}

TEST(TargetSurface, SeveralComponents) {
  TriangleMesh m = flat_disk();
  const TriangleMesh b = flat_disk();
  const int off = static_cast<int>(m.vertices.size());
  for (const auto& v : b.vertices) m.vertices.push_back(v + Vec3(500, 0, 0));
  for (const auto& f : b.faces) m.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  EXPECT_EQ(
      error_of(m),
      "target surface: the mesh has 2 separate components (faces per component: 96, 96); give one connected "
      "surface per file");
}

TEST(TargetSurface, NonManifoldEdge) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  m.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_EQ(error_of(m),
            "target surface: 1 non-manifold edge (shared by more than two faces); the first joins vertices 0 "
            "and 1 at "
            "(0, 0, 0) mm and is shared by 3 faces");
}

TEST(TargetSurface, NonManifoldVertex) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_EQ(error_of(m),
            "target surface: 1 non-manifold vertex (faces touching only at a point); the first is vertex 0 "
            "at (0, 0, "
            "0) mm where 2 fans of faces meet");
}

TEST(TargetSurface, DegenerateAndNonFiniteGeometry) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}};
  EXPECT_EQ(error_of(m),
            "target surface: 1 degenerate (zero-area) face, the first is face 0 at (0, 0, 0) mm; remove or "
            "repair them");
  m.faces = {{0, 0, 1}};
  EXPECT_EQ(error_of(m), "target surface: face 0 is degenerate: it repeats vertex 0");
  TriangleMesh n = flat_disk();
  n.vertices[1].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_of(n), "target surface: vertex 1 has a non-finite (NaN or infinite) coordinate");
  n = flat_disk();
  n.faces[2][1] = 999;
  EXPECT_EQ(error_of(n), "target surface: face 2 names vertex 999 but there are 61");
  EXPECT_EQ(error_of(TriangleMesh{}), "target surface: the mesh has no triangles");
}

TEST(TargetSurface, HolesAreCountedAndLocated) {
  TriangleMesh m = flat_disk();
  m.faces.erase(m.faces.begin(), m.faces.begin() + 6);  // the central fan: a hexagonal hole at the centre
  EXPECT_EQ(error_of(m),
            "target surface: the surface has 2 boundary loops, i.e. 1 hole (hole 1: 6 boundary edges around "
            "(0, 0, 0) "
            "mm); fill the holes so that one boundary loop remains");
}

TEST(TargetSurface, HandleIsReported) {
  EXPECT_EQ(
      error_of(torus(8, true)),
      "target surface: the surface is not a disk: it has one boundary loop but Euler characteristic -1 (1 "
      "handle); cut the handles open");
  EXPECT_NE(error_of(torus(8, false)).find("the surface is closed"), std::string::npos);
}

TEST(TargetSurface, NonOrientableStripIsRejected) {
  // Möbius strip: a band of n quads whose last quad joins the first with a half twist.
  const int n = 12;
  TriangleMesh m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n, h = a / 2;
    for (double s : {-1.0, 1.0})
      m.vertices.emplace_back((3 + s * std::cos(h)) * std::cos(a), (3 + s * std::cos(h)) * std::sin(a),
                              s * std::sin(h));
  }
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1;
    int b0 = 2 * ((i + 1) % n), b1 = b0 + 1;
    if (i == n - 1) std::swap(b0, b1);  // the half twist
    m.faces.push_back({a0, b0, b1});
    m.faces.push_back({a0, b1, a1});
  }
  EXPECT_NE(error_of(m).find("target surface: the surface is not orientable (like a Moebius strip"),
            std::string::npos)
      << error_of(m);
}

TEST(TargetSurface, InvertedOrientationIsFixedAndReported) {
  TriangleMesh m = spherical_cap(200.0, 0.3, 6);
  for (auto& f : m.faces) std::swap(f[1], f[2]);
  TargetCheckReport rep;
  const TriangleMesh fixed = prepare_target(m, {}, &rep);
  EXPECT_TRUE(rep.flipped_to_plus_z);
  ASSERT_EQ(rep.notes.size(), 1u);
  EXPECT_EQ(rep.notes[0], "flipped all faces so that the mean normal points to +z");
  const auto& t = fixed.faces[0];
  EXPECT_GT(
      (fixed.vertices[t[1]] - fixed.vertices[t[0]]).cross(fixed.vertices[t[2]] - fixed.vertices[t[0]]).z(),
      0);

  TargetCheckOptions keep;
  keep.orient_towards_plus_z = false;
  EXPECT_FALSE([&] {
    TargetCheckReport r;
    prepare_target(m, keep, &r);
    return r.flipped_to_plus_z;
  }());
}

TEST(TargetSurface, InconsistentOrientationIsMadeConsistent) {
  TriangleMesh m = flat_disk();
  std::swap(m.faces[5][1], m.faces[5][2]);
  std::swap(m.faces[40][1], m.faces[40][2]);
  TargetCheckReport rep;
  prepare_target(m, {}, &rep);
  EXPECT_EQ(rep.faces_reoriented, 2);
  EXPECT_EQ(rep.notes.at(0), "flipped 2 faces to orient the surface consistently");
}

TEST(TargetSurface, UnusedVerticesAreDropped) {
  TriangleMesh m = flat_disk();
  m.vertices.emplace_back(1e6, 1e6, 1e6);
  TargetCheckReport rep;
  const TriangleMesh c = prepare_target(m, {}, &rep);
  EXPECT_EQ(rep.unreferenced_vertices_removed, 1);
  EXPECT_EQ(c.vertices.size(), 61u);
  EXPECT_LT(rep.bbox_diagonal, 200.0);
}

}  // namespace
}  // namespace umbrella::design
