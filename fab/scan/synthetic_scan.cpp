// Synthetic scans with a known truth (see synthetic_scan.hpp for the recipe).
#include "umbrella/fab/scan/synthetic_scan.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "umbrella/core/error.hpp"

namespace umbrella::fab {
namespace {

// Uniform random rotation: a normalised Gaussian quaternion. The normal distribution is local (its
// cached second value must not leak into the caller's draws: the tests' seeds depend on the order).
core::Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace

void SyntheticScanRecipe::validate() const {
  UMBRELLA_REQUIRE(inliers >= 1, "synthetic scan: needs at least 1 inlier (got ", inliers, ")");
  UMBRELLA_REQUIRE(std::isfinite(noise_rel) && noise_rel >= 0, "synthetic scan: noise_rel must be >= 0");
  UMBRELLA_REQUIRE(std::isfinite(outlier_share) && outlier_share >= 0 && outlier_share < 1,
                   "synthetic scan: outlier_share must be in [0, 1)");
  UMBRELLA_REQUIRE(std::isfinite(coverage) && coverage > 0 && coverage <= 1,
                   "synthetic scan: coverage must be in (0, 1]");
  UMBRELLA_REQUIRE(
      std::isfinite(scale_min) && scale_min > 0 && std::isfinite(scale_max) && scale_max >= scale_min,
      "synthetic scan: need 0 < scale_min <= scale_max");
  UMBRELLA_REQUIRE(std::isfinite(model_scale) && model_scale > 0, "synthetic scan: model_scale must be > 0");
  UMBRELLA_REQUIRE(std::isfinite(defect_area_share) && defect_area_share >= 0 && defect_area_share < 1,
                   "synthetic scan: defect_area_share must be in [0, 1)");
  UMBRELLA_REQUIRE(std::isfinite(defect_height_rel), "synthetic scan: defect_height_rel must be finite");
}

SyntheticScan synthetic_scan(const core::TriangleMesh& target, const SyntheticScanRecipe& rc, unsigned seed) {
  rc.validate();
  UMBRELLA_REQUIRE(!target.faces.empty(), "synthetic scan: the target has no triangles");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 1);
  const core::BoundingBox tbox = core::bounding_box(target.vertices);
  const double diag = tbox.diagonal();
  std::vector<double> cum;
  cum.reserve(target.faces.size());
  double area = 0;
  for (const auto& f : target.faces) {
    area += 0.5 * (target.vertices[f[1]] - target.vertices[f[0]])
                      .cross(target.vertices[f[2]] - target.vertices[f[0]])
                      .norm();
    cum.push_back(area);
  }
  UMBRELLA_REQUIRE(area > 0, "synthetic scan: the target has zero area");
  // Partial coverage: one side of a random vertical plane through the `coverage` quantile of the
  // area (step 1 of the header comment).
  const double phi = 2 * M_PI * U(rng);
  const core::Vec3 dir(std::cos(phi), std::sin(phi), 0);
  struct Sample {
    core::Vec3 p;
    std::size_t face;
  };
  std::vector<Sample> all;
  const int n_all = static_cast<int>(rc.inliers / rc.coverage) + 10;
  all.reserve(static_cast<std::size_t>(n_all));
  for (int k = 0; k < n_all; ++k) {
    const auto f =
        static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), U(rng) * area) - cum.begin());
    const std::size_t face = std::min(f, target.faces.size() - 1);
    const auto& F = target.faces[face];
    double u = U(rng), v = U(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const core::Vec3 &a = target.vertices[F[0]], &b = target.vertices[F[1]], &c = target.vertices[F[2]];
    all.push_back({a + u * (b - a) + v * (c - a), face});
  }
  std::vector<double> proj;
  proj.reserve(all.size());
  for (const Sample& s : all) proj.push_back(s.p.dot(dir));
  double cut = 0;
  {
    std::vector<double> sorted = proj;
    const auto k = static_cast<std::size_t>(rc.coverage * static_cast<double>(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    cut = sorted[k];
  }
  const core::Vec3 centre = 0.5 * (tbox.lo + tbox.hi);
  SyntheticScan out;
  std::vector<std::size_t> kept;  // the scanned samples, in draw order
  kept.reserve(static_cast<std::size_t>(rc.inliers));
  for (std::size_t k = 0; k < all.size() && static_cast<int>(kept.size()) < rc.inliers; ++k)
    if (proj[k] <= cut) kept.push_back(k);
  // The defect (step 2): the kept samples nearest a random kept one. Each sample stands for
  // area / all.size() of the target, so defect_area_share × all.size() of them cover that share.
  // Drawn only with a defect: without one the draws are those of the recipe before defects existed.
  std::vector<std::uint8_t> defect(kept.size(), 0);
  if (rc.defect_area_share > 0 && rc.defect_height_rel != 0) {
    const core::Vec3 c0 =
        all[kept[std::min(kept.size() - 1, static_cast<std::size_t>(U(rng) * kept.size()))]].p;
    std::vector<std::size_t> order(kept.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const auto n_defect = std::min(
        kept.size(),
        static_cast<std::size_t>(std::lround(rc.defect_area_share * static_cast<double>(all.size()))));
    std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n_defect), order.end(),
                     [&](std::size_t a, std::size_t b) {
                       return (all[kept[a]].p - c0).squaredNorm() < (all[kept[b]].p - c0).squaredNorm();
                     });
    for (std::size_t i = 0; i < n_defect; ++i) defect[order[i]] = 1;
    out.defect_height_mm = rc.defect_height_rel * diag;
  }
  std::vector<core::Vec3> model;
  model.reserve(static_cast<std::size_t>(rc.inliers / (1 - rc.outlier_share)) + 1);
  double sum_noise = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const auto& F = target.faces[all[kept[i]].face];
    const core::Vec3 &a = target.vertices[F[0]], &b = target.vertices[F[1]], &c = target.vertices[F[2]];
    const core::Vec3 n = (b - a).cross(c - a).normalized();
    const double e = rc.noise_rel * diag * N(rng);
    sum_noise += std::abs(e);
    const double offset = defect[i] ? out.defect_height_mm : 0.0;
    model.push_back(centre + rc.model_scale * (all[kept[i]].p - centre) + (e + offset) * n);
  }
  std::vector<Sample>().swap(all);
  std::vector<double>().swap(proj);
  out.mean_abs_noise = sum_noise / static_cast<double>(model.size());
  // Outliers: uniform in the scanned part's box, enlarged by 20 %.
  const core::BoundingBox box = core::bounding_box(model);
  const core::Vec3 lo = box.lo - 0.1 * (box.hi - box.lo), span = 1.2 * (box.hi - box.lo);
  out.outliers =
      static_cast<std::size_t>(rc.outlier_share / (1 - rc.outlier_share) * static_cast<double>(model.size()));
  for (std::size_t k = 0; k < out.outliers; ++k)
    model.push_back(lo + core::Vec3(U(rng) * span.x(), U(rng) * span.y(), U(rng) * span.z()));
  if (rc.random_pose) {
    out.truth.rotation = random_rotation(rng);
    out.truth.scale =
        std::exp(std::log(rc.scale_min) + U(rng) * (std::log(rc.scale_max) - std::log(rc.scale_min)));
    out.truth.translation = core::Vec3(N(rng), N(rng), N(rng)) * diag;
  }
  out.points.reserve(model.size());
  for (const core::Vec3& x : model)
    out.points.push_back(out.truth.rotation.transpose() * (x - out.truth.translation) / out.truth.scale);
  if (out.defect_height_mm == 0) {
    std::shuffle(out.points.begin(), out.points.end(), rng);
    return out;
  }
  // With a defect its flags follow the points through the shuffle.
  defect.resize(out.points.size(), 0);  // outliers are not part of it
  std::vector<std::size_t> perm(out.points.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<core::Vec3> shuffled(perm.size());
  out.in_defect.resize(perm.size());
  for (std::size_t i = 0; i < perm.size(); ++i) {
    shuffled[i] = out.points[perm[i]];
    out.in_defect[i] = defect[perm[i]];
  }
  out.points = std::move(shuffled);
  return out;
}

core::TriangleMesh analytic_saddle(double size, int nx, int ny) {
  UMBRELLA_REQUIRE(std::isfinite(size) && size > 0 && nx >= 1 && ny >= 1,
                   "analytic_saddle: need size > 0 and at least 1 x 1 cells");
  core::TriangleMesh m;
  m.vertices.reserve(static_cast<std::size_t>((nx + 1) * (ny + 1)));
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

double rotation_angle_deg(const core::Mat3& a, const core::Mat3& b) {
  return Eigen::AngleAxisd(core::Mat3(a * b.transpose())).angle() * 180 / M_PI;
}

}  // namespace umbrella::fab
