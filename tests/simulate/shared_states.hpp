#pragma once
// Expensive states shared by the tests of this binary (computed once per process), and helpers.
#include <algorithm>
#include <vector>

#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/deployment.hpp"

namespace umbrella::simulate::test_states {

inline const core::Design& dome_design() {
  static const core::Design d = design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz");
  return d;
}

struct Deployed {
  Model model;
  DeploymentReport report;
};

/// The dome deployed with the default settings.
inline const Deployed& deployed_dome() {
  static const Deployed s = [] {
    Model m(dome_design());
    DeploymentReport r = deploy(m, DeploymentOptions{});
    return Deployed{m, r};
  }();
  return s;
}

/// The largest distance between the same joint of two models of one design, mm.
inline double largest_joint_distance(const Model& a, const Model& b) {
  const std::vector<Vec3> ja = joint_positions_mm(a), jb = joint_positions_mm(b);
  double worst = 0;
  for (std::size_t j = 0; j < ja.size(); ++j) worst = std::max(worst, (ja[j] - jb[j]).norm());
  return worst;
}

}  // namespace umbrella::simulate::test_states
