#pragma once
// Designs and profiles shared by the fab export tests (imported once per test process).
#include <string>

#include "umbrella/core/design.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/fab/parts/parts.hpp"
#include "umbrella/fab/parts/process_profile.hpp"

namespace umbrella::test {

inline const core::Design& fab_dome() {
  static const core::Design d =
      design::import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz");
  return d;
}
inline const core::Design& fab_saddle() {
  static const core::Design d =
      design::import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/saddle_5t.json.gz");
  return d;
}
/// A small designed cap (a few umbrellas, 400 mm, half a sphere's height): solids, meshes and
/// layouts of it stay fast.
inline const core::Design& fab_small_cap() {
  static const core::Design d = [] {
    design::DesignOptions o;
    o.grid.cells_across = 3;
    o.name = "cap-small";
    return design::design_from_target(design::spherical_cap(400.0, 0.5, 12), o).design;
  }();
  return d;
}
inline const fab::ProcessProfile& sls_profile() {
  static const fab::ProcessProfile p = fab::load_profile("sls-pa12");
  return p;
}
inline const fab::ProcessProfile& cnc_profile() {
  static const fab::ProcessProfile p = fab::load_profile("cnc-pp-pmma");
  return p;
}

}  // namespace umbrella::test
