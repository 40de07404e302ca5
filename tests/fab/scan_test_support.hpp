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

inline SyntheticScan make_scan(const core::TriangleMesh& target, const ScanRecipe& rc, unsigned seed) {
  return fab::synthetic_scan(target, rc, seed);
}

/// Angle (degrees) of the rotation between two rotation matrices.
inline double angle_between_deg(const core::Mat3& a, const core::Mat3& b) {
  return fab::rotation_angle_deg(a, b);
}

}  // namespace umbrella::test
