// Deployment benchmark (issues 3 and 17). For each design, with one thread and with two:
//  * our deployment with the defaults (the authors' weight schedule and energy limit, then the
//    release), timed in this process (deploy(): solve only, the model's construction excluded);
//  * with --reference-binary, the authors' simulator on the same design right after ours
//    (alternating, median of --runs), solve time including its release round;
//  * with --baseline-binary, another build of umbrella-fab (e.g. the previous release) the same
//    way, for a transitive ratio where the authors' binary cannot run;
// and prints the ratios of the medians with the Newton iterations of both sides. A detail table
// gives, for one thread, the rounds and the release apart, the shares of assembly and
// factorisation, the time per iteration next to one Hessian assembly and one numeric
// factorisation measured in the same process, and our faster continuation (--fast) with its
// joint distance to the defaults' result.
// Usage: bench_deploy [--reference-binary PATH] [--baseline-binary PATH] [--runs N]
//                     [--threads 1,2] [design.json | reference.json.gz ...]
// (default designs: the bundled dome and saddle). Benchmarks are not run by ctest.
#include <Eigen/CholmodSupport>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "umbrella/core/design_json.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/studies/side_by_side.hpp"
#include "umbrella/studies/study.hpp"

using namespace umbrella;
using studies::Clock;

namespace {

bool is_reference_format(const std::string& path) {
  return path.find(".json.gz") != std::string::npos || path.find("_5t") != std::string::npos;
}

core::Design load(const std::string& path) {
  return is_reference_format(path) ? design::import_reference_file(path) : core::read_design(path);
}

std::string stem(const std::string& path) {
  return path.substr(path.find_last_of('/') + 1);
}

struct Detail {
  std::string name;
  int umbrellas = 0, dofs = 0, iterations = 0;
  int round_iterations = 0, check_iterations = 0;  ///< weight rounds / release (final check)
  double round_s = 0, check_s = 0;
  double wall = 0, assembly = 0, factorization = 0, one_assembly = 0, one_factorization = 0, deviation = 0;
  double joint_diff_rel = -1;  ///< fast rows: largest joint distance to the defaults' run / diagonal
  bool converged = false;
  std::vector<simulate::Vec3> joints;
};

// One assembly and one numeric factorisation at a deformed state, in this process.
void probe_costs(const simulate::Model& m, Detail& r) {
  simulate::Model probe = m;
  probe.set_hinge_angles(0.3);
  simulate::Triplets t;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(probe.num_dofs());
  auto t0 = Clock::now();
  probe.elastic_energy(&g, &t);
  r.one_assembly = studies::seconds_since(t0);
  simulate::Triplets mt;
  probe.mass_metric(mt);
  Eigen::SparseMatrix<double> H(probe.num_dofs(), probe.num_dofs()), M = H;
  H.setFromTriplets(t.begin(), t.end());
  M.setFromTriplets(mt.begin(), mt.end());
  const Eigen::SparseMatrix<double> K = H + 1e-3 * M;  // shifted to be positive definite
  // CHOLMOD choosing simplicial or supernodal by its own rule, LLᵀ, the symbolic analysis done
  // once; the second numeric factorisation is timed (the first one allocates the factor).
  Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower> chol;
  chol.setMode(Eigen::CholmodAuto);
  chol.cholmod().final_asis = 0;
  chol.cholmod().final_ll = 1;
  chol.cholmod().print = 0;
  chol.analyzePattern(K);
  chol.factorize(K);
  t0 = Clock::now();
  chol.factorize(K);
  r.one_factorization = studies::seconds_since(t0);
}

Detail deploy_once(const core::Design& d, const std::string& name, bool fast) {
  Detail r;
  r.name = name + (fast ? " --fast" : "");
  r.umbrellas = static_cast<int>(d.umbrellas.size());
  simulate::Model m(d);
  r.dofs = m.num_dofs();
  simulate::DeploymentOptions opt;
  if (fast) simulate::use_fast_continuation(opt);
  const auto t0 = Clock::now();
  const simulate::DeploymentReport rep = simulate::deploy(m, opt);
  r.wall = studies::seconds_since(t0);
  for (std::size_t k = 0; k < rep.rounds.size(); ++k) {
    const bool round = k < opt.weights.size();
    (round ? r.round_iterations : r.check_iterations) += rep.rounds[k].iterations;
    (round ? r.round_s : r.check_s) += rep.rounds[k].time_total_s;
  }
  r.iterations = rep.newton_iterations;
  r.assembly = rep.assembly_s;
  r.factorization = rep.factorization_s;
  r.converged = rep.converged;
  r.deviation = rep.deviation.max_rel;
  r.joints = simulate::joint_positions_mm(m);
  return r;
}

struct Options {
  std::string reference, baseline;
  int runs = 3;
  std::vector<int> threads{1, 2};
  std::vector<std::string> inputs;
};

struct SideBySide {
  std::string name;
  int threads = 1;
  std::vector<double> ours, ref, base;
  int ours_its = 0, ref_its = 0, base_its = 0;
  std::string ref_error, base_error;
  bool converged = true;
};

std::string ratio_cell(const std::vector<double>& num, const std::vector<double>& den) {
  if (num.empty() || den.empty()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", studies::median(num) / studies::median(den));
  return b;
}
std::string time_cell(const std::vector<double>& v) {
  if (v.empty()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", studies::median(v));
  return b;
}

int run_all(const Options& o) {
  std::vector<SideBySide> table;
  std::vector<Detail> details;
  const std::string scratch = (std::filesystem::temp_directory_path() / "umbrella-bench-deploy").string();
  std::filesystem::create_directories(scratch);
  for (const auto& in : o.inputs) {
    const core::Design d = load(in);
    const std::string name = stem(in);
    std::string ours_json = in;
    if (!o.baseline.empty() && is_reference_format(in)) {
      ours_json = scratch + "/" + name + ".design.json";
      core::write_design(d, ours_json);
    }
    for (int T : o.threads) {
      SideBySide row;
      row.name = name;
      row.threads = T;
      for (int k = 0; k < o.runs; ++k) {
        std::fprintf(stderr, "%s, %d thread(s), run %d/%d ...\n", name.c_str(), T, k + 1, o.runs);
        studies::set_threads(T);
        const Detail ours = deploy_once(d, name, false);
        row.ours.push_back(ours.wall);
        row.ours_its = ours.iterations;
        row.converged = row.converged && ours.converged;
        if (T == o.threads.front() && k == 0) details.push_back(ours);
        if (!o.reference.empty() && is_reference_format(in) && row.ref_error.empty()) {
          const studies::ExternalRun r = studies::run_reference_binary(o.reference, in, T);
          if (r.ok) {
            row.ref.push_back(r.solve_s);
            row.ref_its = r.newton_iterations;
          } else {
            row.ref_error = r.error;
            std::fprintf(stderr, "  %s\n", r.error.c_str());
          }
        }
        if (!o.baseline.empty() && row.base_error.empty()) {
          const studies::ExternalRun r = studies::run_baseline_binary(o.baseline, ours_json, T, scratch);
          if (r.ok) {
            row.base.push_back(r.solve_s);
            row.base_its = r.newton_iterations;
          } else {
            row.base_error = r.error;
            std::fprintf(stderr, "  %s\n", r.error.c_str());
          }
        }
      }
      table.push_back(row);
    }
    // Our faster continuation, once, one thread, against the defaults' joints.
    studies::set_threads(o.threads.front());
    Detail fast = deploy_once(d, name, true);
    const double diagonal = simulate::TargetSurface(d.target).bbox_diagonal();
    double diff = 0;
    for (std::size_t j = 0; j < fast.joints.size(); ++j)
      diff = std::max(diff, (fast.joints[j] - details.back().joints[j]).norm());
    fast.joint_diff_rel = diff / diagonal;
    details.push_back(std::move(fast));
    probe_costs(simulate::Model(d), details[details.size() - 2]);
  }

  std::printf(
      "Side by side (median of %d alternating runs; solve time, construction excluded, release included)\n",
      o.runs);
  std::printf("%-26s %3s %9s %6s %9s %6s %8s %9s %6s %8s\n", "design", "thr", "ours_s", "its", "authors_s",
              "its", "ours/aut", "base_s", "its", "ours/bas");
  for (const auto& r : table)
    std::printf("%-26s %3d %9s %6d %9s %6s %8s %9s %6s %8s%s\n", r.name.c_str(), r.threads,
                time_cell(r.ours).c_str(), r.ours_its, time_cell(r.ref).c_str(),
                r.ref.empty() ? "-" : std::to_string(r.ref_its).c_str(), ratio_cell(r.ours, r.ref).c_str(),
                time_cell(r.base).c_str(), r.base.empty() ? "-" : std::to_string(r.base_its).c_str(),
                ratio_cell(r.ours, r.base).c_str(), r.converged ? "" : "  (NOT CONVERGED)");
  for (const auto& r : table) {
    if (!r.ref_error.empty())
      std::printf("# %s, %d thread(s): no authors' figure: %s\n", r.name.c_str(), r.threads,
                  r.ref_error.c_str());
    if (!r.base_error.empty())
      std::printf("# %s, %d thread(s): no baseline figure: %s\n", r.name.c_str(), r.threads,
                  r.base_error.c_str());
  }
  std::printf("\nDetail (%d thread(s), first run)\n", o.threads.front());
  std::printf("%-34s %5s %7s %6s %8s %7s %8s %7s %8s %6s %6s %9s %9s %9s %8s %9s\n", "design", "umbr", "dofs",
              "iters", "wall_s", "rnd_its", "rnd_s", "rel_its", "rel_s", "asm%", "fac%", "s/iter", "1asm_s",
              "1fac_s", "dev_%", "joint_d");
  for (const auto& r : details) {
    char diff[32] = "-";
    if (r.joint_diff_rel >= 0) std::snprintf(diff, sizeof diff, "%9.1e", r.joint_diff_rel);
    char one_asm[32] = "-", one_fac[32] = "-";
    if (r.one_assembly > 0) std::snprintf(one_asm, sizeof one_asm, "%9.4f", r.one_assembly);
    if (r.one_factorization > 0) std::snprintf(one_fac, sizeof one_fac, "%9.4f", r.one_factorization);
    std::printf("%-34s %5d %7d %6d %8.2f %7d %8.2f %7d %8.2f %6.1f %6.1f %9.4f %9s %9s %8.3f %9s%s\n",
                r.name.c_str(), r.umbrellas, r.dofs, r.iterations, r.wall, r.round_iterations, r.round_s,
                r.check_iterations, r.check_s, 100 * r.assembly / r.wall, 100 * r.factorization / r.wall,
                r.wall / std::max(1, r.iterations), one_asm, one_fac, 100 * r.deviation, diff,
                r.converged ? "" : "  (NOT CONVERGED)");
  }
  std::printf(
      "# ours/aut, ours/bas: ratio of the median solve times measured in this run (< 1: ours is faster).\n"
      "# rnd_*: the weight-continuation rounds; rel_*: the release (final check, attraction off,\n"
      "#   pinned; the authors' ablation pipeline releases at attraction 1e-9 without a pin instead).\n"
      "# --fast: use_fast_continuation; joint_d = largest joint distance to the defaults' run / diagonal.\n");
  return 0;
}

std::vector<int> parse_threads(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::max(1, std::stoi(item)));
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::printf(
            "usage: bench_deploy [--reference-binary PATH] [--baseline-binary PATH] [--runs N] [--threads "
            "1,2]\n"
            "                    [design.json | reference.json.gz ...]  (default: bundled dome, saddle)\n");
        return 0;
      } else if (a == "--reference-binary") {
        o.reference = value();
      } else if (a == "--baseline-binary") {
        o.baseline = value();
      } else if (a == "--runs") {
        o.runs = std::max(1, std::stoi(value()));
      } else if (a == "--threads") {
        o.threads = parse_threads(value());
        if (o.threads.empty()) throw std::runtime_error("--threads needs a list such as 1,2");
      } else if (!a.empty() && a[0] == '-') {
        throw std::runtime_error("unknown option " + a);
      } else {
        o.inputs.push_back(a);
      }
    }
    if (o.inputs.empty())
      o.inputs = {UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz", UMBRELLA_DATA_DIR "/saddle_5t.json.gz"};
    return run_all(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_deploy: %s\n", e.what());
    return 1;
  }
}
