// The Newton solver's linear algebra (simulate/src/sparse_system.hpp): triplets scattered into the
// triangle of P A Pᵀ that CHOLMOD reads as is, factorised in the natural order. Checked against
// dense Eigen on random sparse symmetric matrices, in both storages (upper for the simplicial
// factorisation, lower for the supernodal one), with fixed variables, repeated assembly through
// the cached slots, and an indefinite matrix that must be refused.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "sparse_system.hpp"

namespace umbrella::simulate::detail {
namespace {

// A sparse symmetric positive definite matrix as the solver sees it: duplicate triplets (as the
// terms emit them), both triangles for some entries, the lower one only for others. `coupling`
// adds a dense block, which makes CHOLMOD choose its supernodal factorisation.
struct Problem {
  int n;
  Triplets t;
  Eigen::MatrixXd dense;
};
Problem random_problem(int n, int band, int dense_block, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Problem p{n, {}, Eigen::MatrixXd::Zero(n, n)};
  auto add = [&](int r, int c, double v) {
    p.dense(r, c) += v;
    if (r != c) p.dense(c, r) += v;
    // Half of the off-diagonal entries arrive as a symmetric pair, half as the lower one only
    // (the rods emit their lower triangle, the actuators both); diagonal entries in two parts.
    if (r == c) {
      p.t.emplace_back(r, r, 0.5 * v);
      p.t.emplace_back(r, r, 0.5 * v);
    } else if ((r + c) % 2 == 0) {
      p.t.emplace_back(std::max(r, c), std::min(r, c), v);
    } else {
      p.t.emplace_back(r, c, v);
      p.t.emplace_back(c, r, v);
    }
  };
  for (int i = 0; i < n; ++i)
    for (int k = 1; k <= band && i + k < n; ++k) add(i + k, i, u(rng));
  for (int i = 0; i < dense_block; ++i)
    for (int j = 0; j < i; ++j) add(n - 1 - i, n - 1 - j, 0.1 * u(rng));
  // Diagonal dominance: positive definite.
  for (int i = 0; i < n; ++i) add(i, i, 2.0 * band + 0.1 * dense_block + 1.0);
  return p;
}

SpMat no_extra(int n) {
  SpMat e(n, n);
  e.makeCompressed();
  return e;
}

void check_solves(const Problem& p, bool expect_supernodal) {
  PermutedAssembler a;
  const SpMat extra = no_extra(p.n);
  SpMat& H = a.assemble(p.t, extra, true);
  EXPECT_EQ(a.pattern().supernodal, expect_supernodal);
  EXPECT_EQ(a.pattern().upper, !expect_supernodal);
  // The permutation is a permutation.
  std::vector<int> seen(p.n, 0);
  for (int v : a.pattern().perm) ++seen[v];
  for (int c : seen) EXPECT_EQ(c, 1);
  PermutedCholesky chol;
  chol.analyze(H, a.pattern());
  ASSERT_TRUE(chol.factorize(H));
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  Eigen::VectorXd b(p.n);
  for (int i = 0; i < p.n; ++i) b[i] = nd(rng);
  const Eigen::VectorXd x = chol.solve(b);
  const Eigen::VectorXd x_ref = p.dense.ldlt().solve(b);
  EXPECT_LT((x - x_ref).norm(), 1e-10 * x_ref.norm());
  // The symmetric product from the stored triangle.
  EXPECT_LT((symmetric_product(H, a.pattern(), b) - p.dense * b).norm(), 1e-12 * (p.dense * b).norm());
  // A second assembly with other values (same structure) reuses the slots.
  Triplets t2 = p.t;
  for (auto& e : t2) e = Eigen::Triplet<double>(e.row(), e.col(), 2 * e.value());
  const int version = a.version();
  SpMat& H2 = a.assemble(t2, extra);
  EXPECT_EQ(a.version(), version);
  ASSERT_TRUE(chol.factorize(H2));
  EXPECT_LT((chol.solve(b) - 0.5 * x_ref).norm(), 1e-10 * x_ref.norm());
}

TEST(SparseSystem, SimplicialSolvesMatchDenseEigen) {
  check_solves(random_problem(400, 6, 0, 1), false);
}

TEST(SparseSystem, SupernodalSolvesMatchDenseEigen) {
  check_solves(random_problem(400, 6, 150, 2), true);
}

// Another triplet sequence with the same entries (the release drops the attraction's triplets,
// whose entries the rods cover) keeps the pattern's version, so the symbolic analysis stays, but
// assembles from its own slots; one with a new entry gets a new pattern.
TEST(SparseSystem, ATripletSequenceWithTheSameEntriesKeepsThePattern) {
  const Problem p = random_problem(300, 5, 0, 8);
  PermutedAssembler a;
  const SpMat extra = no_extra(p.n);
  const SpMat H1 = a.assemble(p.t, extra, true);
  const int version = a.version();
  const std::vector<int> perm = a.pattern().perm;
  // Reversed, with every diagonal entry once more at zero and one covered entry split in two.
  Triplets t2(p.t.rbegin(), p.t.rend());
  for (int i = 0; i < p.n; ++i) t2.emplace_back(i, i, 0.0);
  const auto& first = p.t.front();
  t2.emplace_back(first.row(), first.col(), 0.25 * first.value());
  t2.emplace_back(first.row(), first.col(), -0.25 * first.value());
  const SpMat H2 = a.assemble(t2, extra, true);
  EXPECT_EQ(a.version(), version);
  EXPECT_EQ(a.pattern().perm, perm);
  ASSERT_EQ(H1.nonZeros(), H2.nonZeros());
  for (Eigen::Index k = 0; k < H1.nonZeros(); ++k)
    EXPECT_NEAR(H2.valuePtr()[k], H1.valuePtr()[k], 1e-14 * (1 + std::abs(H1.valuePtr()[k])));
  // A new entry (outside the band) is a new pattern.
  Triplets t3 = p.t;
  t3.emplace_back(p.n - 1, 0, 1e-3);
  a.assemble(t3, extra, true);
  EXPECT_EQ(a.version(), version + 1);
  EXPECT_GT(a.matrix().nonZeros(), H1.nonZeros());
}

TEST(SparseSystem, FixedVariablesBecomeIdentityRows) {
  const Problem p = random_problem(200, 4, 0, 3);
  PermutedAssembler a;
  SpMat& H = a.assemble(p.t, no_extra(p.n), true);
  std::vector<bool> fixed(p.n, false);
  for (int i = 0; i < p.n; i += 7) fixed[i] = true;
  apply_fixed(H, a.pattern(), fixed);
  Eigen::MatrixXd D = p.dense;
  for (int i = 0; i < p.n; ++i)
    if (fixed[i]) {
      D.row(i).setZero();
      D.col(i).setZero();
      D(i, i) = 1;
    }
  PermutedCholesky chol;
  chol.analyze(H, a.pattern());
  ASSERT_TRUE(chol.factorize(H));
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(p.n, -1, 1);
  EXPECT_LT((chol.solve(b) - D.ldlt().solve(b)).norm(), 1e-10 * b.norm());
}

TEST(SparseSystem, RememberedFixedEntriesMatchApplyFixedAndFollowTheFixedSet) {
  const Problem p = random_problem(200, 4, 0, 5);
  PermutedAssembler a;
  const SpMat H0 = a.assemble(p.t, no_extra(p.n), true);
  std::vector<bool> fixed(p.n, false);
  for (int i = 0; i < p.n; i += 5) fixed[i] = true;
  FixedEntries fe;
  EXPECT_TRUE(fe.update(H0, a.pattern(), a.version(), fixed));
  EXPECT_FALSE(fe.update(H0, a.pattern(), a.version(), fixed));  // same set: nothing to find
  auto compare = [&](const std::vector<bool>& f) {
    SpMat expected = H0, got = H0;
    apply_fixed(expected, a.pattern(), f);
    fe.apply(got);
    for (Eigen::Index k = 0; k < H0.nonZeros(); ++k) EXPECT_EQ(got.valuePtr()[k], expected.valuePtr()[k]);
    EXPECT_NE(Eigen::VectorXd(H0.coeffs()), Eigen::VectorXd(got.coeffs()));
  };
  compare(fixed);
  fixed[3] = true;  // a bound becomes active
  EXPECT_TRUE(fe.update(H0, a.pattern(), a.version(), fixed));
  compare(fixed);
  EXPECT_TRUE(fe.update(H0, a.pattern(), a.version() + 1, fixed));  // another pattern
}

TEST(SparseSystem, MaxAbsRowSumCountsBothTrianglesOfTheStoredOne) {
  const Problem p = random_problem(120, 3, 0, 6);
  PermutedAssembler a;
  const SpMat& H = a.assemble(p.t, no_extra(p.n), true);
  const double expected = p.dense.cwiseAbs().rowwise().sum().maxCoeff();
  EXPECT_NEAR(max_abs_row_sum(H), expected, 1e-12 * expected);
}

TEST(SparseSystem, IndefiniteMatrixIsRefusedAndAShiftRepairsIt) {
  Problem p = random_problem(150, 3, 0, 4);
  p.t.emplace_back(70, 70, -1e3);  // one strongly negative pivot
  PermutedAssembler a;
  SpMat& H = a.assemble(p.t, no_extra(p.n), true);
  PermutedCholesky chol;
  chol.analyze(H, a.pattern());
  EXPECT_FALSE(chol.factorize(H));
  EXPECT_FALSE(chol.valid());
  EXPECT_THROW(chol.solve(Eigen::VectorXd::Ones(p.n)), std::exception);
  // The metric's pattern (here the identity) joins the Hessian's: H + τM stays in one pattern.
  SpMat I(p.n, p.n);
  I.setIdentity();
  a.invalidate();
  SpMat& H2 = a.assemble(p.t, I, true);
  const SpMat Ip = a.in_pattern(I);
  SpMat K = H2;
  for (Eigen::Index k = 0; k < K.nonZeros(); ++k) K.valuePtr()[k] += 2e3 * Ip.valuePtr()[k];
  chol.analyze(K, a.pattern());
  EXPECT_TRUE(chol.factorize(K));
}

}  // namespace
}  // namespace umbrella::simulate::detail
