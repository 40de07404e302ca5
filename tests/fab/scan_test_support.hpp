#pragma once
// Synthetic scans for the scan-validation tests: samples of a known surface with a known pose,
// noise, outliers and partial coverage, so that the registration and the deviations have a truth.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/fab/scan_validation.hpp"

namespace umbrella::test {

struct SyntheticScan {
  std::vector<core::Vec3> points;  ///< scan units, shuffled
  fab::Similarity truth;           ///< x_target = truth.apply(x_scan)
  double mean_abs_noise = 0;       ///< mean |normal offset| of the inliers, mm
  std::size_t outliers = 0;
};

struct ScanRecipe {
  int inliers = 20000;
  double noise_rel = 0.002;                ///< σ of the normal offset, × target diagonal
  double outlier_share = 0.05;             ///< of all points
  double coverage = 0.6;                   ///< share of the target's area that is scanned
  double scale_min = 0.1, scale_max = 10;  ///< true mm per scan unit range (log-uniform)
  bool random_pose = true;
  double model_scale = 1;  ///< the built model is this × the target (about the bbox centre)
};

/// An analytic saddle without symmetries: z = 0.35x² − 0.25y² + 0.08x³ on [−1, 1.2] × [−0.7, 0.8], × size.
inline core::TriangleMesh analytic_saddle(double size = 200, int nx = 90, int ny = 70) {
  core::TriangleMesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = -1 + 2.2 * i / nx, y = -0.7 + 1.5 * j / ny;
      m.vertices.emplace_back(size * x, size * y, size * (0.35 * x * x - 0.25 * y * y + 0.08 * x * x * x));
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

inline core::Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  q.normalize();
  return q.toRotationMatrix();
}

inline SyntheticScan make_scan(const core::TriangleMesh& target, const ScanRecipe& rc, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 1);
  const core::BoundingBox tbox = core::bounding_box(target.vertices);
  const double diag = tbox.diagonal();
  std::vector<double> cum;
  double area = 0;
  for (const auto& f : target.faces) {
    area += 0.5 * (target.vertices[f[1]] - target.vertices[f[0]])
                      .cross(target.vertices[f[2]] - target.vertices[f[0]])
                      .norm();
    cum.push_back(area);
  }
  // Partial coverage: keep the part of the surface on one side of a random vertical plane through
  // the `coverage` quantile of the area (a contiguous region seen from one side, as a real partial
  // scan; it includes part of the rim, without which a spherical patch could slide freely).
  const double phi = 2 * M_PI * U(rng);
  const core::Vec3 dir(std::cos(phi), std::sin(phi), 0);
  struct Sample {
    core::Vec3 p, n;
  };
  std::vector<Sample> all;
  const int n_all = static_cast<int>(rc.inliers / rc.coverage) + 10;
  for (int k = 0; k < n_all; ++k) {
    const auto f =
        static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), U(rng) * area) - cum.begin());
    const auto& F = target.faces[std::min(f, target.faces.size() - 1)];
    double u = U(rng), v = U(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const core::Vec3 &a = target.vertices[F[0]], &b = target.vertices[F[1]], &c = target.vertices[F[2]];
    all.push_back({a + u * (b - a) + v * (c - a), (b - a).cross(c - a).normalized()});
  }
  std::vector<double> proj;
  for (const Sample& s : all) proj.push_back(s.p.dot(dir));
  std::vector<double> sorted = proj;
  std::sort(sorted.begin(), sorted.end());
  const double cut = sorted[static_cast<std::size_t>(rc.coverage * static_cast<double>(sorted.size() - 1))];
  const core::Vec3 centre = 0.5 * (tbox.lo + tbox.hi);
  SyntheticScan out;
  std::vector<core::Vec3> model;
  double sum_noise = 0;
  for (std::size_t k = 0; k < all.size() && static_cast<int>(model.size()) < rc.inliers; ++k) {
    if (proj[k] > cut) continue;
    const double e = rc.noise_rel * diag * N(rng);
    sum_noise += std::abs(e);
    model.push_back(centre + rc.model_scale * (all[k].p - centre) + e * all[k].n);
  }
  out.mean_abs_noise = sum_noise / static_cast<double>(model.size());
  // Outliers: uniform in the scanned part's box, enlarged by 20 %.
  const core::BoundingBox box = core::bounding_box(model);
  const core::Vec3 lo = box.lo - 0.1 * (box.hi - box.lo), span = 1.2 * (box.hi - box.lo);
  out.outliers =
      static_cast<std::size_t>(rc.outlier_share / (1 - rc.outlier_share) * static_cast<double>(model.size()));
  for (std::size_t k = 0; k < out.outliers; ++k)
    model.push_back(lo + core::Vec3(U(rng) * span.x(), U(rng) * span.y(), U(rng) * span.z()));
  // The scan's own frame: x_scan = Rᵀ(x − t)/s, i.e. x = s R x_scan + t.
  if (rc.random_pose) {
    out.truth.rotation = random_rotation(rng);
    out.truth.scale =
        std::exp(std::log(rc.scale_min) + U(rng) * (std::log(rc.scale_max) - std::log(rc.scale_min)));
    out.truth.translation = core::Vec3(N(rng), N(rng), N(rng)) * diag;
  }
  for (const core::Vec3& x : model)
    out.points.push_back(out.truth.rotation.transpose() * (x - out.truth.translation) / out.truth.scale);
  std::shuffle(out.points.begin(), out.points.end(), rng);
  return out;
}

/// Angle (degrees) of the rotation between two rotation matrices.
inline double angle_between_deg(const core::Mat3& a, const core::Mat3& b) {
  return Eigen::AngleAxisd(core::Mat3(a * b.transpose())).angle() * 180 / M_PI;
}

}  // namespace umbrella::test
