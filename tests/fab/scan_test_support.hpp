#pragma once
// Synthetic scans for the scan-validation tests: the generator lives in fab/ (fab::synthetic_scan,
// shared with `umbrella-fab bench validate`); these are the names the tests use. <random> and
// friends stay included: the tests draw their own point sets (blobs, spheres) too.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/fab/scan/scan_validation.hpp"
#include "umbrella/fab/scan/synthetic_scan.hpp"

namespace umbrella::test {

using SyntheticScan = fab::SyntheticScan;
using ScanRecipe = fab::SyntheticScanRecipe;

inline core::TriangleMesh analytic_saddle(double size = 200, int nx = 90, int ny = 70) {
  return fab::analytic_saddle(size, nx, ny);
}

/// The saddle of issue 20: z = height (x² − y²) / radius² over a disk of `radius` (mm), from a
/// square grid of `cells` × `cells` quads (split along x = y) keeping the triangles inside the disk.
/// Grid and split are symmetric under (x, y, z) ↦ (y, x, −z) — a 180° turn about the line
/// z = 0, x = y, which maps the surface onto itself but reverses its normal — so that the mesh
/// has that symmetry exactly.
inline core::TriangleMesh symmetric_saddle(double radius = 300, double height = 120, int cells = 60) {
  core::TriangleMesh m;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      const double x = radius * (-1 + 2.0 * i / cells), y = radius * (-1 + 2.0 * j / cells);
      m.vertices.emplace_back(x, y, height * (x * x - y * y) / (radius * radius));
    }
  const auto inside = [&](int v) {
    return std::hypot(m.vertices[static_cast<std::size_t>(v)].x(),
                      m.vertices[static_cast<std::size_t>(v)].y()) <= radius * (1 + 1e-9);
  };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const int a = j * (cells + 1) + i, b = a + 1, c = a + cells + 1, d = c + 1;
      if (inside(a) && inside(b) && inside(d)) m.faces.push_back({a, b, d});
      if (inside(a) && inside(d) && inside(c)) m.faces.push_back({a, d, c});
    }
  // Without the unused grid corners (they would count in the bounding box).
  core::TriangleMesh out;
  std::vector<int> index(m.vertices.size(), -1);
  for (auto& f : m.faces)
    for (int& v : f) {
      if (index[static_cast<std::size_t>(v)] < 0) {
        index[static_cast<std::size_t>(v)] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
      }
      v = index[static_cast<std::size_t>(v)];
    }
  out.faces = std::move(m.faces);
  return out;
}

inline SyntheticScan make_scan(const core::TriangleMesh& target, const ScanRecipe& rc, unsigned seed) {
  return fab::synthetic_scan(target, rc, seed);
}

/// Angle (degrees) of the rotation between two rotation matrices.
inline double angle_between_deg(const core::Mat3& a, const core::Mat3& b) {
  return fab::rotation_angle_deg(a, b);
}

}  // namespace umbrella::test
