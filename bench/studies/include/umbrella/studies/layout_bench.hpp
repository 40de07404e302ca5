#pragma once
// The core of `umbrella-fab bench layout` (issue #7, "Benchmark: time and utilisation"): one
// design, one process, the layout (libnest2d: nest_cnc_sheets or arrange_sls_bed) against the
// shelf-packing baseline of the same parts (shelf_pack_baseline / shelf_pack_bed_baseline), both
// run in this process and both validated. Times are wall-clock seconds; ratios are layout /
// baseline (time: > 1 is slower; utilisation: > 1 is better).
//
// Utilisation, per container and overall:
//   CNC sheet: part area (outlines) / sheet area; overall: total part area / (sheets × sheet area).
//             Also the pile utilisation, per sheet: part area / bounding box of its footprints, and
//             overall: total part area / Σ those boxes (how compact the piles are, what tells two
//             layouts apart when they need the same number of sheets: the rest is one offcut).
//   SLS bed:  parts volume / used bed volume (floor area × highest top); overall: all parts /
//             Σ used volumes. Also per bed the full-bed density: parts volume / bed volume.
#include <limits>
#include <string>
#include <vector>

#include "umbrella/core/design.hpp"
#include "umbrella/fab/layout/bed_layout.hpp"
#include "umbrella/fab/layout/layout.hpp"
#include "umbrella/fab/parts/process_profile.hpp"

namespace umbrella::studies {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct LayoutBenchOptions {
  fab::LayoutOptions sheet;  ///< CNC: sheet size, margin, spacing, rotations (default 1000 × 600 mm)
  fab::BedOptions bed;       ///< SLS: bed (default the profile's), gap, copies
};

/// One sheet or bed of a layout.
struct LayoutBenchContainer {
  std::string label;               ///< "PP 3.0 mm" (CNC sheet: material, thickness) or "bed"
  int parts = 0;                   ///< parts (CNC) or bodies (SLS) on it
  double utilisation = 0;          ///< CNC: part area / sheet area; SLS: parts volume / used bed volume
  double pile_utilisation = kNaN;  ///< CNC: part area / footprints' bounding box; SLS: NaN
  double full_density = kNaN;      ///< SLS: parts volume / full bed volume; CNC: NaN
  double used_height_mm = kNaN;    ///< SLS: highest top above the floor, mm; CNC: NaN
};

/// One method (the layout or the baseline) on one design and process.
struct LayoutBenchRun {
  std::string method;              ///< "libnest2d" or "shelf"
  std::string error;               ///< what() of a failure (then no numbers); e.g. a body that fits no bed
  bool input_error = true;         ///< the failure was InvalidInput (the design does not fit), not a bug
  double seconds = kNaN;           ///< wall time of the call: arrangement + its validation, s
  double arrange_seconds = kNaN;   ///< the arrangement alone (the report's nest_seconds), s
  int parts = 0;                   ///< parts (CNC) or bodies (SLS) placed
  int containers = 0;              ///< sheets or beds used
  double utilisation = kNaN;       ///< overall (see the header comment)
  double pile_utilisation = kNaN;  ///< CNC: total part area / Σ pile boxes; SLS: NaN
  std::vector<LayoutBenchContainer> per_container;
  bool ok() const { return error.empty(); }
};

struct LayoutBenchRow {
  std::string design;     ///< label given by the caller
  std::string process;    ///< profile name
  std::string container;  ///< "sheet" or "bed"
  int umbrellas = 0;
  int copies = 1;                                    ///< SLS copies of the design
  double width_mm = 0, height_mm = 0, depth_mm = 0;  ///< sheet W × H (depth 0) or bed W × D × H
  double parts_seconds = 0;                          ///< build_parts wall time, s
  LayoutBenchRun layout, baseline;
  double time_ratio = kNaN;              ///< layout.seconds / baseline.seconds (NaN when one failed)
  double arrange_time_ratio = kNaN;      ///< layout.arrange_seconds / baseline.arrange_seconds
  double utilisation_ratio = kNaN;       ///< layout.utilisation / baseline.utilisation (NaN when one failed)
  double pile_utilisation_ratio = kNaN;  ///< CNC: layout / baseline pile utilisation
};

/// Builds the parts of `design` for `profile` and runs the layout and the baseline on them.
/// Failures of either run are recorded in the row (LayoutBenchRun::error), not thrown; a failure of
/// build_parts is thrown.
LayoutBenchRow bench_layout(const core::Design& design, const std::string& label,
                            const fab::ProcessProfile& profile, const LayoutBenchOptions& options);

}  // namespace umbrella::studies
