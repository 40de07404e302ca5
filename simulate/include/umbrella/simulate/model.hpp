#pragma once
// The reduced-coordinate simulation model of an umbrella mesh (paper §3.3, method-notes §2.1–§2.3):
// discrete elastic rods (Bergou et al. 2008/2010) whose terminal edges are bound to generalised
// hinge joints. Internally everything is in *normalised* lengths (mm / length_scale, the rest
// bounding-box diagonal of the joints) so that the authors' weights (actuator, attraction,
// tolerances) carry over unchanged; E is in MPa, so energies are in MPa·(length unit)³.
//
// Variable vector x = [segment blocks..., joint blocks...]:
//   segment block (n edges): free vertices 2..n−2 (3 each), then θ of edges 1..n−2;
//   joint block: q (3), ω (3, incremental rotation vector), α (1), then one terminal-edge length
//   l_e per attached segment (leaf A first, then leaf B).
// Vertices 0,1 and n−1,n of every rod and the material frames of the terminal edges are
// functions of the joint variables (method-notes §2.3); ω and the rods' θ are reset to zero after
// every accepted Newton step (reset_parametrization), so derivatives are always taken at ω = 0
// where the exponential map has no singularity.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"

namespace umbrella::simulate {

using core::Vec3;
using Eigen::VectorXd;
using Triplets = std::vector<Eigen::Triplet<double>>;

struct ModelOptions {
  /// Edges per rod segment (method-notes §1.6: the authors use 10). Minimum 5 so that every
  /// bending stencil touches at most one joint.
  int edges_per_segment = 10;
  /// Young's modulus of plate rods divided by that of arms; <= 0 keeps the design's materials
  /// (the authors' 14000/1400 = 10).
  double plate_stiffness_ratio = 0;
  void validate() const;
};

/// Stiffnesses of a rectangular cross-section (method-notes §2.2), normalised units.
struct RodStiffness {
  double stretch = 0;                           ///< k_s = E·A
  double bend_stiff = 0;                        ///< B1 = E t w³/12, pairs with (κb·d2)²
  double bend_soft = 0;                         ///< B2 = E w t³/12, pairs with (κb·d1)²
  double twist = 0;                             ///< β = G·J (rectangle torsion constant)
  double area = 0, inertia1 = 0, inertia2 = 0;  ///< for the mass metric (density 1)
};
RodStiffness rectangle_stiffness(double E, double nu, double width, double thickness);

/// A rod terminal edge bound to a joint leaf.
struct TerminalEdge {
  int joint = -1;
  int segment = -1;
  bool at_start = true;   ///< edge 0 (true) or edge n−1 (false) of its segment
  double leaf_sign = -1;  ///< leaf A rotates by −α/2, leaf B by +α/2
  Vec3 local_tangent = Vec3::Zero(), local_normal = Vec3::Zero(),
       local_offset = Vec3::Zero();  ///< joint frame, α = 0
  double rest_length = 0;
  int length_dof = -1;
};

struct JointState {
  Eigen::Matrix3d frame;       ///< columns b, n×b, n (world), updated at every parametrisation reset
  int dof = -1;                ///< offset of q in x
  std::vector<int> terminals;  ///< indices into Model::terminals(), in length-dof order
  bool hinge = false;
};

struct SegmentState {
  int edges = 0;
  int dof = -1;  ///< offset of the first free vertex in x
  double rest_edge_length = 0;
  RodStiffness stiffness;
  std::array<int, 2> terminal{-1, -1};  ///< start and end terminal edges
  bool is_arm = true;
  std::vector<Vec3> ref_tangent;   ///< per edge: tangent at the last reset
  std::vector<Vec3> ref_director;  ///< per edge: material d1 at the last reset
};

/// Current full-coordinate geometry (all rod vertices and material frames), normalised units.
struct RodGeometry {
  std::vector<std::vector<Vec3>> vertices;  ///< per segment, n+1 points
  std::vector<std::vector<Vec3>> d1, d2;    ///< per segment, per edge
};

/// Everything that defines a configuration beyond the design: variables and the frames they are
/// measured from. Saved in deployed.json so that analyses restart from the exact state.
struct ModelState {
  VectorXd x;
  std::vector<Eigen::Matrix3d> joint_frames;
  std::vector<std::vector<Vec3>> ref_tangents, ref_directors;
};

class Model {
 public:
  Model(const core::Design& design, const ModelOptions& options = {});

  const core::Design& design() const { return design_; }
  const ModelOptions& options() const { return options_; }
  double length_scale() const { return length_scale_; }  ///< mm per model unit
  int num_dofs() const { return num_dofs_; }
  const VectorXd& x() const { return x_; }
  /// Sets the variables (no reset). Use reset_parametrization() after accepting a step.
  void set_x(const VectorXd& x) { x_ = x; }
  /// Folds R(ω) into every joint frame and the rods' θ into their reference directors, then
  /// zeroes ω and θ. The configuration (and every energy) is unchanged.
  void reset_parametrization();

  // DoF index helpers.
  int joint_position_dof(int j) const { return joints_[j].dof; }
  int joint_rotation_dof(int j) const { return joints_[j].dof + 3; }
  int joint_angle_dof(int j) const { return joints_[j].dof + 6; }
  const std::vector<TerminalEdge>& terminals() const { return terminals_; }
  const std::vector<SegmentState>& segments() const { return segments_; }
  const std::vector<JointState>& joints() const { return joints_; }

  Vec3 joint_position(int j) const { return x_.segment<3>(joints_[j].dof); }
  double joint_angle(int j) const { return x_[joints_[j].dof + 6]; }
  /// World hinge axis n (plate normal for plate centres) including the pending rotation ω.
  Vec3 joint_normal(int j) const;
  /// Rest (design) length of the shortest rod edge: scale for bounds and step limits.
  double min_rest_edge_length() const { return min_rest_edge_; }
  /// Lower bound on every terminal-edge length variable (paper §4: l_e ≥ ε).
  double terminal_length_lower_bound() const { return 0.01 * min_rest_edge_; }

  /// Full-coordinate geometry of every rod at the current x.
  RodGeometry rod_geometry() const;
  /// Elastic energy of the rods only (stretch + bend + twist), and optionally derivatives.
  /// `lower_only`: the Hessian triplets cover the lower triangle (row >= col) only, half the
  /// memory traffic for a consumer that stores the lower triangle (the Newton solver).
  double elastic_energy(VectorXd* gradient = nullptr, Triplets* hessian = nullptr,
                        bool lower_only = false) const;
  /// Per-term split of the rod energy (stretch, bend, twist) for reports.
  std::array<double, 3> elastic_energy_split() const;
  /// Mass metric pushed through the terminal-edge maps, triplets. Lumped (method-notes §2.8,
  /// the Newton solver's Hessian modification, as in the authors' code) or consistent
  /// (method-notes §2.2: ρAℓ̄[I/3, I/6; I/6, I/3] per edge plus the cross-section's rotational
  /// inertia; used by the stiffness analysis, §2.11). Density 1, as the authors.
  void mass_metric(Triplets& out, bool consistent = false) const;
  /// Bounding-box diagonal of all rod vertices (the attraction term's l0, method-notes §2.6).
  double rod_bbox_diagonal() const;

  ModelState state() const;
  /// Restores a saved state; throws InvalidInput when it does not fit this model.
  void set_state(const ModelState& s);
  /// The same for a state of a model of the same topology whose length unit is
  /// `source_length_scale` mm (another design's heights change the rest bounding box, the unit):
  /// positions and edge lengths are converted, angles kept.
  void set_state_from(const ModelState& s, double source_length_scale);
  /// The configuration of `src`, a model of the same design with other edges per segment (issue
  /// 22: continue on the full model from an optimum of the cheap one). Joints (positions, frames,
  /// opening angles) are copied; terminal edges keep their stretch (length × ℓ̄_this / ℓ̄_src); the
  /// interior vertices are spaced evenly in arclength along the source centreline between the
  /// terminal edges, and each interior edge takes the source's material director at its midpoint
  /// (twist 0 against it). A state near the source's equilibrium, not an equilibrium of this
  /// discretisation: re-solve it (a few Newton steps). Throws InvalidInput for another design.
  void set_state_from_model(const Model& src);
  /// Moves the whole structure rigidly: x ↦ R x + t (joints, frames, rods, reference frames).
  void apply_rigid_motion(const Eigen::Matrix3d& R, const Vec3& t);
  /// Sets α on every hinge (symmetry breaking before deployment, method-notes §2.3).
  void set_hinge_angles(double alpha);

  // --- Rest-length design variables (paper §3.3.4, method-notes §3.1) ---
  /// Rest length L_s of segment s in model units: (n − 1)·ℓ̄_s, since every edge of a segment
  /// (terminal edges included) has rest length ℓ̄_s = L_s/(n − 1).
  double segment_rest_length(int s) const;
  /// Sets L_s: updates ℓ̄_s = L/(n − 1) and both terminal edges' rest lengths. Joint geometry and
  /// x are unchanged (the design variables only act through the rod energies). Throws
  /// InvalidInput for a bad index or L <= 0.
  void set_segment_rest_length(int s, double L_model);
  /// Per segment (stretch, bend, twist) energies at the current x; sums to elastic_energy_split().
  std::vector<std::array<double, 3>> elastic_energy_per_segment() const;
  /// ∂E/∂L_s for every segment at fixed x. With all edges of a segment sharing ℓ̄, bending and
  /// twisting scale as 1/ℓ̄ (∂/∂ℓ̄ = −E/ℓ̄) and stretching ½k(l/ℓ̄ − 1)²ℓ̄ gives −½ks² − ks with
  /// s = l/ℓ̄ − 1; then ∂E/∂L_s = ∂E/∂ℓ̄_s / (n − 1).
  VectorXd elastic_energy_rest_length_gradient() const;

 private:
  core::Design design_;
  ModelOptions options_;
  double length_scale_ = 1;
  int num_dofs_ = 0;
  double min_rest_edge_ = 0;
  VectorXd x_;
  std::vector<JointState> joints_;
  std::vector<SegmentState> segments_;
  std::vector<TerminalEdge> terminals_;
};

}  // namespace umbrella::simulate
