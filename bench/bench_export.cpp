// Export benchmark (issue 6): time per umbrella for the part solids, STEP and STL, for both
// process profiles, on the bundled dome and saddle. Ratios are against the first row (baseline
// run in this process). Writes into a temporary folder.
#include <cstdio>
#include <filesystem>
#include <string>

#include "umbrella/design/reference_import.hpp"
#include "umbrella/fab/exporter.hpp"
#include "umbrella/fab/parts/process_profile.hpp"
#include "umbrella/studies/study.hpp"

using namespace umbrella;

int main() {
  const auto dir = std::filesystem::temp_directory_path() / "umbrella-bench-export";
  std::filesystem::create_directories(dir);
  std::printf("%-20s %-12s %5s %9s %9s %9s %9s %7s\n", "design", "profile", "umbr", "solids_s", "step_s",
              "stl_s", "ms/umbr", "ratio");
  double baseline = 0;
  for (const char* name : {"hemisphere_5t", "saddle_5t"}) {
    const core::Design d =
        design::import_reference_file(std::string(UMBRELLA_DATA_DIR) + "/" + name + ".json.gz");
    for (const char* prof : {"sls-pa12", "cnc-pp-pmma"}) {
      fab::ExportOptions o;
      o.step_path = (dir / "bench.step").string();
      o.stl_path = (dir / "bench.stl").string();
      const auto t0 = studies::Clock::now();
      const fab::ExportReport r = fab::export_design(d, fab::load_profile(prof), o);
      const double total = studies::seconds_since(t0);
      if (baseline == 0) baseline = total / r.umbrellas;
      std::printf("%-20s %-12s %5zu %9.3f %9.3f %9.3f %9.1f %7.2f\n", name, prof, r.umbrellas,
                  r.seconds_solids, r.seconds_step, r.seconds_stl, 1000 * total / r.umbrellas,
                  total / r.umbrellas / baseline);
    }
  }
  std::filesystem::remove_all(dir);
  std::printf("# ratio: time per umbrella relative to the first row (baseline in this process)\n");
  return 0;
}
