#pragma once
// Does the deployed structure stay deployed when the actuators are replaced by the passive
// spacers that are built (paper §5.2.3; fab's spacer: a rigid post of length s − plate thickness
// between the plates, glued to one plate at most)? A spacer pushes and never pulls: it is a
// one-sided contact on the plate gap a·(q_t − q_b) − s, and it holds the plates laterally and
// against tilting (static friction on the free face, the glue on the other; SpacerTerm says why
// this hold is not switched off when a spacer opens, and the check reports whether friction can
// supply it, and whether frictionless spacers would still hold).
// The check re-solves the equilibrium with the spacers instead of the actuators (same Newton
// solver, the final check's pins, no attraction) and reports per spacer whether it stayed in
// contact, its compression force and how far the plates opened.
#include <optional>
#include <string>
#include <vector>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

/// The spacers' mechanics. Physical units; the term converts them to model units (forces scale
/// by D², stiffnesses k [N/mm] by 1/D, torsional k [N·mm/rad] by 1/D³; D = mm per model unit).
struct SpacerSettings {
  /// Axial stiffness of a post, N/mm. fab's SLS spacer (PA12, E ≈ 1.7 GPa, hexagon 8 mm across
  /// flats: A = 55 mm², L = 12 mm) has EA/L ≈ 7800 N/mm; 5000 is of that order and about a
  /// thousand times an arm's bending stiffness (EI/ℓ³ of a 3 × 5 mm arm, ≈ 40 mm long: a few
  /// N/mm), so the post is nearly rigid next to what it holds, while the Hessian stays within
  /// ~20× the actuators' (k_h = 1 model unit = D N/mm, ≈ 260 N/mm on the dome).
  double normal_stiffness_n_per_mm = 5000;
  /// Lateral stiffness (static friction / glue), N/mm: of the order of the post's shear GA/L.
  double lateral_stiffness_n_per_mm = 2500;
  /// Tilt stiffness, N·mm/rad; unset: the flat end's k_n·I/A = k_n·5R²/24 for the hexagon of
  /// `width_mm` across flats (R = width/√3). 0 with a lateral stiffness of 0: a frictionless,
  /// unglued post (pushes only).
  std::optional<double> tilt_stiffness_nmm_per_rad;
  double width_mm = 8.0;  ///< across flats (fab's ProcessProfile::spacer_width_mm)
  /// Width of the C² onset of the contact (the penalty is cubic over the first `contact_width_mm`
  /// of compression, then quadratic): 1 µm, far below any length the check reports.
  double contact_width_mm = 1e-3;
  void validate() const;
};

/// One spacer per actuated umbrella, between its plate centres:
///   E = k_n ψ(p) + ½k_t |e − (e·a)a|² + ½k_r |n_t − R_b n̂_t|²,
///   p = s − a·u (compression), u = q_t − q_b, a = (n_t − n_b)/|n_t − n_b|,
///   e = u − R_b û: the lateral slip from where the spacer was put in (û, n̂_t: the offset and
///   the top normal at insertion, carried along by the bottom plate's rotation R_b, so a rigid
///   motion costs nothing). ψ(p) = 0 for p ≤ 0, p³/(6δ) for 0 < p < δ, ½p² − ½δp + δ²/6 beyond
///   (C²): the spacer pushes and never pulls.
/// Lateral slip and tilt are held by springs (sticking friction on the free face, glue on the
/// other) whether or not the spacer is pressed. They act across a, never along it, so they
/// cannot keep a spacer in contact; gating them by the contact (a smoothstep of p) was tried
/// and rejected: over a µm-wide onset the gate's slope times the slip energy is a spurious
/// normal force of hundreds of N, and Newton drifted for 1000 iterations on a dome that holds.
/// Whether friction can supply the lateral force is reported (SpacerResult::friction_ratio, to
/// compare with μ); a spacer that opens fails the check anyway, so the lateral hold it still
/// gets only affects the state reported for a structure that does not hold.
class SpacerTerm : public EnergyTerm {
 public:
  /// Spacers for `umbrellas` with centre spacings `spacing` (model units), inserted at the
  /// model's current state.
  SpacerTerm(const Model& m, std::vector<int> umbrellas, std::vector<double> spacing,
             const SpacerSettings& s);
  std::string name() const override { return "spacers"; }
  int count() const override { return static_cast<int>(umbrellas_.size()); }
  double evaluate(const Model& m, VectorXd* g, Triplets* H) const override;
  const std::vector<int>& umbrellas() const { return umbrellas_; }
  /// Compression p = s − a·u of spacer k at the model's state, model units (< 0: open).
  double compression(const Model& m, int k) const;
  /// Compressive force of spacer k, N (k_n ψ'(p)); 0 when open.
  double force_n(const Model& m, int k) const;
  /// The one-sided penalty ψ with its first two derivatives (for tests).
  static double penalty(double p, double delta, double* d1, double* d2);

 private:
  std::vector<int> umbrellas_;
  std::vector<double> spacing_;
  std::vector<Vec3> offset0_, top_normal0_;              ///< û, n̂_t (world, at insertion)
  std::vector<Eigen::Matrix3d> bottom_frame0_;           ///< the bottom plate's frame at insertion
  double kn_ = 0, kt_ = 0, kr_ = 0, delta_ = 0, D_ = 1;  ///< model units
};

struct SpacerCheckOptions {
  SpacerSettings spacer;
  /// A spacer has lost contact when its plates opened by more than this, mm (a spacer that
  /// carries no load sits at a gap of ~0; any real opening is far larger).
  double contact_tolerance_mm = 1e-4;
  /// The spacer-held state is in the actuated state's basin when no joint moved farther than
  /// this fraction of the target's bounding-box diagonal (8.8 mm on the dome). Measured on the
  /// dome: 0.17 mm when every spacer holds, 4.5 mm with 15 of 37 spacers open (each umbrella
  /// opens by a few mm and the structure stays deployed); a collapse towards the rest state moves
  /// plates by the difference of rest and deployed spacing, tens of mm.
  double basin_fraction = 0.01;
  /// Static friction coefficient on the spacer's free face (assumed, PA12 on PA12 or PMMA: about
  /// 0.3–0.5): a spacer whose lateral force exceeds μ × its compression slips unless it is
  /// located (a socket, a pin, glue on both faces).
  double friction_coefficient = 0.4;
  /// Also re-solve with frictionless, unglued spacers (no lateral or tilt hold) when the check
  /// holds: does the structure stay without any lateral location?
  bool frictionless_variant = true;
  /// Newton settings of the re-solve (the scene's, by default, with the release's tolerance).
  NewtonOptions newton;
  bool use_scene_newton = true;
};

struct SpacerResult {
  int umbrella = -1;
  double spacing_mm = 0;             ///< s, plate centre to plate centre (the post is s − plate thickness)
  double actuator_force_n = 0;       ///< what the actuator pushed with in the actuated state (< 0: pulled)
  double compression_n = 0;          ///< the spacer's force in the spacer-held state (>= 0)
  double opening_mm = 0;             ///< how far the plates separated beyond s (0 in contact)
  bool contact = true;               ///< opening <= contact tolerance
  double lateral_n = 0;              ///< friction force the spacer supplies sideways, N
  double friction_ratio = 0;         ///< lateral / compression (Coulomb: must stay below μ)
  double plate_displacement_mm = 0;  ///< largest move of its two plate centres
};

struct SpacerCheck {
  bool converged = false;
  std::string reason;
  int newton_iterations = 0;
  double gradient_norm = 0;
  std::vector<SpacerResult> spacers;
  int lost_contact = 0;
  Deviation actuated;  ///< deviation of the input (actuated) state
  Deviation held;      ///< of the spacer-held state
  double max_joint_displacement_mm = 0;
  double basin_limit_mm = 0;
  bool in_basin = false;  ///< max joint displacement <= basin_limit_mm
  bool holds = false;     ///< converged, every spacer in contact, in the basin
  /// Spacers in contact whose lateral force exceeds friction_coefficient × compression.
  int above_friction = 0;
  double max_friction_ratio = 0;
  /// The frictionless variant (options.frictionless_variant): same criteria.
  bool frictionless_checked = false, frictionless_converged = false, frictionless_holds = false;
  int frictionless_lost_contact = 0;
  double frictionless_max_joint_displacement_mm = 0;
  Deviation frictionless_held;
  ModelState state;  ///< the spacer-held state (placed as the final check places)
};

/// The check of the model's state (an equilibrium of `scene`, e.g. a validated deployment).
/// Throws InvalidInput for a scene without actuated umbrellas.
SpacerCheck spacer_check(const Model& actuated, const DeploymentOptions& scene,
                         const SpacerCheckOptions& options = {});

}  // namespace umbrella::simulate
