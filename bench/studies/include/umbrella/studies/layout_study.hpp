#pragma once
// `umbrella-fab bench layout`: time and utilisation of the CNC sheet nesting and the SLS bed
// arrangement (issue #7) on the given designs plus a generated 300+ umbrella hemisphere, each
// against the shelf-packing baseline run on the same parts in the same process (bench_layout,
// layout_bench.hpp, defines the figures). Outputs layout.csv, layout.md and layout.json (written
// atomically; lengths mm, times s, utilisation fractions, ratios layout / baseline).
#include <string>
#include <utility>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

struct LayoutStudyOptions {
  std::vector<std::string> processes{"cnc-pp-pmma", "sls-pa12"};  ///< profiles (names or FILE.json)
  std::string out;                                                ///< folder for the reports (created)
  double sheet_width_mm = 1000;                        ///< CNC stock sheet, mm (the `layout` default)
  double sheet_height_mm = 600;                        ///< CNC stock sheet, mm
  std::vector<double> rotations_deg{0, 90, 180, 270};  ///< allowed rotations in degrees
  std::vector<int> copies{1, 8};  ///< SLS: copies of each design in the bed (one run each)
  bool no_large = false;          ///< skip the generated 300+ umbrella design
};

/// `designs`: (label, design) pairs read by the caller. Failed when a layout or baseline fails
/// other than by a part that does not fit; InvalidInput when there is no design at all.
StudyStatus run_layout_study(const LayoutStudyOptions& o,
                             std::vector<std::pair<std::string, core::Design>> designs);

}  // namespace umbrella::studies
