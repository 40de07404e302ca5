// Registration of a scan to its target (issue #8, issue 20): voxel sampling, coarse pose
// hypotheses, trimmed ICP with scale, the robust (Tukey) final fit with its patch restarts, and the
// decision between competing poses (symmetries of the target, the two sides of the surface).
// Longer than most files on purpose: it is one algorithm whose stages share the candidate and fit
// types, and a pose is only judged right by comparing it with the others the same code produced.
#include "scan_registration.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

#include "umbrella/core/error.hpp"

namespace umbrella::fab::detail {
namespace {
using core::Mat3;
using core::Vec3;

// Scores are RMS residuals relative to the scan's size, and a perfect (synthetic) scan scores 0:
// both are floored at round-off so that the ratio stays finite (the report must stay valid JSON);
// two perfect fits tie at 1.
double score_ratio(double runner_up, double best) {
  constexpr double kRoundOff = 1e-12;
  return std::max(runner_up, kRoundOff) / std::max(best, kRoundOff);
}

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

/// `robust`, when given: per-point IRLS weights (an M-estimator's), multiplying the points' own.
NormalEquations point_to_plane_equations(const WeightedPoints& s, const Correspondences& c,
                                         const std::vector<double>* robust = nullptr) {
  NormalEquations ne;
  const auto weight = [&](std::size_t i) { return s.weights[i] * (robust ? (*robust)[i] : 1.0); };
  double W = 0;
  for (std::size_t i : c.kept) {
    ne.ybar += weight(i) * c.y[i];
    W += weight(i);
  }
  ne.ybar /= std::max(W, 1e-300);
  for (std::size_t i : c.kept) {
    const Vec3 yp = c.y[i] - ne.ybar;
    const double r = (c.y[i] - c.q[i]).dot(c.n[i]);
    Eigen::Matrix<double, 7, 1> J;
    J << yp.cross(c.n[i]), c.n[i], yp.dot(c.n[i]) - r;
    ne.A += weight(i) * J * J.transpose();
    ne.b += weight(i) * r * J;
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
  Similarity coarse_pose;  ///< after the refinement on the voxel sample, before the robust fit
  PoseFit coarse_fit;      ///< its figures on the voxel sample (overlap, iterations: the report's)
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

/// Share (by weight) of the scan points, among those within `near` of the target in both poses,
/// whose surface normal in the scan frame is the same in both: R_aᵀ n(a x) · R_bᵀ n(b x) > 0.
/// Near 1: the poses put the scan on the same side of the surface; near 0: on opposite sides (every
/// signed deviation changes sign between them). At most ~400 points are looked at.
double side_agreement(const WeightedPoints& s, const TargetSurface& target, const Similarity& a,
                      const Similarity& b, double near) {
  const std::size_t step = std::max<std::size_t>(1, s.points.size() / 400);
  double agree = 0, total = 0;
  for (std::size_t i = 0; i < s.points.size(); i += step) {
    const TargetSurface::Hit ha = target.closest(a.apply(s.points[i]));
    const TargetSurface::Hit hb = target.closest(b.apply(s.points[i]));
    if (std::abs(ha.signed_distance) > near || std::abs(hb.signed_distance) > near) continue;
    total += s.weights[i];
    if ((a.rotation.transpose() * ha.face_normal).dot(b.rotation.transpose() * hb.face_normal) > 0)
      agree += s.weights[i];
  }
  return total > 0 ? agree / total : 1.0;
}

/// How much pose T keeps the scan's input orientation (the side of SidePolicy::Keep): n̄ᵀ R n̄ for
/// the mean target normal n̄ over the scan's image, i.e. whether the scan, in its own coordinates,
/// faces the way the target faces in its own; in [−1, 1]. Where the covered surface has no mean
/// direction (|n̄| < 0.2 of the points, e.g. a closed surface) the cosine of T's rotation angle.
double keeps_input_orientation(const WeightedPoints& s, const TargetSurface& target, const Similarity& T,
                               double near) {
  const std::size_t step = std::max<std::size_t>(1, s.points.size() / 400);
  Vec3 mean = Vec3::Zero();
  double total = 0;
  for (std::size_t i = 0; i < s.points.size(); i += step) {
    const TargetSurface::Hit h = target.closest(T.apply(s.points[i]));
    if (std::abs(h.signed_distance) > near) continue;
    mean += s.weights[i] * h.face_normal;
    total += s.weights[i];
  }
  if (total > 0 && mean.norm() >= 0.2 * total) {
    const Vec3 n = mean.normalized();
    return n.dot(T.rotation * n);
  }
  return (T.rotation.trace() - 1) / 2;
}

double rotation_angle(const Mat3& R) {
  return std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0));
}

std::string pose_text(const Similarity& T) {
  const Eigen::AngleAxisd aa(T.rotation);
  return str_cat("rotation ", aa.angle() * 180 / M_PI, "° about (", aa.axis().x(), ", ", aa.axis().y(), ", ",
                 aa.axis().z(), "), scale ", T.scale, ", translation (", T.translation.x(), ", ",
                 T.translation.y(), ", ", T.translation.z(), ") mm");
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

/// Tukey's biweight: ρ(u) = c²/6 (1 − (1 − (u/c)²)³) for |u| ≤ c, c²/6 beyond; weight ρ'(u)/u.
double tukey_rho(double u, double c) {
  if (std::abs(u) >= c) return c * c / 6;
  const double t = 1 - (u / c) * (u / c);
  return c * c / 6 * (1 - t * t * t);
}
double tukey_weight(double u, double c) {
  if (std::abs(u) >= c) return 0;
  const double t = 1 - (u / c) * (u / c);
  return t * t;
}

/// Σ w ρ(e / (scale σ)) with σ in scan units: the objective of one pass of the final stage, and the
/// IRLS weights of its points (when `weights` is given).
double tukey_cost(const WeightedPoints& s, const Correspondences& c, double sigma_scan, double scale,
                  double cutoff, std::vector<double>* weights = nullptr) {
  double f = 0;
  if (weights) weights->assign(s.points.size(), 0.0);
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const double u = c.e[i] / (scale * sigma_scan);
    f += s.weights[i] * tukey_rho(u, cutoff);
    if (weights) (*weights)[i] = tukey_weight(u, cutoff);
  }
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

double scan_noise_scale(const std::vector<Vec3>& points) {
  // Each probed point's distance to the plane of its nearest neighbours (PCA of the k nearest, the
  // point itself left out) in a hash grid; σ = 1.4826 × their median, corrected for the plane's
  // own error (variance σ²(1 + 3/k) for the leave-one-out residual of a plane fitted to k points).
  // Outliers, the rim of a defect and the scan's border are a minority the median ignores; the
  // curvature within the neighbourhood (a few point spacings) is far below the noise.
  constexpr std::size_t kNeighbours = 16, kProbes = 3000;
  if (points.size() < 4 * kNeighbours) return 0;
  const core::BoundingBox box = core::bounding_box(points);
  // Cells of about kNeighbours points for a surface filling the box's two largest extents.
  Vec3 ext = box.hi - box.lo;
  std::sort(ext.data(), ext.data() + 3);
  const double area = std::max(ext[1] * ext[2], 1e-300);
  double h = std::sqrt(area * static_cast<double>(kNeighbours) / static_cast<double>(points.size()));
  std::vector<double> res;
  for (int attempt = 0; attempt < 4 && res.size() < kProbes / 4; ++attempt, h *= 2) {
    res.clear();
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    grid.reserve(points.size() / kNeighbours * 2 + 16);
    const auto cell = [&](const Vec3& p, int k) {
      return static_cast<std::int64_t>(std::floor((p[k] - box.lo[k]) / h)) + 1;
    };
    const auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
      return (static_cast<std::uint64_t>(i) & 0x1FFFFF) | ((static_cast<std::uint64_t>(j) & 0x1FFFFF) << 21) |
             ((static_cast<std::uint64_t>(k) & 0x1FFFFF) << 42);
    };
    for (std::size_t i = 0; i < points.size(); ++i)
      grid[key(cell(points[i], 0), cell(points[i], 1), cell(points[i], 2))].push_back(
          static_cast<std::uint32_t>(i));
    const std::size_t step = std::max<std::size_t>(1, points.size() / kProbes);
    std::vector<std::pair<double, std::uint32_t>> near;
    for (std::size_t i = 0; i < points.size(); i += step) {
      const Vec3& p = points[i];
      near.clear();
      const std::int64_t ci = cell(p, 0), cj = cell(p, 1), ck = cell(p, 2);
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk) {
            const auto it = grid.find(key(ci + di, cj + dj, ck + dk));
            if (it == grid.end()) continue;
            for (std::uint32_t j : it->second)
              if (j != i) near.emplace_back((points[j] - p).squaredNorm(), j);
          }
      if (near.size() < kNeighbours) continue;
      std::nth_element(near.begin(), near.begin() + kNeighbours - 1, near.end());
      Vec3 m = Vec3::Zero();
      for (std::size_t k = 0; k < kNeighbours; ++k) m += points[near[k].second];
      m /= static_cast<double>(kNeighbours);
      Mat3 C = Mat3::Zero();
      for (std::size_t k = 0; k < kNeighbours; ++k) {
        const Vec3 d = points[near[k].second] - m;
        C += d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Mat3> es(C);
      res.push_back(std::abs((p - m).dot(es.eigenvectors().col(0))));
    }
  }
  if (res.empty()) return 0;
  const auto mid = res.begin() + static_cast<std::ptrdiff_t>(res.size() / 2);
  std::nth_element(res.begin(), mid, res.end());
  return 1.4826 * *mid / std::sqrt(1 + 3.0 / static_cast<double>(kNeighbours));
}

namespace {
/// The pose after the step x = (ω, δt, σ) of point_to_plane_equations' parametrisation about ybar.
Similarity apply_step(const Eigen::Matrix<double, 7, 1>& x, const Vec3& ybar, const Similarity& T,
                      bool fixed) {
  const double sigma = fixed ? 0.0 : x(6);
  const Mat3 dR = core::Rotation::from_axis_angle(Vec3(x.head<3>())).matrix;
  Similarity N;
  N.scale = T.scale * (1 + sigma);
  N.rotation = dR * T.rotation;
  N.translation = (1 + sigma) * dR * (T.translation - ybar) + ybar + Vec3(x.segment<3>(3));
  return N;
}

/// A high-breakdown restart for the robust fit: a pose that absorbed a coherent defect is a local
/// minimum of the M-estimator (from it the defect reads within the noise of the compromise), so
/// the step is sought among hypotheses that leave whole regions out. The scan is cut into spatial
/// patches (a grid of about 5 cells along its largest extents); each hypothesis is the linearised
/// point-to-plane least-squares step on 3 random patches (all three healthy with probability
/// (1 − share)³, ½ for a defect of 20 %), scored by the Tukey cost its linear prediction gives all
/// points, then refined by IRLS on that linear model. Returns the best pose if it lowers the true
/// Tukey cost, else `pose` unchanged. Deterministic (fixed seed).
Similarity patch_restart(const WeightedPoints& scan, const TargetSurface& target, const Similarity& pose,
                         double sigma_scan, double cutoff, bool fixed_scale, double scale_min,
                         double scale_max) {
  constexpr int kHypotheses = 60, kPatchesPerHypothesis = 5, kIrls = 8, kHypothesisIrls = 3;
  constexpr std::size_t kMinPatch = 12;
  Correspondences c;
  find_correspondences(scan, target, pose, Trim{}, c);
  const std::size_t n = scan.points.size();
  c.kept.resize(n);
  std::iota(c.kept.begin(), c.kept.end(), 0);
  c.kept_weight = std::accumulate(scan.weights.begin(), scan.weights.end(), 0.0);
  const double base_cost = tukey_cost(scan, c, sigma_scan, pose.scale, cutoff);
  Vec3 ybar = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) ybar += scan.weights[i] * c.y[i];
  ybar /= c.kept_weight;
  std::vector<Eigen::Matrix<double, 7, 1>> J(n);
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 yp = c.y[i] - ybar;
    r[i] = (c.y[i] - c.q[i]).dot(c.n[i]);
    J[i] << yp.cross(c.n[i]), c.n[i], yp.dot(c.n[i]) - r[i];
  }
  // Patches: grid cells of the aligned points.
  const core::BoundingBox box = core::bounding_box(c.y);
  const double h = std::max((box.hi - box.lo).maxCoeff() / 5, 1e-300);
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < n; ++i) cells[voxel_key(c.y[i], box.lo, h)].push_back(i);
  std::vector<std::vector<std::size_t>> patches;
  for (auto& kv : cells)
    if (kv.second.size() >= kMinPatch) patches.push_back(std::move(kv.second));
  if (patches.size() < static_cast<std::size_t>(kPatchesPerHypothesis) + 1) return pose;
  std::sort(patches.begin(), patches.end());  // the map's order is not reproducible
  const int m = fixed_scale ? 6 : 7;
  const double u_scale = 1 / (pose.scale * sigma_scan);  // mm → units of σ
  const auto solve = [&](const std::vector<std::size_t>& idx, const std::vector<double>* w,
                         Eigen::Matrix<double, 7, 1>& x) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(m);
    for (std::size_t i : idx) {
      const double wi = scan.weights[i] * (w ? (*w)[i] : 1.0);
      if (wi <= 0) continue;
      A += wi * J[i].head(m) * J[i].head(m).transpose();
      b += wi * r[i] * J[i].head(m);
    }
    A.diagonal().array() += 1e-9 * A.trace() + 1e-300;
    x.setZero();
    x.head(m) = A.ldlt().solve(-b);
    return x.allFinite();
  };
  const auto linear_cost = [&](const Eigen::Matrix<double, 7, 1>& x, std::vector<double>* w) {
    double f = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double u = (r[i] + J[i].dot(x)) * u_scale;
      f += scan.weights[i] * tukey_rho(u, cutoff);
      if (w) (*w)[i] = tukey_weight(u, cutoff);
    }
    return f;
  };
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, patches.size() - 1);
  Eigen::Matrix<double, 7, 1> best = Eigen::Matrix<double, 7, 1>::Zero(), x;
  double best_cost = linear_cost(best, nullptr);
  std::vector<std::size_t> idx;
  std::vector<std::size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  std::vector<double> w(n);
  for (int k = 0; k < kHypotheses; ++k) {
    std::array<std::size_t, kPatchesPerHypothesis> chosen{};
    for (int a = 0; a < kPatchesPerHypothesis; ++a) {
      bool fresh = false;
      while (!fresh) {
        chosen[static_cast<std::size_t>(a)] = pick(rng);
        fresh = std::find(chosen.begin(), chosen.begin() + a, chosen[static_cast<std::size_t>(a)]) ==
                chosen.begin() + a;
      }
    }
    idx.clear();
    for (std::size_t q : chosen) idx.insert(idx.end(), patches[q].begin(), patches[q].end());
    if (!solve(idx, nullptr, x)) continue;
    // A few IRLS steps on the linear model from each hypothesis before judging it: the fit to a
    // few patches is noisy, and a healthy hypothesis only beats the compromise once settled.
    double f = linear_cost(x, &w);
    for (int it = 0; it < kHypothesisIrls; ++it) {
      Eigen::Matrix<double, 7, 1> xi;
      if (!solve(all, &w, xi)) break;
      const double fi = linear_cost(xi, &w);
      if (!(fi < f)) break;
      f = fi;
      x = xi;
    }
    if (f < best_cost) {
      best_cost = f;
      best = x;
    }
  }
  for (int it = 0; it < kIrls; ++it) {
    linear_cost(best, &w);
    if (!solve(all, &w, x)) break;
    const double f = linear_cost(x, nullptr);
    if (!(f < best_cost)) break;
    best_cost = f;
    best = x;
  }
  Similarity next = apply_step(best, ybar, pose, fixed_scale);
  if (!fixed_scale) clamp_scale(next, scan, scale_min, scale_max);
  Correspondences t;
  find_correspondences(scan, target, next, Trim{}, t);
  return tukey_cost(scan, t, sigma_scan, next.scale, cutoff) < base_cost ? next : pose;
}
}  // namespace

PoseFit final_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                  bool fixed_scale, double scale_min, double scale_max, Similarity& pose, double sigma_scan,
                  bool restart) {
  // A robust M-estimate: Levenberg–Marquardt on Tukey's biweight of the scan points' distances to
  // the target, in scan units, with the noise scale σ given (scan_noise_scale: from the scan's own
  // local scatter, so it does not depend on the pose). The objective is fixed and a step is only
  // accepted when it lowers it: plain ICP (re-match, solve, repeat) oscillates along weakly
  // constrained directions — a saddle slid along its valley, a dome turned about its centre — where
  // point-to-plane underestimates the curvature of the distance.
  //
  // Why Tukey and why the restarts: a coherent defect (a sagging region of 10–20 % of the surface,
  // 7σ off) is no outlier to the coarse stages, whose pose partly absorbs it (it read at 20–60 % of
  // its height). A redescending estimator gives the defect no weight once it reads beyond c σ, but
  // the absorbing pose is a local minimum of it too (from there the defect reads within c σ), and
  // at c = 4.685 it costs barely more than the truth. patch_restart leaves it for the best pose of
  // hypotheses fitted to healthy regions alone, judged with a tighter cutoff that separates them.
  constexpr double kCostTol = 1e-7;  // relative decrease of an accepted step below which a pass stops
  constexpr double kLambda0 = 1e-3, kLambdaMax = 1e6;
  const double cutoff = o.final_outlier_sigma;
  const double tol = o.convergence_rel * target.diagonal();
  Correspondences c;
  find_correspondences(scan, target, pose, Trim{}, c);
  if (!(sigma_scan > 0)) {
    // No noise scale from the scan (too few points): 1.4826 × the median distance at `pose`.
    std::vector<double> e = c.e;
    const auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
    std::nth_element(e.begin(), mid, e.end());
    sigma_scan = 1.4826 * *mid / pose.scale;
  }
  sigma_scan = std::max(sigma_scan, 1e-9 * target.diagonal() / pose.scale);
  if (restart) {
    constexpr double kRestartCutoff = 2.5;  // the hypotheses' cutoff (see above)
    for (int round = 0; round < 3; ++round) {
      const Similarity before = pose;
      pose = patch_restart(scan, target, pose, sigma_scan, kRestartCutoff, fixed_scale, scale_min, scale_max);
      if (rms_motion(scan, before, pose) < 10 * tol) break;
    }
    find_correspondences(scan, target, pose, Trim{}, c);
  }
  int iterations = 0;
  bool converged = false;
  double cost = 0;
  Correspondences trial;
  std::vector<double> robust;
  const double pass_cutoff = cutoff;
  Trim trim{0, 0, pass_cutoff * sigma_scan * pose.scale};
  if (keep_within(scan, trim.limit, c)) {  // else nothing within the cutoff: keep the pose
    cost = tukey_cost(scan, c, sigma_scan, pose.scale, pass_cutoff, &robust);
    double lambda = kLambda0;
    bool settled = false;
    const int budget = o.final_max_iterations;
    while (iterations < budget && !settled) {
      const NormalEquations ne = point_to_plane_equations(scan, c, &robust);
      bool accepted = false;
      while (!accepted && lambda < kLambdaMax && iterations < budget) {
        Similarity next = point_to_plane_update(ne, pose, fixed_scale, lambda);
        if (!fixed_scale) clamp_scale(next, scan, scale_min, scale_max);
        trim.limit = pass_cutoff * sigma_scan * next.scale;
        trial.hits = c.hits;
        find_correspondences(scan, target, next, trim, trial);
        ++iterations;
        std::vector<double> trial_robust;
        const double trial_cost = tukey_cost(scan, trial, sigma_scan, next.scale, pass_cutoff, &trial_robust);
        if (trial_cost < cost && !trial.kept.empty()) {
          accepted = true;
          settled = rms_motion(scan, pose, next) < tol || cost - trial_cost < kCostTol * cost;
          pose = next;
          cost = trial_cost;
          std::swap(c, trial);
          std::swap(robust, trial_robust);
          lambda = std::max(lambda / 3, 1e-6);
        } else {
          lambda *= 10;
        }
      }
      if (!accepted) settled = lambda >= kLambdaMax;  // no step lowers the cost: a minimum
    }
    converged = settled;
  }
  trim.limit = cutoff * sigma_scan * pose.scale;
  PoseFit fit = fit_of(scan, target, o, trim, fixed_scale, scale_min, scale_max, pose, c);
  // The robust RMS: σ √(Σ 2ρ(e/σ) / W), the objective itself, ≈ the RMS distance of the inliers
  // (2ρ(u) ≈ u² for small u) with every distance capped near c σ: fits with more freedom (a free
  // scale) never report a larger value.
  const double W = std::accumulate(scan.weights.begin(), scan.weights.end(), 0.0);
  const double final_cost = tukey_cost(scan, c, sigma_scan, pose.scale, cutoff);
  fit.robust_cost = final_cost / W;
  fit.rmse = sigma_scan * pose.scale * std::sqrt(2 * final_cost / W);
  fit.iterations = iterations;
  fit.converged = converged;
  fit.limit = cutoff * sigma_scan * pose.scale;
  return fit;
}

RegistrationReport register_scan(const WeightedPoints& scan, const TargetSurface& target,
                                 const ScanValidationOptions& o, std::optional<double> fixed_scale,
                                 double scale_min, double scale_max, ScanValidationTimings* timings,
                                 const WeightedPoints* polish, double* sigma_scan_io) {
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

  // Refine the best distinct poses on the full registration sample, and the best one on the other
  // side of the surface from the top candidate when none of those is (it decides the side below).
  const double diag = target.diagonal();
  const double near = o.overlap_distance_rel * diag;
  const auto distinct = [&](const Similarity& a, const Similarity& b) {
    return rms_motion(scan, a, b) > 0.02 * diag;
  };
  // Poses that converge onto one already refined are dropped (a defect can draw several starts
  // into one wrong basin while the right one ranks lower on the coarse fit).
  std::vector<Candidate> refined;
  bool have_opposite = false;
  int refinements = 0;
  for (const Candidate& cd : cands) {
    if (refined.size() >= 4 || refinements >= 8) break;
    bool is_new = true;
    for (const Candidate& r : refined) is_new = is_new && distinct(r.pose, cd.pose);
    if (!is_new) continue;
    const bool opposite =
        !refined.empty() && side_agreement(coarse, target, cands.front().pose, cd.pose, near) < 0.5;
    if (refined.size() >= 3 && (have_opposite || !opposite)) continue;
    Candidate r = cd;
    r.fit =
        run_icp(scan, target, o, fixed_scale.has_value(), scale_min, scale_max, o.max_iterations, 0, r.pose);
    ++refinements;
    r.score = r.fit.rmse / (r.pose.scale * scan_size);
    r.coarse_pose = r.pose;
    r.coarse_fit = r.fit;
    for (const Candidate& q : refined) is_new = is_new && distinct(q.pose, r.pose);
    if (!is_new) continue;
    refined.push_back(r);
    have_opposite = have_opposite || opposite;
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
  rep.candidates = static_cast<int>(cands.size());

  UMBRELLA_REQUIRE_AS(SolverError, !best.fit.scale_at_bound, "registration failed: the fitted scale ",
                      best.pose.scale, " reached its bound [", scale_min, ", ", scale_max,
                      "] (the scan does not look like the target; use --known-distance or widen the bounds)");
  UMBRELLA_REQUIRE_AS(SolverError, best.fit.overlap >= o.min_overlap, "registration failed: only ",
                      100 * best.fit.overlap, " % of the scan lies within ", 100 * o.overlap_distance_rel,
                      " % of the diagonal of the target (at least ", 100 * o.min_overlap,
                      " % needed): too little overlap, or the scan shows something else");
  UMBRELLA_REQUIRE_AS(SolverError, best.fit.rmse / diag <= o.max_rmse_rel,
                      "registration failed: trimmed RMS residual ", 100 * best.fit.rmse / diag,
                      " % of the target diagonal exceeds ", 100 * o.max_rmse_rel, " %");

  // The candidates' robust fits (the final stage's estimator on a subsample of the scan points):
  // a coherent defect makes the coarse fits of different poses alike (it weighs in all of them),
  // the robust cost tells them apart. Ranked by it, same σ and points for all: scale-free.
  if (polish && sigma_scan_io) {
    // The noise scale: the scan's local scatter, but not below a quarter of the robust spread of
    // the distances at the best coarse pose. A model that deviates smoothly from the target (an
    // under-deployed structure) scanned with little noise would otherwise leave most of its points
    // beyond the cutoff, and the fit would match only the part that happens to agree. A quarter,
    // not a half: at the coarse pose a 20 % defect inflates the spread, and a half raised σ above
    // the noise on the dome (the defect then read at 0.91–0.96 of its height instead of ≥ 0.98).
    constexpr double kFloor = 0.25;
    double& sigma_scan = *sigma_scan_io;
    {
      std::vector<double> e;
      e.reserve(polish->points.size());
      for (const Vec3& p : polish->points) {
        const Vec3 y = refined.front().pose.apply(p);
        e.push_back((target.closest(y).point - y).norm());
      }
      const auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
      std::nth_element(e.begin(), mid, e.end());
      sigma_scan = std::max(sigma_scan, kFloor * 1.4826 * *mid / refined.front().pose.scale);
    }
    for (Candidate& r : refined) {
      r.fit =
          final_icp(*polish, target, o, fixed_scale.has_value(), scale_min, scale_max, r.pose, sigma_scan);
      r.score = r.fit.robust_cost;
    }
    std::stable_sort(refined.begin(), refined.end(),
                     [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  }
  // Ties: other poses that fit about as well, split by the side of the surface they put the scan on
  // (side_agreement with the best). A pose on the same side is harmless when it maps the target
  // onto itself (a symmetry that keeps the orientation, e.g. turning a dome about its axis: the
  // signed deviations are the same); a pose on the other side is a different answer even when it
  // is a symmetry of the target as a point set (a saddle turned 180° about a line of its
  // z = 0 set): every signed deviation changes sign, bumps read as dents.
  const std::vector<Vec3> probe = target.sample(1500, o.seed + 29);
  const auto maps_target_onto_itself = [&](const Similarity& from, const Similarity& to) {
    const Similarity M = inverse_then(from, to);
    std::size_t on_target = 0;
    for (const Vec3& x : probe)
      if (std::abs(target.closest(M.apply(x)).signed_distance) <= 0.01 * diag) ++on_target;
    // 90 %: a partial cap's pose is held only by its rim, and poses tilted a few degrees apart
    // (within the data's uncertainty) move a band along the rim off the target.
    return static_cast<double>(on_target) >= 0.90 * static_cast<double>(probe.size());
  };
  std::array<std::vector<std::size_t>, 2> side;  // [0]: the best's side, [1]: the other
  side[0].push_back(0);
  for (std::size_t k = 1; k < refined.size(); ++k) {
    const Candidate& c = refined[k];
    const bool same = side_agreement(scan, target, best.pose, c.pose, near) >= 0.5;
    if (!same && !rep.has_opposite) {
      rep.has_opposite = true;
      rep.opposite = c.pose;
      rep.opposite_ratio = score_ratio(c.score, best.score);
    }
    // Robust costs (per point, in units of σ²) of equal fits differ by their sampling noise only:
    // about 1 % on 3000 points; the symmetric images of one fit by far less, distinct poses of an
    // asymmetric target with a defect by 10 % and more.
    constexpr double kRobustTie = 1.03;
    const bool tie = polish ? c.score <= kRobustTie * best.score && c.coarse_fit.overlap >= o.min_overlap
                            : c.score <= o.ambiguity_ratio * best.score && c.fit.overlap >= o.min_overlap &&
                                  c.tight_share >= best.tight_share - o.ambiguity_share;
    if (!tie) continue;
    if (!distinct(best.pose, c.pose)) continue;
    side[same ? 0 : 1].push_back(k);
  }
  // Within a side: equivalent poses must be symmetries of the target; anything else is a different
  // pose that fits as well, and no deviation can be trusted.
  for (auto& group : side)
    for (std::size_t g = 1; g < group.size(); ++g) {
      const Candidate& lead = refined[group.front()];
      const Candidate& c = refined[group[g]];
      // The robust fits of a partial cap slide a little apart (its tilt is weakly held); before
      // them the poses still show the symmetry.
      if (maps_target_onto_itself(lead.pose, c.pose) ||
          maps_target_onto_itself(lead.coarse_pose, c.coarse_pose))
        continue;
      rep.runner_up_ratio = score_ratio(c.score, best.score);
      const double angle = Eigen::AngleAxisd(Mat3(c.pose.rotation * lead.pose.rotation.transpose())).angle();
      throw SolverError(str_cat("registration is ambiguous: two poses differing by ", angle * 180 / M_PI,
                                " degrees (scales ", lead.pose.scale, " and ", c.pose.scale,
                                ") fit with RMS residuals ", lead.fit.rmse, " mm and ", c.fit.rmse,
                                " mm; mark known points (--known-distance) or scan more of the model"));
    }
  // Among the symmetric ties of a side: the pose nearest the input pose (the scan's own frame,
  // rotation angle), so that the answer does not depend on the order of the candidates.
  const auto nearest_input = [&](const std::vector<std::size_t>& group) {
    std::size_t pick = group.front();
    for (std::size_t k : group)
      if (rotation_angle(refined[k].pose.rotation) < rotation_angle(refined[pick].pose.rotation) - 1e-9)
        pick = k;
    return pick;
  };
  // The side: from the data unless both fit equally well. The poses named (and compared for keep)
  // are each side's pick, the ones --side keep / flip then give.
  int chosen_side = 0;
  if (!side[1].empty()) {
    const Candidate& a = refined[nearest_input(side[0])];
    const Candidate& b = refined[nearest_input(side[1])];
    const bool a_keeps = keeps_input_orientation(scan, target, a.pose, near) >=
                         keeps_input_orientation(scan, target, b.pose, near);
    const Candidate& keep = a_keeps ? a : b;
    const Candidate& flip = a_keeps ? b : a;
    if (o.side == SidePolicy::Auto)
      throw AmbiguousSide(
          str_cat("registration is ambiguous: two poses on opposite sides of the surface fit equally well "
                  "(RMS residuals ",
                  keep.fit.rmse, " mm and ", flip.fit.rmse,
                  " mm), and every signed deviation changes sign between them (bumps read as dents). "
                  "--side keep: the side nearest the scan's own orientation, ",
                  pose_text(keep.pose), "; --side flip: ", pose_text(flip.pose)),
          keep.pose, keep.fit.rmse, flip.pose, flip.fit.rmse);
    const bool want_a = (o.side == SidePolicy::Keep) == a_keeps;
    chosen_side = want_a ? 0 : 1;
    rep.side_decision = o.side == SidePolicy::Keep ? "keep" : "flip";
    rep.has_opposite = true;
    rep.opposite = want_a ? b.pose : a.pose;
    rep.opposite_ratio = want_a ? score_ratio(b.score, a.score) : score_ratio(a.score, b.score);
  }
  const std::vector<std::size_t>& group = side[static_cast<std::size_t>(chosen_side)];
  const std::size_t pick = nearest_input(group);
  rep.symmetric_candidates = static_cast<int>(group.size()) - 1;
  rep.symmetric_choice_nearest_input = pick != group.front();
  const Candidate& chosen = refined[pick];
  rep.transform = chosen.pose;
  rep.rmse_mm = chosen.fit.rmse;
  rep.rmse_rel = chosen.fit.rmse / diag;
  rep.overlap = chosen.coarse_fit.overlap;
  rep.iterations = chosen.coarse_fit.iterations;
  rep.converged = chosen.fit.converged;
  if (refined.size() > 1) rep.runner_up_ratio = score_ratio(refined[1].score, best.score);
  rep.tight_share = chosen.tight_share;
  rep.runner_up_tight_share = refined.size() > 1 ? refined[1].tight_share : 0.0;
  return rep;
}

}  // namespace umbrella::fab::detail
