#pragma once
// Energy terms of the deployment problem (paper §4, eq. "U = E + D + B + εT") behind one
// interface (style.md §3): value, gradient and sparse Hessian (triplets) with identical
// arguments. A Problem holds exactly the terms a scene enables ("model only what a scene
// requires"); the Newton solver only sees their sum.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "umbrella/simulate/model.hpp"
#include "umbrella/simulate/target_surface.hpp"

namespace umbrella::simulate {

class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  virtual std::string name() const = 0;
  /// Number of elements (rods, actuators, joints, points) for reports.
  virtual int count() const = 0;
  /// Energy at the model's x; adds ∂/∂x into *gradient and ∂²/∂x² into *hessian when non-null.
  virtual double evaluate(const Model& m, VectorXd* gradient, Triplets* hessian) const = 0;
  /// As evaluate, for a consumer that keeps only the lower triangle (row >= col) of the Hessian:
  /// a term may then leave out the upper triangle's triplets (the default emits them all).
  virtual double evaluate_lower(const Model& m, VectorXd* gradient, Triplets* hessian) const {
    return evaluate(m, gradient, hessian);
  }
};

/// E: elastic energy of every rod (stretch, bend, twist).
class RodElasticTerm : public EnergyTerm {
 public:
  std::string name() const override { return "rod_elastic"; }
  int count() const override { return count_; }
  explicit RodElasticTerm(const Model& m) : count_(static_cast<int>(m.segments().size())) {}
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override { return m.elastic_energy(g, H); }
  double evaluate_lower(const Model& m, VectorXd* g, Triplets* H) const override {
    return m.elastic_energy(g, H, true);
  }

 private:
  int count_;
};

/// D: the linear actuators of paper §4 (method-notes §2.4), one per actuated umbrella:
///   L_u = w_u [k_α n_t·n_b + ½k_h (a·u − s_u)² + ½k_τ (|u|² − (a·u)²)],
///   u = q_t − q_b, a = (n_t − n_b)/|n_t − n_b|.
struct ActuatorSettings {
  std::vector<int> umbrellas;          ///< actuated umbrellas (all by default)
  std::vector<double> weights;         ///< w_u, per entry of `umbrellas`
  std::vector<double> target_spacing;  ///< s_u in model units, per entry of `umbrellas`
  double k_alpha = 1, k_height = 1, k_tangent = 1;
};
class ActuatorTerm : public EnergyTerm {
 public:
  explicit ActuatorTerm(ActuatorSettings s) : s_(std::move(s)) {}
  std::string name() const override { return "actuators"; }
  int count() const override { return static_cast<int>(s_.umbrellas.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;
  ActuatorSettings& settings() { return s_; }
  const ActuatorSettings& settings() const { return s_; }

 private:
  ActuatorSettings s_;
};

/// B: C² angle-bound barrier b(c) = (ln((B−A)/(B−c)))³₊ on α − hi and lo − α of every hinge
/// (paper §4, a = A = −0.02, b = B = 10; method-notes §2.5).
class AngleBarrierTerm : public EnergyTerm {
 public:
  explicit AngleBarrierTerm(const Model& m, double activation = -0.02, double infinite = 10.0);
  std::string name() const override { return "angle_barrier"; }
  int count() const override { return static_cast<int>(joints_.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;
  /// The scalar barrier and its derivatives (exposed for tests).
  static double barrier(double c, double A, double B, double* d1, double* d2);

 private:
  std::vector<int> joints_;
  double A_, B_;
};

/// Midsurface query points (paper §5.2.2): every X-joint, then every umbrella's ½(q_t + q_b).
struct QueryPoint {
  int joint_a = -1, joint_b = -1;   ///< joint_b >= 0: midpoint of two plate centres
  bool boundary = false;            ///< projects to ∂S (valence-2 X-joints)
  std::optional<Vec3> rest_target;  ///< m̄ in model units (none for boundary points)
};
std::vector<QueryPoint> midsurface_query_points(const Model& m);
Vec3 query_position(const Model& m, const QueryPoint& p);

/// εT: attraction to the target surface (method-notes §2.6):
///   T = ½ Σ_i [W_i |Q_i − Q̄_i|² + W_s,i |Q_i − P(Q_i)|²],  E = (ε / l0²) T.
struct AttractionSettings {
  double weight = 0.1;                 ///< ε (pre-deployment default of the authors)
  double rest_target_share = 0.99999;  ///< jp: share of W on the correspondences m̄
  double boundary_multiplier = 1.0;
  /// p of the surface part, Σ W_s·(2/p)·s_ref·(s/s_ref)^(p/2) with s = ½|Q − P(Q)|²: 2 is the
  /// authors' least squares; a larger p (>= 4) weights the worst points more, towards the
  /// maximum deviation (a smooth minimax). s_ref = ½·reference², reference in model units.
  double surface_power = 2.0;
  double surface_reference = 0.0;
};
class AttractionTerm : public EnergyTerm {
 public:
  AttractionTerm(const Model& m, std::shared_ptr<const TargetSurface> target, AttractionSettings s);
  std::string name() const override { return "target_attraction"; }
  int count() const override { return static_cast<int>(points_.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;
  void set_weight(double w) { s_.weight = w; }
  /// Changes the surface part's power p and reference distance (AttractionSettings).
  void set_surface_power(double power, double reference);
  double weight() const { return s_.weight; }
  /// The rigid motion (R, t) of the current shape that minimises this term's energy, by
  /// weighted Kabsch iterations with re-projected closest points. This is where a vanishing
  /// attraction (ε → 0) places a structure whose shape it no longer changes.
  std::pair<core::Mat3, Vec3> best_rigid_motion(const Model& m, int iterations = 30) const;

 private:
  std::shared_ptr<const TargetSurface> target_;
  AttractionSettings s_;
  std::vector<QueryPoint> points_;
  std::vector<double> w_rest_, w_surface_;
  double l0_ = 1;
  /// φ(s), φ'(s), φ''(s) of the surface part (AttractionSettings::surface_power).
  struct SurfacePull {
    double value, slope, curvature;
  };
  SurfacePull surface_pull(double s) const;
  /// Per query point, the target face of its last closest point: a search hint only (the
  /// energy does not depend on it), so evaluate() stays logically const. Not for concurrent
  /// evaluations of one term object.
  mutable std::vector<int> face_hint_;
};

/// Optional gravity on every rod vertex (density in kg/m³ from the materials): E = Σ m g·x.
class GravityTerm : public EnergyTerm {
 public:
  GravityTerm(const Model& m, double g_mm_s2 = 9810.0, Vec3 direction = -Vec3::UnitZ());
  std::string name() const override { return "gravity"; }
  int count() const override { return static_cast<int>(mass_.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;

 private:
  std::vector<double> mass_;  ///< per segment: mass per rod vertex in energy-consistent units
  Vec3 force_dir_;
  double g_;
};

/// S: temporary supports (a deployment plan's posts or jig, issue 18): joint j held near a fixed
/// point p_j by a stiff spring, ½ k Σ_j |q_j − p_j|², positions only (a post with a ball end does
/// not hold the joint's rotation). Removed before the structure's own equilibrium is reported.
struct SupportPoint {
  int joint = -1;
  Vec3 position;  ///< model units
};
class SupportTerm : public EnergyTerm {
 public:
  SupportTerm(std::vector<SupportPoint> points, double stiffness)
      : points_(std::move(points)), k_(stiffness) {}
  std::string name() const override { return "supports"; }
  int count() const override { return static_cast<int>(points_.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;
  const std::vector<SupportPoint>& points() const { return points_; }

 private:
  std::vector<SupportPoint> points_;
  double k_;
};

/// The assembled deployment problem: the enabled terms, fixed variables and bounds.
class Problem {
 public:
  explicit Problem(Model& m) : model_(m), fixed_(m.num_dofs(), false) {}
  Model& model() { return model_; }
  const Model& model() const { return model_; }
  void add(std::unique_ptr<EnergyTerm> t) { terms_.push_back(std::move(t)); }
  template <typename T>
  T* find() const {
    for (const auto& t : terms_)
      if (auto* p = dynamic_cast<T*>(t.get())) return p;
    return nullptr;
  }
  const std::vector<std::unique_ptr<EnergyTerm>>& terms() const { return terms_; }
  /// Total energy and derivatives at the model's x.
  double evaluate(VectorXd* gradient, Triplets* hessian) const;
  double energy() const { return evaluate(nullptr, nullptr); }
  double elastic_energy() const { return model_.elastic_energy(); }
  std::vector<std::pair<std::string, double>> term_energies() const;

  void fix(int dof) { fixed_[dof] = true; }
  void unfix_all() { std::fill(fixed_.begin(), fixed_.end(), false); }
  const std::vector<bool>& fixed() const { return fixed_; }
  /// Fixes the α of every rigid joint (they have no hinge; method-notes §2.1).
  void fix_rigid_angles();
  /// Pins q and ω of a joint (validation without attraction, paper §4).
  void pin_joint(int j);
  int num_free() const;

 private:
  Model& model_;
  std::vector<std::unique_ptr<EnergyTerm>> terms_;
  std::vector<bool> fixed_;
};

/// The joint nearest the centroid of all plate centres (the authors pin a central joint).
int central_joint(const Model& m);

}  // namespace umbrella::simulate
