#include "umbrella/design/plate_force_objective.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>

#include "umbrella/core/error.hpp"

namespace umbrella::design {

using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

PlateForceObjective::PlateForceObjective(const simulate::Model& m, const PlateForceWeights& w) : w_(w) {
  UMBRELLA_REQUIRE(std::isfinite(w.normal) && w.normal >= 0 && std::isfinite(w.tangential) &&
                       w.tangential >= 0 && std::isfinite(w.torque) && w.torque >= 0,
                   "force term: weights must be finite and >= 0");
  UMBRELLA_REQUIRE(std::isfinite(w.threshold), "force term: the threshold must be finite");
  for (const auto& u : m.design().umbrellas) {
    plate_joints_.push_back(u.top_joint);
    plate_joints_.push_back(u.bottom_joint);
  }
}

PlateForceValue PlateForceObjective::evaluate(const simulate::Model& m, VectorXd* dx, VectorXd* seed) const {
  const int n = m.num_dofs();
  VectorXd g = VectorXd::Zero(n);
  simulate::Triplets trip;
  m.elastic_energy(&g, dx ? &trip : nullptr);
  VectorXd s = VectorXd::Zero(n);
  VectorXd normal_part = VectorXd::Zero(n);  // Σ_j (∂n_j/∂ω_j)ᵀ ∂D̂/∂n_j
  PlateForceValue out;
  out.max_separation = -std::numeric_limits<double>::infinity();
  for (int j : plate_joints_) {
    const int q = m.joint_position_dof(j), r = m.joint_rotation_dof(j);
    const Eigen::Vector3d gq = g.segment<3>(q), gw = g.segment<3>(r);
    const Eigen::Vector3d nj = m.joint_normal(j);
    const double sep = -nj.dot(gq);  // n·f with f = −∂E/∂q
    const double excess = std::max(sep - w_.threshold, 0.0);
    out.value += 0.5 * w_.normal * excess * excess + 0.5 * w_.tangential * (gq.squaredNorm() - sep * sep) +
                 0.5 * w_.torque * gw.squaredNorm();
    if (sep > 0) ++out.tensile_plates;
    out.max_separation = std::max(out.max_separation, sep);
    // ∂D̂/∂sep, then the chain rule through sep = −n·g_q and |f|² = |g_q|².
    const double c = w_.normal * excess - w_.tangential * sep;
    s.segment<3>(q) += -c * nj + w_.tangential * gq;
    s.segment<3>(r) += w_.torque * gw;
    // n(ω) = R(ω) n₀ ⇒ ∂n/∂ω = −[n]× at ω = 0, so (∂n/∂ω)ᵀ v = n × v with v = ∂D̂/∂n = −c g_q.
    normal_part.segment<3>(r) += nj.cross(-c * gq);
  }
  if (plate_joints_.empty()) out.max_separation = 0;
  if (dx) {
    SpMat H(n, n);
    H.setFromTriplets(trip.begin(), trip.end());
    // The assembled triplets hold at least the lower triangle; use it as the symmetric matrix.
    const SpMat lower = H.triangularView<Eigen::Lower>();
    *dx = lower.selfadjointView<Eigen::Lower>() * s + normal_part;
  }
  if (seed) *seed = s;
  return out;
}

double PlateForceObjective::automatic_threshold(const simulate::Model& m) {
  VectorXd g = VectorXd::Zero(m.num_dofs());
  m.elastic_energy(&g, nullptr);
  std::vector<double> sep;
  for (const auto& u : m.design().umbrellas)
    for (int j : {u.top_joint, u.bottom_joint})
      sep.push_back(-m.joint_normal(j).dot(g.segment<3>(m.joint_position_dof(j))));
  if (sep.empty()) return 0;
  std::sort(sep.begin(), sep.end());
  // Linear interpolation between order statistics (numpy's default percentile).
  const double pos = 0.3 * static_cast<double>(sep.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const double t = pos - static_cast<double>(i);
  const double p30 = i + 1 < sep.size() ? (1 - t) * sep[i] + t * sep[i + 1] : sep[i];
  return std::min(p30, 0.0);
}

}  // namespace umbrella::design
