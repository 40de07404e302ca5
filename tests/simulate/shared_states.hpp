#pragma once
// Expensive states shared by the tests of this binary (computed once per process).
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

}  // namespace umbrella::simulate::test_states
