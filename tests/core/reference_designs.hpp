#pragma once
// The two bundled reference designs, imported once per test process.
#include <string>

#include "umbrella/core/design.hpp"
#include "umbrella/design/reference_import.hpp"

namespace umbrella::test {

inline std::string reference_file(const std::string& name) {
  return std::string(UMBRELLA_DATA_DIR) + "/" + name;
}

inline const core::Design& dome() {
  static const core::Design d = design::import_reference_file(reference_file("hemisphere_5t.json.gz"));
  return d;
}
inline const core::Design& saddle() {
  static const core::Design d = design::import_reference_file(reference_file("saddle_5t.json.gz"));
  return d;
}

}  // namespace umbrella::test
