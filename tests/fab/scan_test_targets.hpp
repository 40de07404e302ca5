#pragma once
// The targets the scan-validation tests of fab/ share, made once per test process (the CLI tests
// include scan_test_support.hpp without linking design/, hence a header of their own).
#include "scan_test_support.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::test {

/// The authors' dome target (data/reference/hemisphere_5t.json.gz), read once per test process.
inline const core::TriangleMesh& reference_dome_target() {
  static const core::TriangleMesh m =
      design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz").target;
  return m;
}
/// analytic_saddle() with its defaults, made once per test process.
inline const core::TriangleMesh& default_analytic_saddle() {
  static const core::TriangleMesh m = analytic_saddle();
  return m;
}

}  // namespace umbrella::test
