#pragma once
// Speed figures as ratios measured side by side (issue 17): another deployment program runs on the
// same design right after ours, alternating, on the same machine, and only the ratio of the solve
// times is reported. Absolute times from another day or host are not comparable (the same binary
// ran 1.7x faster on one host than on another of the same kind).
//
// Two kinds of other program:
//  * the authors' simulator (`umbrella_anchor`, their public release built for timing; it reads
//    the authors' design format and prints one JSON line with its Newton iterations and solve
//    seconds, construction excluded, release round included);
//  * a baseline build of umbrella-fab (another version of this program), run as
//    `umbrella-fab -q deploy DESIGN.json -o … --report …`; its report's wall_time_s is the same
//    deploy() time this process measures for itself. It makes the ratio to the authors
//    transitive on machines where their binary cannot run (it is built with AVX-512).
#include <string>
#include <vector>

namespace umbrella::studies {

/// One timed run of an external program.
struct ExternalRun {
  bool ok = false;
  std::string error;           ///< why it did not run (e.g. an illegal instruction)
  double solve_s = 0;          ///< solve time, construction excluded, s
  int newton_iterations = 0;   ///< all rounds, the release included
  std::vector<int> per_round;  ///< Newton iterations per round (authors' binary)
};

/// Runs the authors' simulator on an authors'-format design (`.json` / `.json.gz`) with their
/// ablation pipeline (weights logspace(-3, 0, 4), energy limit 2.5, then the release at
/// attraction 1e-9), one run, `threads` threads.
ExternalRun run_reference_binary(const std::string& binary, const std::string& reference_design, int threads);

/// Runs a baseline umbrella-fab's `deploy` with its defaults on a design in our format, with
/// OMP_NUM_THREADS = `threads`; `scratch_dir` receives its outputs.
ExternalRun run_baseline_binary(const std::string& binary, const std::string& design_json, int threads,
                                const std::string& scratch_dir);

/// Median of a non-empty list.
double median(std::vector<double> v);

/// Sets the threads of this process's rod assembly (OpenMP) for the next solves.
void set_threads(int threads);

}  // namespace umbrella::studies
