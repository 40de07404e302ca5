#pragma once
// The Newton solver's linear algebra (private to simulate/): the Hessian assembled straight into
// the fill-reducing order, and a CHOLMOD LLᵀ that factorises it as it is.
//
// Why: CHOLMOD factorises P A Pᵀ. Given A in our variable order, every numeric factorisation
// first builds the permuted triangle it needs (cholmod_ptranspose: an allocation and a pass over
// every entry, 6 % of a dome deployment's time). Here the permutation P is computed once per
// sparsity pattern (CHOLMOD's own analysis of the unpermuted matrix, so the ordering and the factor
// are the ones CHOLMOD would use) and the triplets are scattered directly into the triangle of
// P A Pᵀ that the chosen factorisation reads without copying: the upper one for the simplicial
// LLᵀ (cholmod_rowfac), the lower one for the supernodal one. The factorisation is then told the
// order is natural. Vectors cross between the two orders at solve().
#include <Eigen/SparseCore>
#include <vector>

#include "umbrella/simulate/model.hpp"

struct cholmod_common_struct;
struct cholmod_factor_struct;
struct cholmod_dense_struct;

namespace umbrella::simulate::detail {

using SpMat = Eigen::SparseMatrix<double>;

/// The storage of a symmetric matrix in the permuted order: one triangle of P A Pᵀ.
struct PermutedPattern {
  std::vector<int> perm;   ///< perm[i]: the variable at permuted position i
  std::vector<int> iperm;  ///< iperm[v]: the permuted position of variable v
  bool upper = true;       ///< which triangle is stored (upper: simplicial, lower: supernodal)
  bool supernodal = false;
  /// Storage index of the entry of variables (a, b) (either order), or −1 outside the pattern.
  std::ptrdiff_t slot(const SpMat& H, int a, int b) const;
};

/// Scatters triplets (variable order, their lower triangle row >= col) into the permuted
/// pattern. The slot of every triplet is found once and reused while the triplet sequence keeps
/// its structure (every term emits a structurally fixed list); a changed sequence finds the slots
/// again, and rebuilds the pattern and its permutation (a new version) only when its entries
/// changed.
class PermutedAssembler {
 public:
  /// `extra`: entries to include in the pattern besides the triplets' (the metric M), lower
  /// triangle in variable order. `full_check`: compare every triplet's position with the
  /// pattern's (the first assembly of a solve); otherwise a spot check.
  SpMat& assemble(const Triplets& t, const SpMat& extra, bool full_check = false);
  int version() const { return version_; }
  const PermutedPattern& pattern() const { return pattern_; }
  const SpMat& matrix() const { return H_; }
  /// Whether the lower triangle of A (variable order) lies inside the pattern.
  bool contains(const SpMat& A) const;
  /// A matrix with the assembled pattern holding A (variable order, lower triangle used).
  SpMat in_pattern(const SpMat& A) const;
  /// The next assemble rebuilds the pattern.
  void invalidate() { rows_.clear(); }

 private:
  bool matches(const Triplets& t, std::size_t stride) const;
  /// New slots for `t`; a new pattern (and true) only when its entries differ from the current.
  bool rebuild(const Triplets& t, const SpMat& extra);
  /// The slot table of `t` in the current pattern; false when an entry lies outside it.
  bool find_slots(const Triplets& t);
  /// Whether the slot table and `extra` together use every entry of the pattern.
  bool covers(const SpMat& extra) const;
  SpMat H_;
  PermutedPattern pattern_;
  std::vector<int> rows_, cols_, lower_, slot_;
  int version_ = 0;
};

/// Rows and columns of the variables flagged in `fixed` (variable order) become identity rows,
/// so that the pattern and the symbolic analysis stay the same every iteration.
void apply_fixed(SpMat& H, const PermutedPattern& p, const std::vector<bool>& fixed);
/// apply_fixed for one pattern and fixed set, remembered: the entries of the fixed rows and
/// columns are found once (a pass over every entry), after which applying them writes only those
/// entries. A Newton solve applies the same fixed set to its Hessian every iteration (and to the
/// metric), where the full pass cost about a tenth of a factorisation.
class FixedEntries {
 public:
  /// Finds the entries again when the pattern version or the fixed set differs from the last
  /// call's; returns whether it did.
  bool update(const SpMat& H, const PermutedPattern& p, int version, const std::vector<bool>& fixed);
  /// The same values as apply_fixed(H, p, fixed) for the pattern and fixed set of update().
  void apply(SpMat& H) const;
  /// Forget the entries (the next update finds them again).
  void clear() { version_ = -1; }

 private:
  int version_ = -1;
  std::vector<bool> fixed_;
  std::vector<int> off_diagonal_, diagonal_;
};

/// y = A x for the stored triangle of a symmetric A, x and y in variable order.
Eigen::VectorXd symmetric_product(const SpMat& A, const PermutedPattern& p, const Eigen::VectorXd& x);
/// A cheap stand-in for ‖A‖₂ (largest absolute row sum of the symmetric matrix).
double max_abs_row_sum(const SpMat& A);

/// CHOLMOD LLᵀ of a matrix stored in a PermutedPattern, in the natural order: it fails exactly
/// when the matrix is not positive definite, which drives the Hessian modification. The
/// symbolic analysis is done once per pattern.
class PermutedCholesky {
 public:
  PermutedCholesky();
  ~PermutedCholesky();
  PermutedCholesky(const PermutedCholesky&) = delete;
  PermutedCholesky& operator=(const PermutedCholesky&) = delete;
  void analyze(const SpMat& A, const PermutedPattern& p);
  /// Numeric factorisation; true when A is positive definite.
  bool factorize(const SpMat& A);
  bool valid() const { return valid_; }
  /// x = A⁻¹ b, b and x in variable order.
  Eigen::VectorXd solve(const Eigen::VectorXd& b);

 private:
  cholmod_common_struct* c_ = nullptr;
  cholmod_factor_struct* L_ = nullptr;
  cholmod_dense_struct *X_ = nullptr, *Y_ = nullptr, *E_ = nullptr;
  const PermutedPattern* pattern_ = nullptr;
  int stype_ = 1;
  bool valid_ = false;
  Eigen::VectorXd bp_;
};

}  // namespace umbrella::simulate::detail
