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

std::size_t count_voxels(const std::vector<Vec3>& pts, std::size_t stride, const Vec3& lo, double h) {
  std::vector<std::uint64_t> keys;
  keys.reserve(pts.size() / stride + 1);
  for (std::size_t i = 0; i < pts.size(); i += stride) keys.push_back(voxel_key(pts[i], lo, h));
  std::sort(keys.begin(), keys.end());
  return static_cast<std::size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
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
  std::vector<Vec3> q, n, y;
  std::vector<double> e;          // |y − q|
  std::vector<std::size_t> kept;  // indices surviving the trim
  double kept_weight = 0;
};

void find_correspondences(const WeightedPoints& s, const TargetSurface& target, const Similarity& T,
                          double trim, double keep_distance, Correspondences& c) {
  const std::size_t n = s.points.size();
  c.q.resize(n);
  c.n.resize(n);
  c.y.resize(n);
  c.e.resize(n);
  const bool hinted = c.hits.size() == n;
  if (!hinted) c.hits.clear();
  for (std::size_t i = 0; i < n; ++i) {
    c.y[i] = T.apply(s.points[i]);
    const auto h = target.closest(c.y[i], hinted ? &c.hits[i] : nullptr);
    if (hinted)
      c.hits[i] = h;
    else
      c.hits.push_back(h);
    c.q[i] = h.point;
    c.e[i] = (c.y[i] - h.point).norm();
    // Beyond the target's rim the face normal is nearly perpendicular to the offset, so a
    // point-to-plane residual would let a partial scan slide past the rim for free: there the
    // residual is taken along the offset itself (point-to-point).
    c.n[i] = h.on_boundary && c.e[i] > 0 ? core::Vec3((c.y[i] - h.point) / c.e[i]) : h.face_normal;
  }
  // Trimmed ICP: ignore the worst `trim` share of the weight (background, outliers), but never a
  // point closer than keep_distance. Otherwise the spare trimming budget lets a partial scan slide
  // along a curved target for free (its points beyond the target's rim would simply be trimmed).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.e[a] < c.e[b]; });
  const double total = std::accumulate(s.weights.begin(), s.weights.end(), 0.0);
  c.kept.clear();
  c.kept_weight = 0;
  for (std::size_t i : order) {
    if (c.kept_weight >= (1 - trim) * total && !c.kept.empty() && c.e[i] > keep_distance) break;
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

/// One Gauss–Newton step of point-to-plane ICP with scale about the centroid ȳ of the kept points:
/// y ↦ ȳ + (1+σ)(I + [ω]×)(y − ȳ) + δt, residual r = (y − q)·n. The residual is measured in scan
/// units (divided by the scale) so that shrinking the scan onto a flat patch is not rewarded:
/// ∂/∂σ [r/(1+σ)] = (y−ȳ)·n − r.
Similarity point_to_plane_step(const WeightedPoints& s, const Correspondences& c, const Similarity& T,
                               bool fixed) {
  Vec3 ybar = Vec3::Zero();
  for (std::size_t i : c.kept) ybar += s.weights[i] * c.y[i];
  ybar /= c.kept_weight;
  const int m = fixed ? 6 : 7;
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Zero();
  for (std::size_t i : c.kept) {
    const Vec3 yp = c.y[i] - ybar;
    const double r = (c.y[i] - c.q[i]).dot(c.n[i]);
    Eigen::Matrix<double, 7, 1> J;
    J << yp.cross(c.n[i]), c.n[i], yp.dot(c.n[i]) - r;
    A += s.weights[i] * J * J.transpose();
    b += s.weights[i] * r * J;
  }
  const Eigen::MatrixXd Am = A.topLeftCorner(m, m) + 1e-12 * A.trace() * Eigen::MatrixXd::Identity(m, m);
  const Eigen::VectorXd x = Am.ldlt().solve(-b.head(m));
  const Vec3 w = x.head<3>(), dt = x.segment<3>(3);
  const double sigma = fixed ? 0.0 : x(6);
  const Mat3 dR = core::Rotation::from_axis_angle(w).matrix;
  Similarity N;
  N.scale = T.scale * (1 + sigma);
  N.rotation = dR * T.rotation;
  N.translation = (1 + sigma) * dR * (T.translation - ybar) + ybar + dt;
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
  // A surface occupies ~A/h² voxels: start from h = diag/√N and correct the guess on a subset.
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 200000);
  double h = diag / std::sqrt(static_cast<double>(target_count));
  for (int pass = 0; pass < 6; ++pass) {
    // With ≥ 200k points every surface voxel still holds points of the subset.
    const double n = static_cast<double>(count_voxels(points, stride, box.lo, h));
    const double ratio = n / target_count;
    if (ratio > 0.7 && ratio < 1.4) break;
    h *= std::sqrt(std::clamp(ratio, 0.05, 20.0));
  }
  std::unordered_map<std::uint64_t, std::size_t> index;
  index.reserve(static_cast<std::size_t>(target_count) * 2);
  for (const Vec3& p : points) {
    const auto [it, inserted] = index.emplace(voxel_key(p, box.lo, h), out.points.size());
    if (inserted) {
      out.points.push_back(p);
      out.weights.push_back(1.0);
    } else {
      out.points[it->second] += p;
      out.weights[it->second] += 1.0;
    }
  }
  for (std::size_t i = 0; i < out.points.size(); ++i) out.points[i] /= out.weights[i];
  return out;
}

PoseFit run_icp(const WeightedPoints& scan, const TargetSurface& target, const ScanValidationOptions& o,
                bool fixed_scale, double scale_min, double scale_max, int max_iterations, int p2p_iterations,
                Similarity& pose) {
  PoseFit fit;
  Correspondences c;
  const double scale_kept = pose.scale;
  const double tol = o.convergence_rel * target.diagonal();
  const double keep = o.keep_distance_rel * target.diagonal();
  bool point_to_plane = p2p_iterations <= 0;
  for (int it = 0; it < max_iterations; ++it) {
    find_correspondences(scan, target, pose, o.trim_fraction, keep, c);
    Similarity next = point_to_plane ? point_to_plane_step(scan, c, pose, fixed_scale)
                                     : umeyama(scan, c, fixed_scale, scale_kept);
    if (!fixed_scale) clamp_scale(next, scan, scale_min, scale_max);
    const double motion = rms_motion(scan, pose, next);
    pose = next;
    fit.iterations = it + 1;
    if (!point_to_plane && (it + 1 >= p2p_iterations || motion < 10 * tol))
      point_to_plane = true;
    else if (point_to_plane && motion < tol) {
      fit.converged = true;
      break;
    }
  }
  find_correspondences(scan, target, pose, o.trim_fraction, keep, c);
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
  // principal axes and the case of two similar in-plane variances).
  const WeightedPoints coarse = every_kth(scan, 400);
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
