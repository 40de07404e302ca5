#include "umbrella/design/sample_surfaces.hpp"

#include <cmath>
#include <functional>

#include "umbrella/core/error.hpp"

namespace umbrella::design {
using core::Vec2;
using core::Vec3;

namespace {

/// Disk of unit radius: ring k (k = 0..rings) of 6k vertices at radius k/rings (ring 0 = centre),
/// triangulated between consecutive rings by advancing along whichever ring is behind in angle.
/// `map` sends (radius fraction ρ, angle φ) to 3D.
core::TriangleMesh ring_disk(int rings, const std::function<Vec3(double, double)>& map) {
  UMBRELLA_REQUIRE(rings >= 1 && rings <= 500, "rings must lie in [1, 500], got ", rings);
  core::TriangleMesh m;
  std::vector<int> start(rings + 1);
  for (int k = 0; k <= rings; ++k) {
    start[k] = static_cast<int>(m.vertices.size());
    const int n = k == 0 ? 1 : 6 * k;
    for (int i = 0; i < n; ++i) m.vertices.push_back(map(static_cast<double>(k) / rings, 2 * M_PI * i / n));
  }
  for (int k = 1; k <= rings; ++k) {
    const int n_in = k == 1 ? 1 : 6 * (k - 1), n_out = 6 * k;
    if (k == 1) {
      for (int o = 0; o < n_out; ++o) m.faces.push_back({start[0], start[1] + o, start[1] + (o + 1) % n_out});
      continue;
    }
    int i = 0, o = 0;  // vertices consumed on the inner and outer rings
    auto inner = [&](int a) { return start[k - 1] + (a % n_in); };
    auto outer = [&](int a) { return start[k] + (a % n_out); };
    while (i < n_in || o < n_out) {
      // Angle of the next vertex on each ring; advance the one that lags behind.
      const double ai = static_cast<double>(i + 1) / n_in;
      const double ao = static_cast<double>(o + 1) / n_out;
      if (o < n_out && (i >= n_in || ao <= ai)) {
        m.faces.push_back({inner(i), outer(o), outer(o + 1)});
        ++o;
      } else {
        m.faces.push_back({inner(i), outer(o), inner(i + 1)});
        ++i;
      }
    }
  }
  return m;
}

}  // namespace

core::TriangleMesh spherical_cap(double diameter_mm, double height_ratio, int rings) {
  UMBRELLA_REQUIRE(diameter_mm > 0, "cap diameter must be > 0 mm");
  UMBRELLA_REQUIRE(height_ratio > 0 && height_ratio < 1, "cap height ratio must lie in (0, 1), got ",
                   height_ratio);
  const double R = 0.5 * diameter_mm;
  const double theta_rim = std::acos(1.0 - 2.0 * height_ratio);  // polar angle of the rim
  return ring_disk(rings, [&](double rho, double phi) {
    const double th = rho * theta_rim;
    // Pole on top (+z); the rim lies in the plane z = 0.
    return Vec3(R * std::sin(th) * std::cos(phi), R * std::sin(th) * std::sin(phi),
                R * (std::cos(th) - std::cos(theta_rim)));
  });
}

core::TriangleMesh saddle(double diameter_mm, double height_mm, int rings) {
  UMBRELLA_REQUIRE(diameter_mm > 0, "saddle diameter must be > 0 mm");
  const double R = 0.5 * diameter_mm;
  return ring_disk(rings, [&](double rho, double phi) {
    const double x = R * rho * std::cos(phi), y = R * rho * std::sin(phi);
    return Vec3(x, y, height_mm * (x * x - y * y) / (R * R));
  });
}

core::TriangleMesh hills(double diameter_mm, double height_mm, int waves, int rings) {
  UMBRELLA_REQUIRE(diameter_mm > 0, "hills diameter must be > 0 mm");
  UMBRELLA_REQUIRE(waves >= 1, "hills need at least one wave");
  const double R = 0.5 * diameter_mm;
  const double lambda = diameter_mm / waves;
  return ring_disk(rings, [&](double rho, double phi) {
    const double x = R * rho * std::cos(phi), y = R * rho * std::sin(phi);
    const double bumps = 0.5 * height_mm * std::cos(M_PI * x / lambda) * std::cos(M_PI * y / lambda);
    const double dome = 0.5 * height_mm * (1.0 - rho * rho);
    return Vec3(x, y, bumps + dome);
  });
}

}  // namespace umbrella::design
