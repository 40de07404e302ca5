// umbrella-fab bench validate: the flags of the scan-validation study (studies/validate_study.hpp);
// the target surface is read here.
#include <filesystem>
#include <memory>
#include <string>

#include "bench.hpp"
#include "shared.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/studies/validate_study.hpp"

namespace umbrella::cli {
namespace {

namespace fs = std::filesystem;

void register_bench_validate(CLI::App& bench, Action& action) {
  auto o = std::make_shared<studies::ValidateStudyOptions>();
  auto target_path = std::make_shared<std::string>();
  CLI::App* sub = bench.add_subcommand(
      "validate",
      "Time and peak memory of the `validate` code path (read the scan PLY, register, distances, "
      "coverage, write report/heatmap/histogram) on synthetic scans of the given sizes (random "
      "similarity pose, 0.2 % noise, 5 % outliers, 60 % coverage, shuffled), with the recovered pose "
      "and mean deviation checked against the truth. Writes validate.csv, validate.md and validate.json "
      "(s, MiB, mm; ratios against the first size). Exit code 4 when a size fails.");
  sub->footer(
      "Examples:\n  umbrella-fab bench validate -o study/\n"
      "  umbrella-fab bench validate -o study/ --sizes 20000,200000 --target saddle_target.obj\n");
  sub->add_option("-o,--output", o->out, "folder for validate.csv, validate.md and validate.json")
      ->required();
  sub->add_option("--sizes", o->sizes, "scan sizes (points, outliers included), comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(std::size_t{100}, std::size_t{200000000}))
      ->capture_default_str();
  sub->add_option("--target", *target_path,
                  "target surface: a mesh file (mm) or a design (.json, the authors' .json.gz: its target). "
                  "Default: the analytic saddle of the tests (no symmetry, so the pose is unambiguous; a "
                  "dome's tilt is ill-posed for a partial scan)");
  sub->add_option("--seed", o->seed, "seed of the synthetic scans")->capture_default_str();
  sub->add_option("--noise", o->noise, "σ of the scan noise, fraction of the target diagonal")
      ->capture_default_str();
  sub->add_option("--outliers", o->outliers, "share of outliers among the scan points")
      ->capture_default_str();
  sub->add_option("--coverage", o->coverage, "share of the target's area the scan sees")
      ->capture_default_str();
  sub->add_option("--registration-points", o->registration_points,
                  "voxel-grid points for ICP (the `validate` option)")
      ->capture_default_str();
  sub->add_option("--work-dir", o->work_dir,
                  "folder for the scan and output files of each size (default: a temporary folder)");
  sub->add_flag("--keep-files", o->keep_files, "keep the scan and output files");
  sub->callback([o, target_path, &action] {
    action = [o, target_path] {
      core::TriangleMesh target;
      std::string label;
      if (ends_with(*target_path, ".json") || ends_with(*target_path, ".json.gz")) {
        target = read_design_or_reference(*target_path).target;
        UMBRELLA_REQUIRE(!target.empty(), *target_path, ": the design has no target surface");
        label = str_cat("the target surface of ", fs::path(*target_path).filename().string(), " (",
                        target.faces.size(), " triangles)");
      } else if (!target_path->empty()) {
        target = io::read_triangle_mesh(*target_path);
        label = str_cat(fs::path(*target_path).filename().string(), " (", target.faces.size(), " triangles)");
      }
      return exit_code(studies::run_validate_study(*o, std::move(target), std::move(label)));
    };
  });
}

}  // namespace
UMBRELLA_BENCH_COMMAND(50, register_bench_validate);

}  // namespace umbrella::cli
