#pragma once
// `umbrella-fab bench validate`: time and memory of the `validate` code path on synthetic scans of
// 100 k, 1 M and 5 M points (issue #8, "Benchmark"), with the recovered pose and deviations
// checked against the known truth (bench_scan_validation, scan_bench.hpp, defines the figures).
// Ratios against the first (smallest) size run in the same process. Outputs validate.csv,
// validate.md and validate.json (written atomically; lengths mm, times s, memory MiB).
#include <cstddef>
#include <string>
#include <vector>

#include "umbrella/core/geometry.hpp"
#include "umbrella/studies/study.hpp"

namespace umbrella::studies {

struct ValidateStudyOptions {
  std::string out;                                           ///< folder for the reports (created)
  std::vector<std::size_t> sizes{100000, 1000000, 5000000};  ///< scan sizes (points, outliers included)
  unsigned seed = 1;                                         ///< of the synthetic scans
  int registration_points = 2000;  ///< voxel-grid points for ICP (the `validate` option)
  double noise = 0.002;            ///< σ of the scan noise, fraction of the target diagonal
  double outliers = 0.05;          ///< share of outliers among the scan points
  double coverage = 0.6;           ///< share of the target's area the scan sees
  std::string work_dir;            ///< scan and output files of each size ("" = a temporary folder)
  bool keep_files = false;         ///< keep the scan and output files
};

/// `target` (mm) and its `label` for the reports; an empty target means the analytic saddle of the
/// tests. Failed when a size fails.
StudyStatus run_validate_study(const ValidateStudyOptions& o, core::TriangleMesh target, std::string label);

}  // namespace umbrella::studies
