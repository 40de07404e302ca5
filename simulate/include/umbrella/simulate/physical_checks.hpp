#pragma once
// Physical checks of a deployed state ("numbers stay honest at the extremes", architecture.md):
// what a result must satisfy before anyone builds on it. Used by the extremes tests and by
// `umbrella-fab bench extremes`.
#include <string>
#include <vector>

#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate {

struct PhysicalCheckOptions {
  /// Rod edges must keep at least this fraction of their rest length, and at most its inverse
  /// (the beams are nearly inextensible: a collapsed or torn edge means a broken state).
  double min_edge_ratio = 0.5;
  /// Largest turning angle between consecutive edges of one rod, rad: an edge folded back onto
  /// its neighbour (angle near π) is inverted.
  double max_turning_angle = 0.5 * 3.14159265358979323846;
  /// Hinge angles may leave [lo, hi] by at most this much, rad (the barrier is a soft C²
  /// penalty, so small excursions are expected).
  double max_bound_violation = 0.1;
};

struct PhysicalCheck {
  bool ok = true;
  std::vector<std::string> failures;              ///< one line per violated check
  bool finite = true;                             ///< variables, geometry, energies, gradient and deviation
  double min_edge_ratio = 0, max_edge_ratio = 0;  ///< deformed / rest edge length, over all rods
  double max_turning_angle = 0;                   ///< rad
  double max_bound_violation = 0;                 ///< rad, 0 when every hinge is within bounds
  int hinges_out_of_bounds = 0;                   ///< beyond PhysicalCheckOptions::max_bound_violation
  int inverted_umbrellas = 0;          ///< top plate not above the bottom plate along the umbrella axis
  double min_plate_separation_mm = 0;  ///< must exceed the plate thickness (no overlap)
};

/// Checks the model's current state. For a converged report, also that its gradient norm is
/// below `gradient_tolerance`; for a failed one, that it says why (a non-empty reason).
PhysicalCheck check_physical(const Model& m, const DeploymentReport& report, double gradient_tolerance,
                             const PhysicalCheckOptions& options = {});

}  // namespace umbrella::simulate
