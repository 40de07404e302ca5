#pragma once
// The deployment-force term D̂ of the design objective (paper §5.2.3, method-notes §3.3).
//
// A fabricated umbrella replaces the linear actuator by a passive spacer between its two plates,
// which can only push them apart. So at the deployed equilibrium the elastic forces the arms put
// on each plate centre j, f_j = −∂E_el/∂q_j (elastic energy only: the actuator's own force
// cancels it at equilibrium and would make the term vanish up to round-off, §5.2.3), must
// compress the spacer. With the plate's outward normal n_j, sep_j = n_j·f_j > 0 is tension.
//
//   D̂ = ½ w_n Σ_j (sep_j − ε)₊²  +  ½ w_t Σ_j (|f_j|² − sep_j²)  +  ½ w_τ Σ_j |τ_j|²,
//
// τ_j = −∂E_el/∂ω_j, ε the activation threshold (c_min = −ε of the paper; the authors use
// min(30th percentile of the initial sep_j, 0)). As in the authors' code the tangential part is the
// squared norm, not squared again (method-notes §3.3).
//
// D̂ is a function of the gradient ∇E_el(x, L) and of the plate normals n_j(ω_j), so
//   ∂D̂/∂x = H_el s + Σ_j (∂n_j/∂ω_j)ᵀ ∂D̂/∂n_j,     ∂D̂/∂L = (∂²E_el/∂L∂x) s,
// with the "seed" s = ∂D̂/∂(∇E_el) (nonzero only on the plate centres' q and ω rows) — the same
// mixed derivative that the adjoint gradient of the design objective already needs (§5.2.4).
// Derivatives are taken at ω = 0 (after Model::reset_parametrization), where ∂n/∂ω = −[n]×.
#include <Eigen/Core>

#include "umbrella/simulate/model.hpp"

namespace umbrella::design {

struct PlateForceWeights {
  double normal = 1;      ///< w_n (authors: 1)
  double tangential = 0;  ///< w_t (authors: 0)
  double torque = 0;      ///< w_τ (authors: 0)
  /// ε in model force units (N / length_scale²): a plate is penalised once sep_j > ε.
  double threshold = 0;
};

struct PlateForceValue {
  double value = 0;           ///< D̂, model units
  int tensile_plates = 0;     ///< plates with sep_j > 0
  double max_separation = 0;  ///< max_j sep_j, model force units
};

class PlateForceObjective {
 public:
  /// The plate centres of every umbrella of the model's design (top and bottom joint).
  PlateForceObjective(const simulate::Model& m, const PlateForceWeights& w);

  /// D̂ at the model's current x. With `dx`, ∂D̂/∂x (size num_dofs, exact only at ω = 0); with
  /// `seed`, s = ∂D̂/∂(∇E_el) for the rest-length derivative (∂²E/∂L∂x)·s.
  PlateForceValue evaluate(const simulate::Model& m, Eigen::VectorXd* dx = nullptr,
                           Eigen::VectorXd* seed = nullptr) const;

  /// The authors' ε: min(30th percentile of the separations sep_j at x, 0), model units.
  static double automatic_threshold(const simulate::Model& m);

  const PlateForceWeights& weights() const { return w_; }

 private:
  PlateForceWeights w_;
  std::vector<int> plate_joints_;
};

}  // namespace umbrella::design
