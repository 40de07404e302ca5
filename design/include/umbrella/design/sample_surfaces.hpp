#pragma once
// Analytic target surfaces the project ships (samples/targets, made by samples/make_samples) and
// the tests use. Each is a disk-like triangle mesh in mm, counter-clockwise seen from +z, meshed by
// `rings` concentric rings of 6·k vertices (6·rings² triangles).
#include "umbrella/core/geometry.hpp"

namespace umbrella::design {

/// Spherical cap of a sphere with the given diameter; `height_ratio` = cap height / diameter in
/// (0, 1) (0.5 = hemisphere). The pole is at the top (+z), the rim at the bottom. Rings are equally
/// spaced in polar angle, so triangles are nearly uniform on the sphere.
core::TriangleMesh spherical_cap(double diameter_mm, double height_ratio, int rings = 24);

/// Saddle z = h·(x² − y²)/r² over a disk of the given diameter.
core::TriangleMesh saddle(double diameter_mm, double height_mm, int rings = 24);

/// "Hills": z = h·cos(π x / λ)·cos(π y / λ) + a gentle dome, over a disk; `waves` humps across.
core::TriangleMesh hills(double diameter_mm, double height_mm, int waves = 2, int rings = 24);

}  // namespace umbrella::design
