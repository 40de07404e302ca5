#include "scan_registration.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "umbrella/core/error.hpp"

namespace umbrella::fab::detail {
namespace {
using core::Mat3;
using core::Vec3;

std::uint64_t voxel_key(const Vec3& p, const Vec3& lo, double h) {
  const auto c = [&](int k) {
    return static_cast<std::uint64_t>(std::clamp((p[k] - lo[k]) / h, 0.0, 2097151.0)) & 0x1FFFFF;
  };
  return c(0) | (c(1) << 21) | (c(2) << 42);
}

/// Occupancy of the voxels of a point subset (every `stride`-th point): the sorted point counts.
std::vector<std::size_t> voxel_counts(const std::vector<Vec3>& pts, std::size_t stride, const Vec3& lo,
                                      double h) {
  std::vector<std::uint64_t> keys;
  keys.reserve(pts.size() / stride + 1);
  for (std::size_t i = 0; i < pts.size(); i += stride) keys.push_back(voxel_key(pts[i], lo, h));
  std::sort(keys.begin(), keys.end());
  std::vector<std::size_t> counts;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    counts.push_back(j - i);
    i = j;
  }
  std::sort(counts.begin(), counts.end());
  return counts;
}

/// Fewest points a voxel needs to count as part of the scanned surface: a fifth of the occupancy
/// the median point sees (the count of the voxel holding it). A surface fills its voxels with
/// about ρA points each, stray outliers sit one per voxel; where the voxels hold fewer than
/// kMinDenseMedian points the two cannot be told apart and every voxel counts.
std::size_t dense_threshold(const std::vector<std::size_t>& sorted_counts) {
  constexpr double kDenseShare = 0.2;
  constexpr std::size_t kMinDenseMedian = 5;
  std::size_t total = 0;
  for (std::size_t c : sorted_counts) total += c;
  std::size_t seen = 0, median = 1;
  for (auto it = sorted_counts.rbegin(); it != sorted_counts.rend(); ++it) {
    seen += *it;
    if (2 * seen >= total) {
      median = *it;
      break;
    }
  }
  if (median < kMinDenseMedian) return 1;
  return std::max<std::size_t>(
      2, static_cast<std::size_t>(std::ceil(kDenseShare * static_cast<double>(median))));
}

std::size_t count_dense(const std::vector<std::size_t>& sorted_counts, std::size_t threshold) {
  return static_cast<std::size_t>(sorted_counts.end() -
                                  std::lower_bound(sorted_counts.begin(), sorted_counts.end(), threshold));
}

/// Principal axes of a weighted point set: columns sorted by decreasing variance, right-handed.
struct Principal {
  Vec3 centroid = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  double variance = 0;  ///< trace of the covariance
};

Principal principal_axes(const std::vector<Vec3>& pts, const std::vector<double>& w) {
  Principal P;
  double W = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    P.centroid += w[i] * pts[i];
    W += w[i];
  }
  P.centroid /= W;
  Mat3 C = Mat3::Zero();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 d = pts[i] - P.centroid;
    C += w[i] * d * d.transpose();
  }
  C /= W;
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  for (int k = 0; k < 3; ++k) P.axes.col(k) = es.eigenvectors().col(2 - k);  // descending
  if (P.axes.determinant() < 0) P.axes.col(2) *= -1;
  P.variance = C.trace();
  return P;
}

struct Correspondences {
  std::vector<TargetSurface::Hit> hits;  // previous hits: search hints for the next iteration
  std::vector<Vec3> q, n, y;             // closest points, unit residual directions, moved points
  std::vector<double> e;                 // |y − q|
  std::vector<std::size_t> kept;         // indices surviving the trim
  double kept_weight = 0;
};

/// Which correspondences an ICP step ignores.
struct Trim {
  double fraction = 0;       ///< the worst share of the weight (background, outliers) …
  double keep_distance = 0;  ///< … but never a point closer than this (mm)
  double limit = 0;          ///< > 0: instead exactly the points farther than this (mm)
};

/// Keeps exactly the correspondences within `limit` (mm); false (nothing kept) when there are none.
bool keep_within(const WeightedPoints& s, double limit, Correspondences& c) {
  c.kept.clear();
  c.kept_weight = 0;
  for (std::size_t i = 0; i < c.e.size(); ++i)
    if (c.e[i] <= limit) {
      c.kept.push_back(i);
      c.kept_weight += s.weights[i];
    }
  return !c.kept.empty();
}

void find_correspondences(const WeightedPoints& s, const TargetSurface& target, const Similarity& T,
                          const Trim& trim, Correspondences& c) {
  const std::size_t n = s.points.size();
  c.q.resize(n);
  c.n.resize(n);
  c.y.resize(n);
  c.e.resize(n);
  const bool hinted = c.hits.size() == n;
  if (!hinted) c.hits.clear();
  const double tiny = 1e-12 * target.diagonal();
  for (std::size_t i = 0; i < n; ++i) {
    c.y[i] = T.apply(s.points[i]);
    const auto h = target.closest(c.y[i], hinted ? &c.hits[i] : nullptr);
    if (hinted)
      c.hits[i] = h;
    else
      c.hits.push_back(h);
    c.q[i] = h.point;
    const Vec3 u = c.y[i] - h.point;
    c.e[i] = u.norm();
    // Residual direction: the offset itself, signed like the face normal. Inside a face that is the
    // face normal (point-to-plane); on an edge or at a corner of the mesh it is the gradient of the
    // distance, which the face normal is not: with it, Gauss–Newton pulled the wrong way (its
    // gradient disagreed with finite differences of the distance in sign) and stalled 0.2–0.4°
    // from the saddle's best pose. Beyond the target's rim the residual is thereby point-to-point,
    // which holds a partial scan that a point-to-plane residual would let slide past the rim.
    c.n[i] = c.e[i] > tiny ? Vec3((u.dot(h.face_normal) >= 0 ? 1.0 : -1.0) * u / c.e[i]) : h.face_normal;
  }
  if (trim.limit > 0 && keep_within(s, trim.limit, c)) return;
  c.kept.clear();
  c.kept_weight = 0;
  // Trimmed ICP: ignore the worst `trim` share of the weight (background, outliers), but never a
  // point closer than keep_distance. Otherwise the spare trimming budget lets a partial scan slide
  // along a curved target for free (its points beyond the target's rim would simply be trimmed).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.e[a] < c.e[b]; });
  const double total = std::accumulate(s.weights.begin(), s.weights.end(), 0.0);
  for (std::size_t i : order) {
    if (c.kept_weight >= (1 - trim.fraction) * total && !c.kept.empty() && c.e[i] > trim.keep_distance) break;
    c.kept.push_back(i);
    c.kept_weight += s.weights[i];
  }
}

/// Weighted Umeyama closed form: argmin Σ w |s R p + t − q|² (scale kept when `fixed`).
Similarity umeyama(const WeightedPoints& s, const Correspondences& c, bool fixed, double fixed_scale) {
  Vec3 mp = Vec3::Zero(), mq = Vec3::Zero();
  for (std::size_t i : c.kept) {
    mp += s.weights[i] * s.points[i];
    mq += s.weights[i] * c.q[i];
  }
  mp /= c.kept_weight;
  mq /= c.kept_weight;
  Mat3 C = Mat3::Zero();
  double var_p = 0;
  for (std::size_t i : c.kept) {
    const Vec3 dp = s.points[i] - mp;
    C += s.weights[i] * (c.q[i] - mq) * dp.transpose();
    var_p += s.weights[i] * dp.squaredNorm();
  }
  C /= c.kept_weight;
  var_p /= c.kept_weight;
  Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  Similarity T;
  T.rotation = svd.matrixU() * S * svd.matrixV().transpose();
  T.scale = fixed ? fixed_scale : (svd.singularValues().asDiagonal() * S).trace() / var_p;
  T.translation = mq - T.scale * T.rotation * mp;
  return T;
}

/// Gauss–Newton normal equations of point-to-plane ICP with scale about the centroid ȳ of the kept
/// points: y ↦ ȳ + (1+σ)(I + [ω]×)(y − ȳ) + δt, residual r = (y − q)·n, unknowns (ω, δt, σ). The
/// residual is measured in scan units (divided by the scale) so that shrinking the scan onto a flat
/// patch is not rewarded: ∂/∂σ [r/(1+σ)] = (y−ȳ)·n − r.
struct NormalEquations {
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Zero();
  Vec3 ybar = Vec3::Zero();
};

NormalEquations point_to_plane_equations(const WeightedPoints& s, const Correspondences& c) {
  NormalEquations ne;
  for (std::size_t i : c.kept) ne.ybar += s.weights[i] * c.y[i];
  ne.ybar /= c.kept_weight;
  for (std::size_t i : c.kept) {
    const Vec3 yp = c.y[i] - ne.ybar;
    const double r = (c.y[i] - c.q[i]).dot(c.n[i]);
    Eigen::Matrix<double, 7, 1> J;
    J << yp.cross(c.n[i]), c.n[i], yp.dot(c.n[i]) - r;
    ne.A += s.weights[i] * J * J.transpose();
    ne.b += s.weights[i] * r * J;
  }
  return ne;
}

/// The pose after the step x solving (A + λ diag A) x = −b (Levenberg–Marquardt; λ = 0: Gauss–Newton).
Similarity point_to_plane_update(const NormalEquations& ne, const Similarity& T, bool fixed, double lambda) {
  const int m = fixed ? 6 : 7;
  Eigen::MatrixXd Am = ne.A.topLeftCorner(m, m);
  Am.diagonal() *= 1 + lambda;
  Am.diagonal().array() += 1e-12 * ne.A.trace();
  const Eigen::VectorXd x = Am.ldlt().solve(-ne.b.head(m));
  const Vec3 w = x.head<3>(), dt = x.segment<3>(3);
  const double sigma = fixed ? 0.0 : x(6);
  const Mat3 dR = core::Rotation::from_axis_angle(w).matrix;
  Similarity N;
  N.scale = T.scale * (1 + sigma);
  N.rotation = dR * T.rotation;
  N.translation = (1 + sigma) * dR * (T.translation - ne.ybar) + ne.ybar + dt;
  return N;
}

double rms_motion(const WeightedPoints& s, const Similarity& a, const Similarity& b) {
  double sum = 0, W = 0;
  for (std::size_t i = 0; i < s.points.size(); i += 7) {
    sum += s.weights[i] * (a.apply(s.points[i]) - b.apply(s.points[i])).squaredNorm();
    W += s.weights[i];
  }
  return std::sqrt(sum / std::max(W, 1e-300));
}

/// Keeps the scale in [lo, hi], scaling about the centroid of the transformed points.
bool clamp_scale(Similarity& T, const WeightedPoints& s, double lo, double hi) {
  if (T.scale >= lo && T.scale <= hi) return false;
  Vec3 c = Vec3::Zero();
  double W = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    c += s.weights[i] * s.points[i];
    W += s.weights[i];
  }
  c /= W;
  const Vec3 yc = T.apply(c);
  T.scale = std::clamp(T.scale, lo, hi);
  T.translation = yc - T.scale * T.rotation * c;
  return true;
}

WeightedPoints every_kth(const WeightedPoints& s, std::size_t max_count) {
  if (s.points.size() <= max_count) return s;
  const std::size_t k = (s.points.size() + max_count - 1) / max_count;
  WeightedPoints out;
  for (std::size_t i = 0; i < s.points.size(); i += k) {
    out.points.push_back(s.points[i]);
    out.weights.push_back(s.weights[i]);
  }
  return out;
}

Similarity inverse_then(const Similarity& first_inverse_of, const Similarity& then) {
  // then ∘ first⁻¹, with first⁻¹(x) = Rᵀ(x − t)/s.
  Similarity M;
  M.scale = then.scale / first_inverse_of.scale;
  M.rotation = then.rotation * first_inverse_of.rotation.transpose();
  M.translation = then.translation - M.scale * M.rotation * first_inverse_of.translation;
  return M;
}

struct Candidate {
  Similarity pose;
  PoseFit fit;
  double score = 0;  // rmse relative to the scaled scan's size (scale-invariant)
  double tight_share = 0;
};

double share_within(const WeightedPoints& s, const TargetSurface& target, const Similarity& T, double tau) {
  double near = 0, total = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    total += s.weights[i];
    if ((target.closest(T.apply(s.points[i])).point - T.apply(s.points[i])).norm() <= tau)
      near += s.weights[i];
  }
  return near / total;
}

}  // namespace

WeightedPoints voxel_downsample(const std::vector<Vec3>& points, int target_count) {
  WeightedPoints out;
  if (points.size() <= static_cast<std::size_t>(target_count)) {
    out.points = points;
    out.weights.assign(points.size(), 1.0);
    return out;
  }
  const core::BoundingBox box = core::bounding_box(points);
  const double diag = std::max(box.diagonal(), 1e-300);
  // A surface occupies ~A/h² voxels: start from h = diag/√N and correct the guess on a subset until
  // about target_count voxels are dense (sparse voxels, the outliers', are dropped below).
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 200000);
  double h = diag / std::sqrt(static_cast<double>(target_count));
  for (int pass = 0; pass < 8; ++pass) {
    // With ≥ 200k points every surface voxel still holds points of the subset.
    const std::vector<std::size_t> counts = voxel_counts(points, stride, box.lo, h);
    const double n = static_cast<double>(count_dense(counts, dense_threshold(counts)));
    const double ratio = n / target_count;
    if (ratio > 0.7 && ratio < 1.4) break;
    h *= std::sqrt(std::clamp(ratio, 0.05, 20.0));
  }
  WeightedPoints all;
  std::unordered_map<std::uint64_t, std::size_t> index;
  index.reserve(static_cast<std::size_t>(target_count) * 4);
  for (const Vec3& p : points) {
    const auto [it, inserted] = index.emplace(voxel_key(p, box.lo, h), all.points.size());
    if (inserted) {
      all.points.push_back(p);
      all.weights.push_back(1.0);
    } else {
      all.points[it->second] += p;
      all.weights[it->second] += 1.0;
    }
  }
  // Only the dense voxels: one outlier per voxel weighs little, but the outliers fill many voxels
  // (5 % outliers took more than half of a 2000-voxel sample), leaving few for the surface.
  std::vector<std::size_t> counts(all.weights.size());
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = static_cast<std::size_t>(all.weights[i]);
  std::sort(counts.begin(), counts.end());
  const double threshold = static_cast<double>(dense_threshold(counts));
  for (std::size_t i = 0; i < all.points.size(); ++i) {
    if (all.weights[i] < threshold) continue;
    out.points.push_back(all.points[i] / all.weights[i]);
    out.weights.push_back(all.weights[i]);
  }
  return out;
}

namespace {
/// Residual figures of `pose` (trimmed RMS distance, overlap) from fresh correspondences.
PoseFit fit_of(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
               const Trim& trim, bool fixed_scale, double scale_min, double scale_max, const Similarity& pose,
               Correspondences& c) {
  PoseFit fit;
  find_correspondences(scan, target, pose, trim, c);
  double sum = 0, near = 0, total = 0;
  for (std::size_t i : c.kept) sum += scan.weights[i] * c.e[i] * c.e[i];
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    total += scan.weights[i];
    if (c.e[i] <= o.overlap_distance_rel * target.diagonal()) near += scan.weights[i];
  }
  fit.rmse = std::sqrt(sum / c.kept_weight);
  fit.overlap = near / total;
  fit.scale_at_bound =
      !fixed_scale && (pose.scale <= scale_min * (1 + 1e-9) || pose.scale >= scale_max * (1 - 1e-9));
  return fit;
}

/// Robust σ of the distances: 1.4826 × median, for Gaussian noise.
double robust_sigma(const Correspondences& c) {
  std::vector<double> e = c.e;
  const auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
  std::nth_element(e.begin(), mid, e.end());
  return 1.4826 * *mid;
}

/// Truncated least squares in scan units, Σ w min((e/s)², τ²), with τ in scan units.
double truncated_cost(const WeightedPoints& s, const Correspondences& c, double limit_scan, double scale) {
  double f = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    f += s.weights[i] * std::min(c.e[i] * c.e[i] / (scale * scale), limit_scan * limit_scan);
  return f;
}
}  // namespace

PoseFit run_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                bool fixed_scale, double scale_min, double scale_max, int max_iterations, int p2p_iterations,
                Similarity& pose) {
  Correspondences c;
  const double scale_kept = pose.scale;
  const double tol = o.convergence_rel * target.diagonal();
  const Trim trim{o.trim_fraction, o.keep_distance_rel * target.diagonal(), 0};
  bool point_to_plane = p2p_iterations <= 0;
  int iterations = 0;
  bool converged = false;
  for (int it = 0; it < max_iterations; ++it) {
    find_correspondences(scan, target, pose, trim, c);
    Similarity next = point_to_plane
                          ? point_to_plane_update(point_to_plane_equations(scan, c), pose, fixed_scale, 0)
                          : umeyama(scan, c, fixed_scale, scale_kept);
    if (!fixed_scale) clamp_scale(next, scan, scale_min, scale_max);
    const double motion = rms_motion(scan, pose, next);
    pose = next;
    iterations = it + 1;
    if (!point_to_plane && (it + 1 >= p2p_iterations || motion < 10 * tol))
      point_to_plane = true;
    else if (point_to_plane && motion < tol) {
      converged = true;
      break;
    }
  }
  PoseFit fit = fit_of(scan, target, o, trim, fixed_scale, scale_min, scale_max, pose, c);
  fit.iterations = iterations;
  fit.converged = converged;
  return fit;
}

WeightedPoints every_kth_point(const std::vector<Vec3>& points, std::size_t max_count) {
  WeightedPoints out;
  const std::size_t k =
      std::max<std::size_t>(1, (points.size() + max_count - 1) / std::max<std::size_t>(max_count, 1));
  out.points.reserve(points.size() / k + 1);
  for (std::size_t i = 0; i < points.size(); i += k) out.points.push_back(points[i]);
  out.weights.assign(out.points.size(), 1.0);
  return out;
}

PoseFit final_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                  bool fixed_scale, double scale_min, double scale_max, Similarity& pose, double limit_mm) {
  // Levenberg–Marquardt on a fixed objective, the truncated squared distance of the scan points to
  // the target in scan units, so that steps are accepted only when they lower it. Plain ICP
  // (re-match, solve, repeat) oscillates along weakly constrained directions — a saddle slid along
  // its valley, a dome turned about its centre — where point-to-plane underestimates the
  // curvature of the distance, and never settles (steps of 0.1 % of the diagonal after 40
  // iterations). The points beyond final_outlier_sigma robust σ of the starting pose count as
  // outliers; the threshold lives in scan units so that a step that changes the scale moves it
  // with the scan.
  constexpr double kCostTol = 1e-7;  // relative decrease of an accepted step below which it stops
  constexpr double kLambda0 = 1e-3, kLambdaMax = 1e6;
  Correspondences c;
  find_correspondences(scan, target, pose, Trim{}, c);
  if (limit_mm <= 0) limit_mm = std::max(o.final_outlier_sigma * robust_sigma(c), 1e-9 * target.diagonal());
  const double limit_scan = limit_mm / pose.scale;
  const double tol = o.convergence_rel * target.diagonal();
  Trim trim{0, 0, limit_mm};
  if (!keep_within(scan, limit_mm, c)) find_correspondences(scan, target, pose, trim, c);
  double cost = truncated_cost(scan, c, limit_scan, pose.scale);
  double lambda = kLambda0;
  int iterations = 0;
  bool converged = false;
  Correspondences trial;
  while (iterations < o.final_max_iterations && !converged) {
    const NormalEquations ne = point_to_plane_equations(scan, c);
    bool accepted = false;
    while (!accepted && lambda < kLambdaMax && iterations < o.final_max_iterations) {
      Similarity next = point_to_plane_update(ne, pose, fixed_scale, lambda);
      if (!fixed_scale) clamp_scale(next, scan, scale_min, scale_max);
      trim.limit = limit_scan * next.scale;
      trial.hits = c.hits;
      find_correspondences(scan, target, next, trim, trial);
      ++iterations;
      const double trial_cost = truncated_cost(scan, trial, limit_scan, next.scale);
      if (trial_cost < cost) {
        accepted = true;
        converged = rms_motion(scan, pose, next) < tol || cost - trial_cost < kCostTol * cost;
        pose = next;
        cost = trial_cost;
        std::swap(c, trial);
        lambda = std::max(lambda / 3, 1e-6);
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) converged = lambda >= kLambdaMax;  // no step lowers the cost: a minimum
  }
  trim.limit = limit_scan * pose.scale;
  PoseFit fit = fit_of(scan, target, o, trim, fixed_scale, scale_min, scale_max, pose, c);
  // The RMS distance with every distance capped at the threshold: the objective itself, so that
  // fits with more freedom (a free scale) never report a larger residual.
  fit.rmse = pose.scale * std::sqrt(cost / std::accumulate(scan.weights.begin(), scan.weights.end(), 0.0));
  fit.iterations = iterations;
  fit.converged = converged;
  fit.limit = trim.limit;
  return fit;
}

RegistrationReport register_scan(const WeightedPoints& scan, const TargetSurface& target,
                                 const ScanValidationOptions& o, std::optional<double> fixed_scale,
                                 double scale_min, double scale_max, ScanValidationTimings* timings) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const std::vector<Vec3> target_samples = target.sample(4000, o.seed + 17);
  const Principal pt = principal_axes(target_samples, std::vector<double>(target_samples.size(), 1.0));
  const Principal ps = principal_axes(scan.points, scan.weights);
  const double scan_size = std::max(core::bounding_box(scan.points).diagonal(), 1e-300);
  const double s0 =
      fixed_scale ? *fixed_scale
                  : std::clamp(std::sqrt(pt.variance / std::max(ps.variance, 1e-300)), scale_min, scale_max);

  // Initial poses: scan principal frame -> target principal frame, with the normal axis (least
  // variance) kept or flipped and 8 turns of 45° about it (covers the 4 proper sign flips of the
  // principal axes and the case of two similar in-plane variances). Their coarse ICP only has to
  // find the basin (the final stage on scan points sets the pose): 200 points suffice now that the
  // sample holds no outliers (400 gave the same poses over 30 synthetic scans, at twice the time).
  const WeightedPoints coarse = every_kth(scan, 200);
  std::vector<Candidate> cands;
  for (int flip = 0; flip < 2; ++flip)
    for (int turn = 0; turn < 8; ++turn) {
      const Mat3 F = flip ? Mat3(Eigen::Vector3d(1, -1, -1).asDiagonal()) : Mat3::Identity();
      const Mat3 Q = Eigen::AngleAxisd(turn * M_PI / 4, Vec3::UnitZ()).toRotationMatrix() * F;
      Candidate cd;
      cd.pose.scale = s0;
      cd.pose.rotation = pt.axes * Q * ps.axes.transpose();
      cd.pose.translation = pt.centroid - s0 * cd.pose.rotation * ps.centroid;
      cd.fit = run_icp(coarse, target, o, fixed_scale.has_value(), scale_min, scale_max, 25,
                       o.point_to_point_iterations, cd.pose);
      cd.score = cd.fit.rmse / (cd.pose.scale * scan_size);
      cands.push_back(cd);
    }
  std::sort(cands.begin(), cands.end(),
            [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  if (timings) timings->global += std::chrono::duration<double>(Clock::now() - t_start).count();

  // Refine the best distinct poses on the full registration sample.
  const double diag = target.diagonal();
  const auto distinct = [&](const Similarity& a, const Similarity& b) {
    return rms_motion(scan, a, b) > 0.02 * diag;
  };
  std::vector<Candidate> refined;
  for (const Candidate& cd : cands) {
    if (refined.size() >= 3) break;
    bool is_new = true;
    for (const Candidate& r : refined) is_new = is_new && distinct(r.pose, cd.pose);
    if (!is_new) continue;
    Candidate r = cd;
    r.fit =
        run_icp(scan, target, o, fixed_scale.has_value(), scale_min, scale_max, o.max_iterations, 0, r.pose);
    r.score = r.fit.rmse / (r.pose.scale * scan_size);
    refined.push_back(r);
  }
  // Rank by the share of points that fit tightly (within 3 × the best trimmed RMSE): a partial scan
  // slid along a curved target keeps a small trimmed RMSE but loses the points beyond the rim.
  double best_rmse = 1e300;
  for (const Candidate& r : refined) best_rmse = std::min(best_rmse, r.fit.rmse);
  for (Candidate& r : refined) r.tight_share = share_within(scan, target, r.pose, 3 * best_rmse);
  std::sort(refined.begin(), refined.end(), [](const Candidate& a, const Candidate& b) {
    return a.tight_share != b.tight_share ? a.tight_share > b.tight_share : a.score < b.score;
  });
  const Candidate& best = refined.front();
  RegistrationReport rep;
  rep.transform = best.pose;
  rep.rmse_mm = best.fit.rmse;
  rep.rmse_rel = best.fit.rmse / diag;
  rep.overlap = best.fit.overlap;
  rep.iterations = best.fit.iterations;
  rep.converged = best.fit.converged;
  rep.candidates = static_cast<int>(cands.size());

  UMBRELLA_REQUIRE_AS(SolverError, !best.fit.scale_at_bound, "registration failed: the fitted scale ",
                      best.pose.scale, " reached its bound [", scale_min, ", ", scale_max,
                      "] (the scan does not look like the target; use --known-distance or widen the bounds)");
  UMBRELLA_REQUIRE_AS(SolverError, best.fit.overlap >= o.min_overlap, "registration failed: only ",
                      100 * best.fit.overlap, " % of the scan lies within ", 100 * o.overlap_distance_rel,
                      " % of the diagonal of the target (at least ", 100 * o.min_overlap,
                      " % needed): too little overlap, or the scan shows something else");
  UMBRELLA_REQUIRE_AS(SolverError, rep.rmse_rel <= o.max_rmse_rel,
                      "registration failed: trimmed RMS residual ", 100 * rep.rmse_rel,
                      " % of the target diagonal exceeds ", 100 * o.max_rmse_rel, " %");

  // Ambiguity: another pose fits about as well. It is harmless when it maps the target onto
  // itself (a symmetry, e.g. turning a dome about its axis): the deviations are then the same.
  const std::vector<Vec3> probe = target.sample(1500, o.seed + 29);
  for (std::size_t k = 1; k < refined.size(); ++k) {
    const Candidate& c = refined[k];
    if (c.score > o.ambiguity_ratio * best.score || c.fit.overlap < o.min_overlap ||
        c.tight_share < best.tight_share - o.ambiguity_share)
      continue;
    if (!distinct(best.pose, c.pose)) continue;
    const Similarity M = inverse_then(best.pose, c.pose);
    std::size_t on_target = 0;
    for (const Vec3& x : probe)
      if (std::abs(target.closest(M.apply(x)).signed_distance) <= 0.01 * diag) ++on_target;
    if (static_cast<double>(on_target) >= 0.95 * static_cast<double>(probe.size())) {
      ++rep.symmetric_candidates;
      continue;
    }
    rep.runner_up_ratio = c.score / best.score;
    const double angle = Eigen::AngleAxisd(Mat3(c.pose.rotation * best.pose.rotation.transpose())).angle();
    throw SolverError(str_cat("registration is ambiguous: two poses differing by ", angle * 180 / M_PI,
                              " degrees (scales ", best.pose.scale, " and ", c.pose.scale,
                              ") fit with RMS residuals ", best.fit.rmse, " mm and ", c.fit.rmse,
                              " mm; mark known points (--known-distance) or scan more of the model"));
  }
  if (refined.size() > 1) rep.runner_up_ratio = refined[1].score / best.score;
  rep.tight_share = best.tight_share;
  rep.runner_up_tight_share = refined.size() > 1 ? refined[1].tight_share : 0.0;
  return rep;
}

}  // namespace umbrella::fab::detail
