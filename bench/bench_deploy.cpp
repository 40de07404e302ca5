// Deployment benchmark (issue 3 "Speed"): for each design, wall time, Newton iterations, DoFs,
// the share of time in assembly vs factorisation, and the time per Newton iteration next to one
// Hessian assembly and one numeric factorisation measured in the same process (the floor a
// Newton iteration cannot go below). Each design runs with the authors' settings (the defaults)
// and then with our faster continuation (use_fast_continuation); the second row gives the
// largest joint distance between the two results. Ratios are against the first run (baseline).
// Usage: bench_deploy [design.json|reference.json.gz ...] (default: the bundled dome and saddle).
#include <Eigen/CholmodSupport>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "umbrella/core/design_json.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/studies/study.hpp"

using namespace umbrella;
using studies::Clock;

namespace {
core::Design load(const std::string& path) {
  if (path.find(".json.gz") != std::string::npos || path.find("_5t") != std::string::npos)
    return design::import_reference_file(path);
  return core::read_design(path);
}

struct Row {
  std::string name;
  int umbrellas = 0, dofs = 0, iterations = 0;
  int round_iterations = 0, check_iterations = 0;  ///< weight rounds / final check (no attraction)
  double round_s = 0, check_s = 0;
  double wall = 0, assembly = 0, factorization = 0, one_assembly = 0, one_factorization = 0, deviation = 0;
  double joint_diff_rel = -1;  ///< fast rows: largest joint distance to the authors' run / diagonal
  bool converged = false;
  std::vector<simulate::Vec3> joints;
};

Row run(const std::string& path, bool fast) {
  Row r;
  r.name = path.substr(path.find_last_of('/') + 1) + (fast ? " fast" : "");
  const core::Design d = load(path);
  r.umbrellas = static_cast<int>(d.umbrellas.size());
  simulate::Model m(d);
  r.dofs = m.num_dofs();
  {
    // One assembly and one factorisation at a deformed state.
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
    // As the Newton solver factorises: CHOLMOD choosing simplicial or supernodal by its own rule,
    // LLᵀ, the symbolic analysis done once; the second numeric factorisation is timed (the first
    // one pays for allocating the factor).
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
  const auto t0 = Clock::now();
  simulate::DeploymentOptions opt;
  if (fast) simulate::use_fast_continuation(opt);
  const simulate::DeploymentReport rep = simulate::deploy(m, opt);
  r.wall = studies::seconds_since(t0);
  // The authors' figures count the weight-continuation rounds only; their validation without
  // attraction (our final check) is a separate solve, so both are reported apart.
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

int run_all(const std::vector<std::string>& inputs) {
  std::vector<Row> rows;
  for (const auto& in : inputs) {
    std::fprintf(stderr, "deploying %s ...\n", in.c_str());
    rows.push_back(run(in, false));
    Row fast = run(in, true);
    const Row& authors = rows.back();
    const core::Design d = load(in);
    const double diagonal = simulate::TargetSurface(d.target).bbox_diagonal();
    double diff = 0;
    for (std::size_t j = 0; j < fast.joints.size(); ++j)
      diff = std::max(diff, (fast.joints[j] - authors.joints[j]).norm());
    fast.joint_diff_rel = diff / diagonal;
    rows.push_back(std::move(fast));
  }
  std::printf("%-28s %5s %7s %6s %8s %7s %8s %7s %8s %6s %6s %9s %9s %9s %8s %6s %9s\n", "design", "umbr",
              "dofs", "iters", "wall_s", "rnd_its", "rnd_s", "chk_its", "chk_s", "asm%", "fac%", "s/iter",
              "1asm_s", "1fac_s", "dev_%", "ratio", "joint_d");
  for (const auto& r : rows) {
    char diff[32] = "-";
    if (r.joint_diff_rel >= 0) std::snprintf(diff, sizeof diff, "%9.1e", r.joint_diff_rel);
    std::printf(
        "%-28s %5d %7d %6d %8.2f %7d %8.2f %7d %8.2f %6.1f %6.1f %9.4f %9.4f %9.4f %8.3f %6.2f %9s%s\n",
        r.name.c_str(), r.umbrellas, r.dofs, r.iterations, r.wall, r.round_iterations, r.round_s,
        r.check_iterations, r.check_s, 100 * r.assembly / r.wall, 100 * r.factorization / r.wall,
        r.wall / std::max(1, r.iterations), r.one_assembly, r.one_factorization, 100 * r.deviation,
        r.wall / rows.front().wall, diff, r.converged ? "" : "  (NOT CONVERGED)");
  }
  std::printf(
      "# ratio: wall time relative to the first design (baseline run in this process).\n"
      "# rnd_*: the weight-continuation rounds (what the authors' figures count); chk_*: the final\n"
      "#   check without attraction, pinned (the authors' separate validation solve).\n"
      "# Authors' code on a 2-core machine (issue 3): dome 4.8-5.1 s, 116-120 iterations, one assembly ~18 "
      "ms,\n"
      "# one factorisation ~11 ms; saddle 2.95 s.\n"
      "# fast: use_fast_continuation (intermediate rounds to |g| < 1e-3, non-monotone line search);\n"
      "#   joint_d = largest joint distance to the authors'-settings run / target diagonal.\n");
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::printf(
          "usage: bench_deploy [design.json | reference.json.gz ...]  (default: bundled dome, saddle)\n");
      return 0;
    }
    inputs.push_back(a);
  }
  if (inputs.empty())
    inputs = {UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz", UMBRELLA_DATA_DIR "/saddle_5t.json.gz"};
  try {
    return run_all(inputs);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_deploy: %s\n", e.what());
    return 1;
  }
}
