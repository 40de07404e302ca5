// Cost-growth benchmark (issue 9 "Cost growth"): deploys designs of increasing size - the
// authors' dome (37 umbrellas) and designs made in-process by design_from_target on the bundled
// hemisphere target with ever smaller grid cells (~120, ~350 and ~1000 umbrellas) - and prints
// umbrellas, DoFs, Newton iterations, factorisations, wall time, the assembly and factorisation
// shares and the time per iteration. For each design it also assembles one rod Hessian at a
// deformed state and factorises it (shifted to be positive definite) with CHOLMOD as the Newton
// solver uses it, with CHOLMOD supernodal forced and with Eigen's SimplicialLDLT, in the same
// process, and prints the times and the SimplicialLDLT / supernodal ratio.
// With --baseline-binary (another umbrella-fab build) and --reference-binary (the authors'
// simulator; the dome only, the generated designs exist in our format alone) each deployment is
// followed by theirs on the same design, and the ratio of the solve times is printed (issue 17).
// Usage: bench_cost_growth [--max-umbrellas N] [--cells c1,c2,...] [--no-dome] [--probe-only]
//                          [--baseline-binary PATH] [--reference-binary PATH]
//   --max-umbrellas N  skip designs with more than N umbrellas (e.g. 400 skips the ~1000 case)
//   --cells ...        grid cells across the flat domain for the generated designs (9,15,25)
//   --probe-only       only the one-assembly / one-factorisation probes, no deployments
// Benchmarks are not run by ctest.
#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include <filesystem>

#include "umbrella/core/design_json.hpp"
#include "umbrella/design/from_target.hpp"
#include "umbrella/design/reference_import.hpp"
#include "umbrella/io/mesh_io.hpp"
#include "umbrella/simulate/deployment.hpp"
#include "umbrella/studies/side_by_side.hpp"
#include "umbrella/studies/study.hpp"

using namespace umbrella;
using studies::Clock;

namespace {
struct Row {
  std::string name;
  int umbrellas = 0, dofs = 0, iterations = 0, factorizations = 0;
  double wall = 0, cpu = 0, assembly = 0, factorization = 0, deviation = 0;
  double one_assembly = 0, super_factor = 0, chol_factor = 0, ldlt_factor = 0;
  double super_analyze = 0, chol_analyze = 0, ldlt_analyze = 0, fill = 0, flops = 0;
  bool converged = false;
  std::string reason;
  int release_iterations = 0;  ///< the final check (attraction off)
  double other_s = -1;         ///< the baseline's or the authors' solve time on the same design
  int other_iterations = 0;
  std::string other;  ///< "base", "authors", or why there is no figure
};

// One Hessian of the rods at a deformed state, shifted by the metric
// to be positive definite, factorised by the three solvers. Analysis and factorisation are timed
// separately; the best of three numeric factorisations is kept so that a busy core distorts the
// ratio less.
void solver_ratio(const simulate::Model& model, Row& r) {
  // A deformed state: every hinge opened to 0.05 rad. (The factorisation cost depends only on the
  // pattern, which every state shares; the shift below makes the matrix definite.)
  simulate::Model probe = model;
  probe.set_hinge_angles(0.05);
  simulate::Triplets t;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(probe.num_dofs());
  // Best of three, reusing the triplet buffer as the Newton solver does.
  Clock::time_point t0;
  r.one_assembly = 1e300;
  for (int k = 0; k < 3; ++k) {
    t.clear();
    g.setZero();
    t0 = Clock::now();
    probe.elastic_energy(&g, &t);
    r.one_assembly = std::min(r.one_assembly, studies::seconds_since(t0));
  }
  simulate::Triplets mt;
  probe.mass_metric(mt);
  using SpMat = Eigen::SparseMatrix<double>;
  SpMat H(probe.num_dofs(), probe.num_dofs()), M = H;
  H.setFromTriplets(t.begin(), t.end());
  M.setFromTriplets(mt.begin(), mt.end());
  // The α of rigid joints are fixed in every deployment: identity rows, as the Newton solver does.
  std::vector<bool> fixed(probe.num_dofs(), false);
  for (std::size_t j = 0; j < probe.joints().size(); ++j)
    if (!probe.joints()[j].hinge) fixed[probe.joint_angle_dof(static_cast<int>(j))] = true;
  for (SpMat* A : {&H, &M})
    for (int k = 0; k < A->outerSize(); ++k)
      for (SpMat::InnerIterator it(*A, k); it; ++it)
        if (fixed[it.row()] || fixed[it.col()]) it.valueRef() = it.row() == it.col() ? 1.0 : 0.0;
  // Shift by the metric until positive definite (as the Newton solver does), relative to the
  // size of H. Only the lower triangle is handed to the solvers (all three read only that).
  const double scale = H.cwiseAbs().sum() / std::max(M.cwiseAbs().sum(), 1e-300);
  SpMat K;
  {
    Eigen::SimplicialLLT<SpMat, Eigen::Lower> llt;
    llt.analyzePattern(H + M);
    for (double tau = 1e-8; tau < 1e30; tau *= 10) {
      K = SpMat((H + (tau * scale) * M).triangularView<Eigen::Lower>());
      llt.factorize(K);
      if (llt.info() == Eigen::Success) break;
    }
  }
  Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> super;
  Eigen::CholmodDecomposition<SpMat, Eigen::Lower> newton;  // configured as solve_equilibrium does
  newton.setMode(Eigen::CholmodAuto);
  newton.cholmod().final_asis = 0;
  newton.cholmod().final_ll = 1;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower> ldlt;
  super.cholmod().print = newton.cholmod().print = 0;
  t0 = Clock::now();
  super.analyzePattern(K);
  r.super_analyze = studies::seconds_since(t0);
  t0 = Clock::now();
  newton.analyzePattern(K);
  r.chol_analyze = studies::seconds_since(t0);
  t0 = Clock::now();
  ldlt.analyzePattern(K);
  r.ldlt_analyze = studies::seconds_since(t0);
  r.fill = newton.cholmod().lnz;
  r.flops = newton.cholmod().fl;
  r.super_factor = r.chol_factor = r.ldlt_factor = 1e300;
  for (int k = 0; k < 3; ++k) {
    t0 = Clock::now();
    super.factorize(K);
    r.super_factor = std::min(r.super_factor, studies::seconds_since(t0));
    t0 = Clock::now();
    newton.factorize(K);
    r.chol_factor = std::min(r.chol_factor, studies::seconds_since(t0));
    t0 = Clock::now();
    ldlt.factorize(K);
    r.ldlt_factor = std::min(r.ldlt_factor, studies::seconds_since(t0));
  }
  if (super.info() != Eigen::Success || newton.info() != Eigen::Success || ldlt.info() != Eigen::Success)
    std::fprintf(stderr, "  (probe Hessian not positive definite: ratio meaningless)\n");
}

bool g_deploy = true;
std::string g_baseline, g_reference;

// The same design deployed by the other program right after ours.
void run_other(Row& r, const core::Design& d, const std::string& reference_file) {
  const std::string scratch =
      (std::filesystem::temp_directory_path() / "umbrella-bench-cost-growth").string();
  studies::ExternalRun x;
  if (!g_reference.empty() && !reference_file.empty()) {
    x = studies::run_reference_binary(g_reference, reference_file, 1);
    r.other = x.ok ? "authors" : x.error;
  }
  if (!x.ok && !g_baseline.empty()) {
    std::filesystem::create_directories(scratch);
    const std::string path = scratch + "/" + r.name + ".json";
    core::write_design(d, path);
    x = studies::run_baseline_binary(g_baseline, path, 1, scratch);
    r.other = x.ok ? "base" : x.error;
  }
  if (x.ok) {
    r.other_s = x.solve_s;
    r.other_iterations = x.newton_iterations;
  }
}

Row run(const std::string& name, const core::Design& d, const std::string& reference_file = "") {
  Row r;
  r.name = name;
  r.umbrellas = static_cast<int>(d.umbrellas.size());
  simulate::Model m(d);
  r.dofs = m.num_dofs();
  solver_ratio(m, r);
  if (!g_deploy) return r;
  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  const simulate::DeploymentReport rep = simulate::deploy(m, simulate::DeploymentOptions{});
  r.wall = studies::seconds_since(t0);
  r.cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  r.iterations = rep.newton_iterations;
  for (const auto& round : rep.rounds) r.factorizations += round.factorizations;
  r.assembly = rep.assembly_s;
  r.factorization = rep.factorization_s;
  r.converged = rep.converged;
  r.reason = rep.reason;
  r.deviation = rep.deviation.max_rel;
  if (!rep.rounds.empty()) r.release_iterations = rep.rounds.back().iterations;
  run_other(r, d, reference_file);
  return r;
}

void print(std::FILE* f, const std::vector<Row>& rows) {
  std::fprintf(f, "%-15s %5s %7s %5s %5s %8s %8s %5s %5s %7s %7s %7s %7s %7s %6s %6s\n", "design", "umbr",
               "dofs", "iters", "facs", "wall_s", "cpu_s", "asm%", "fac%", "s/iter", "1asm_s", "1fac_s",
               "super_s", "ldlt_s", "ld/sup", "dev_%");
  for (const auto& r : rows) {
    const bool deployed = r.iterations > 0;
    std::fprintf(
        f, "%-15s %5d %7d %5d %5d %8.2f %8.2f %5.1f %5.1f %7.4f %7.4f %7.4f %7.4f %7.4f %6.2f %6.3f%s\n",
        r.name.c_str(), r.umbrellas, r.dofs, r.iterations, r.factorizations, r.wall, r.cpu,
        deployed ? 100 * r.assembly / r.wall : 0.0, deployed ? 100 * r.factorization / r.wall : 0.0,
        r.wall / std::max(1, r.iterations), r.one_assembly, r.chol_factor, r.super_factor, r.ldlt_factor,
        r.ldlt_factor / r.super_factor, 100 * r.deviation,
        deployed && !r.converged ? ("  NOT CONVERGED: " + r.reason).c_str() : "");
  }
  std::fprintf(f, "# release and side by side: %-15s %7s %9s %7s %8s %s\n", "design", "rel_its", "other_s",
               "its", "ours/oth", "other");
  for (const auto& r : rows)
    if (r.iterations > 0)
      std::fprintf(f, "# release and side by side: %-15s %7d %9.2f %7d %8.2f %s\n", r.name.c_str(),
                   r.release_iterations, r.other_s, r.other_iterations,
                   r.other_s > 0 ? r.wall / r.other_s : 0.0, r.other.empty() ? "-" : r.other.c_str());
  std::fprintf(f, "# solver probe: %-15s %9s %7s %9s %9s %9s\n", "design", "nnz(L)", "fl/nnz", "an_chol",
               "an_super", "an_ldlt");
  for (const auto& r : rows)
    std::fprintf(f, "# solver probe: %-15s %9.0f %7.1f %9.4f %9.4f %9.4f\n", r.name.c_str(), r.fill,
                 r.flops / std::max(r.fill, 1.0), r.chol_analyze, r.super_analyze, r.ldlt_analyze);
  static const char* const legend[] = {
      "# wall_s, cpu_s: elapsed and process CPU time (all threads) of the deployment.",
      "# asm%, fac%: shares of wall time in Hessian assembly and in factorisation (incl. the",
      "#   Hessian-modification retries; facs counts all numeric factorisations).",
      "# 1asm_s: one rod gradient + Hessian at a deformed state (best of 3).",
      "# rel_its: Newton iterations of the release (final check); other_s: the baseline's or the",
      "#   authors' solve time on the same design, right after ours, one thread; ours/oth = wall_s / "
      "other_s.",
      "# 1fac_s: one numeric factorisation of that Hessian (shifted) by CHOLMOD as solve_equilibrium",
      "#   uses it (LLt; CHOLMOD's own simplicial/supernodal choice); super_s: CHOLMOD supernodal LLt",
      "#   forced; ldlt_s: Eigen SimplicialLDLT; ld/sup = ldlt_s / super_s (best of 3, same matrix).",
      "# an_*: symbolic analyses (fill-reducing ordering included).",
      "# Authors' code, single thread (issue 9): 37 umbrellas / 15k DoFs 4.8 s (116 it), 121 / 51k",
      "#   33.5 s (229 it), 350 / 150k 274 s (504 it; one factorisation 0.75 s, one assembly 0.13 s)."};
  for (const char* line : legend) std::fprintf(f, "%s\n", line);
  std::fflush(f);
}
}  // namespace

int main(int argc, char** argv) {
  int max_umbrellas = 1 << 30;
  std::vector<int> cells{9, 15, 25};
  bool dome = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--max-umbrellas" && i + 1 < argc) {
      max_umbrellas = std::atoi(argv[++i]);
    } else if (a == "--cells" && i + 1 < argc) {
      cells.clear();
      std::stringstream ss(argv[++i]);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(std::atoi(c.c_str()));
    } else if (a == "--probe-only") {
      g_deploy = false;
    } else if (a == "--no-dome") {
      dome = false;
    } else if (a == "--baseline-binary" && i + 1 < argc) {
      g_baseline = argv[++i];
    } else if (a == "--reference-binary" && i + 1 < argc) {
      g_reference = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: %s [--max-umbrellas N] [--cells c1,c2,...] [--no-dome] [--probe-only]\n"
                   "          [--baseline-binary PATH] [--reference-binary PATH]\n",
                   argv[0]);
      return 2;
    }
  }
  std::vector<Row> rows;
  if (dome && 37 <= max_umbrellas) {
    std::fprintf(stderr, "deploying the dome ...\n");
    rows.push_back(run("dome", design::import_reference_file(UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz"),
                       UMBRELLA_DATA_DIR "/hemisphere_5t.json.gz"));
    print(stderr, rows);
  }
  const core::TriangleMesh target = io::read_triangle_mesh(UMBRELLA_SAMPLES_DIR "/targets/hemisphere.obj");
  for (int c : cells) {
    design::DesignOptions opt;
    opt.name = "hemisphere_c" + std::to_string(c);
    opt.grid.cells_across = c;
    const design::DesignResult res = design::design_from_target(target, opt);
    const int n = static_cast<int>(res.design.umbrellas.size());
    if (n > max_umbrellas) {
      std::fprintf(stderr, "skipping %s (%d umbrellas > --max-umbrellas %d)\n", opt.name.c_str(), n,
                   max_umbrellas);
      continue;
    }
    std::fprintf(stderr, "%s %s (%d umbrellas) ...\n", g_deploy ? "deploying" : "probing", opt.name.c_str(),
                 n);
    rows.push_back(run(opt.name, res.design));
    print(stderr, rows);  // partial table after every design: the large ones take minutes
  }
  print(stdout, rows);
  return 0;
}
