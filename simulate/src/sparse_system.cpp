#include "sparse_system.hpp"

#include <cholmod.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "umbrella/core/error.hpp"

namespace umbrella::simulate::detail {
namespace {

// A cholmod_sparse view of an Eigen column-major matrix (no copy).
cholmod_sparse view(const SpMat& A, int stype) {
  cholmod_sparse s;
  std::memset(&s, 0, sizeof s);
  s.nrow = static_cast<size_t>(A.rows());
  s.ncol = static_cast<size_t>(A.cols());
  s.nzmax = static_cast<size_t>(A.nonZeros());
  s.p = const_cast<int*>(A.outerIndexPtr());
  s.i = const_cast<int*>(A.innerIndexPtr());
  s.x = const_cast<double*>(A.valuePtr());
  s.stype = stype;
  s.itype = CHOLMOD_INT;
  s.xtype = CHOLMOD_REAL;
  s.dtype = CHOLMOD_DOUBLE;
  s.sorted = 1;
  s.packed = 1;
  return s;
}

cholmod_dense dense_view(Eigen::VectorXd& v) {
  cholmod_dense d;
  std::memset(&d, 0, sizeof d);
  d.nrow = static_cast<size_t>(v.size());
  d.ncol = 1;
  d.nzmax = static_cast<size_t>(v.size());
  d.d = static_cast<size_t>(v.size());
  d.x = v.data();
  d.xtype = CHOLMOD_REAL;
  d.dtype = CHOLMOD_DOUBLE;
  return d;
}

// CHOLMOD's own fill-reducing order of a symmetric matrix (lower triangle, variable order) and
// whether it would factorise it supernodally: the analysis the factorisation would do itself.
void cholmod_order(const SpMat& lower, PermutedPattern& p) {
  cholmod_common c;
  cholmod_start(&c);
  c.print = 0;
  cholmod_sparse A = view(lower, -1);
  cholmod_factor* L = cholmod_analyze(&A, &c);
  UMBRELLA_REQUIRE(L != nullptr, "newton: CHOLMOD's analysis failed (status ", c.status, ")");
  const int n = static_cast<int>(lower.rows());
  const int* P = static_cast<const int*>(L->Perm);
  p.perm.assign(P, P + n);
  p.supernodal = L->is_super != 0;
  cholmod_free_factor(&L, &c);
  cholmod_finish(&c);
  p.iperm.assign(n, -1);
  for (int i = 0; i < n; ++i) p.iperm[p.perm[i]] = i;
  // The triangle the factorisation reads as is (cholmod_factorize with the natural order):
  // cholmod_rowfac reads the upper triangle column by column, the supernodal code the lower one.
  p.upper = !p.supernodal;
}

// Permuted (row, column) of the variables (a, b) in the stored triangle.
std::pair<int, int> stored(const PermutedPattern& p, int a, int b) {
  const int i = p.iperm[a], j = p.iperm[b];
  const int lo = std::min(i, j), hi = std::max(i, j);
  return p.upper ? std::make_pair(lo, hi) : std::make_pair(hi, lo);
}
}  // namespace

std::ptrdiff_t PermutedPattern::slot(const SpMat& H, int a, int b) const {
  const auto [r, c] = stored(*this, a, b);
  const int* inner = H.innerIndexPtr();
  const int* first = inner + H.outerIndexPtr()[c];
  const int* last = inner + H.outerIndexPtr()[c + 1];
  const int* pos = std::lower_bound(first, last, r);
  return pos != last && *pos == r ? pos - inner : -1;
}

SpMat& PermutedAssembler::assemble(const Triplets& t, const SpMat& extra, bool full_check) {
  if (!matches(t, full_check ? 1 : 97) && rebuild(t, extra)) ++version_;
  double* v = H_.valuePtr();
  std::fill(v, v + H_.nonZeros(), 0.0);
  const std::size_t n = lower_.size();
  const int* slot = slot_.data();
  const int* src = lower_.data();
  for (std::size_t k = 0; k < n; ++k) v[slot[k]] += t[src[k]].value();
  return H_;
}

bool PermutedAssembler::matches(const Triplets& t, std::size_t stride) const {
  if (t.size() != rows_.size()) return false;
  for (std::size_t k = 0; k < t.size(); k += stride)  // sizes already agree
    if (t[k].row() != rows_[k] || t[k].col() != cols_[k]) return false;
  return true;
}

bool PermutedAssembler::rebuild(const Triplets& t, const SpMat& extra) {
  const int n = static_cast<int>(extra.rows());
  // Another triplet sequence can have the same entries (the release's: the attraction's triplets
  // at weight 0 are gone, but the rods cover their entries). Then the order, the permuted pattern
  // and with them the symbolic analysis stay (the same order CHOLMOD would choose again: it
  // depends on the entries only); only the slots are found again.
  if (find_slots(t) && covers(extra)) return false;
  // 1. The pattern in variable order (lower triangle) and CHOLMOD's order for it.
  Triplets ones;
  ones.reserve(t.size() / 2 + static_cast<std::size_t>(extra.nonZeros()));
  for (const auto& x : t)
    if (x.row() >= x.col()) ones.emplace_back(x.row(), x.col(), 1.0);
  for (int k = 0; k < extra.outerSize(); ++k)
    for (SpMat::InnerIterator it(extra, k); it; ++it)
      if (it.row() >= it.col())
        ones.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), 1.0);
  SpMat lower(n, n);
  lower.setFromTriplets(ones.begin(), ones.end());
  lower.makeCompressed();
  cholmod_order(lower, pattern_);
  // 2. The same entries in the permuted order, in the stored triangle.
  Triplets permuted;
  permuted.reserve(static_cast<std::size_t>(lower.nonZeros()));
  for (int k = 0; k < lower.outerSize(); ++k)
    for (SpMat::InnerIterator it(lower, k); it; ++it) {
      const auto [r, c] = stored(pattern_, static_cast<int>(it.row()), static_cast<int>(it.col()));
      permuted.emplace_back(r, c, 1.0);
    }
  H_.resize(n, n);
  H_.setFromTriplets(permuted.begin(), permuted.end());
  H_.makeCompressed();
  // 3. The slot of every triplet of the lower triangle.
  find_slots(t);
  return true;
}

bool PermutedAssembler::find_slots(const Triplets& t) {
  rows_.resize(t.size());
  cols_.resize(t.size());
  lower_.clear();
  slot_.clear();
  const bool have_pattern = H_.rows() > 0 && pattern_.iperm.size() == static_cast<std::size_t>(H_.rows());
  bool all = have_pattern;
  for (std::size_t k = 0; k < t.size(); ++k) {
    rows_[k] = t[k].row();
    cols_[k] = t[k].col();
    if (rows_[k] < cols_[k] || !all) continue;
    const std::ptrdiff_t s = pattern_.slot(H_, rows_[k], cols_[k]);
    all = s >= 0;
    lower_.push_back(static_cast<int>(k));
    slot_.push_back(static_cast<int>(s));
  }
  if (!all) rows_.clear();  // not a usable slot table (matches() fails until the next rebuild)
  return all;
}

bool PermutedAssembler::covers(const SpMat& extra) const {
  // Every entry of the pattern is one of a triplet's or of `extra`'s (the slot table lies inside).
  std::vector<char> used(static_cast<std::size_t>(H_.nonZeros()), 0);
  for (int s : slot_) used[static_cast<std::size_t>(s)] = 1;
  for (int k = 0; k < extra.outerSize(); ++k)
    for (SpMat::InnerIterator it(extra, k); it; ++it) {
      if (it.row() < it.col()) continue;
      const std::ptrdiff_t s = pattern_.slot(H_, static_cast<int>(it.row()), static_cast<int>(it.col()));
      if (s < 0) return false;
      used[static_cast<std::size_t>(s)] = 1;
    }
  return std::all_of(used.begin(), used.end(), [](char u) { return u != 0; });
}

bool PermutedAssembler::contains(const SpMat& A) const {
  if (H_.rows() != A.rows() || pattern_.iperm.size() != static_cast<std::size_t>(A.rows())) return false;
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it)
      if (it.row() >= it.col() &&
          pattern_.slot(H_, static_cast<int>(it.row()), static_cast<int>(it.col())) < 0)
        return false;
  return true;
}

SpMat PermutedAssembler::in_pattern(const SpMat& A) const {
  SpMat R = H_;
  std::fill(R.valuePtr(), R.valuePtr() + R.nonZeros(), 0.0);
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) {
      if (it.row() < it.col()) continue;
      const std::ptrdiff_t s = pattern_.slot(H_, static_cast<int>(it.row()), static_cast<int>(it.col()));
      UMBRELLA_REQUIRE(s >= 0, "newton: a metric entry lies outside the Hessian's pattern");
      R.valuePtr()[s] += it.value();
    }
  return R;
}

void apply_fixed(SpMat& H, const PermutedPattern& p, const std::vector<bool>& fixed) {
  for (int k = 0; k < H.outerSize(); ++k) {
    const bool col_fixed = fixed[p.perm[k]];
    for (SpMat::InnerIterator it(H, k); it; ++it)
      if (col_fixed || fixed[p.perm[it.row()]]) it.valueRef() = (it.row() == it.col()) ? 1.0 : 0.0;
  }
}

bool FixedEntries::update(const SpMat& H, const PermutedPattern& p, int version,
                          const std::vector<bool>& fixed) {
  if (version == version_ && fixed == fixed_) return false;
  version_ = version;
  fixed_ = fixed;
  off_diagonal_.clear();
  diagonal_.clear();
  const int* outer = H.outerIndexPtr();
  const int* inner = H.innerIndexPtr();
  for (int k = 0; k < H.outerSize(); ++k) {
    const bool col_fixed = fixed[p.perm[k]];
    for (int s = outer[k]; s < outer[k + 1]; ++s)
      if (col_fixed || fixed[p.perm[inner[s]]]) (inner[s] == k ? diagonal_ : off_diagonal_).push_back(s);
  }
  return true;
}

void FixedEntries::apply(SpMat& H) const {
  double* v = H.valuePtr();
  for (int s : off_diagonal_) v[s] = 0.0;
  for (int s : diagonal_) v[s] = 1.0;
}

Eigen::VectorXd symmetric_product(const SpMat& A, const PermutedPattern& p, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd xp(n), yp;
  for (Eigen::Index i = 0; i < n; ++i) xp[i] = x[p.perm[i]];
  if (p.upper)
    yp = A.selfadjointView<Eigen::Upper>() * xp;
  else
    yp = A.selfadjointView<Eigen::Lower>() * xp;
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) y[p.perm[i]] = yp[i];
  return y;
}

double max_abs_row_sum(const SpMat& A) {
  // Raw arrays (the same sums in the same order as an InnerIterator loop, without its per-entry
  // bookkeeping): this runs on every Newton iteration's Hessian.
  UMBRELLA_REQUIRE(A.isCompressed(), "newton: max_abs_row_sum needs a compressed matrix");
  std::vector<double> rs(static_cast<std::size_t>(A.rows()), 0.0);
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* v = A.valuePtr();
  for (int k = 0; k < A.outerSize(); ++k)
    for (int s = outer[k]; s < outer[k + 1]; ++s) {
      const double a = std::abs(v[s]);
      rs[inner[s]] += a;
      if (inner[s] != k) rs[k] += a;
    }
  return rs.empty() ? 0.0 : *std::max_element(rs.begin(), rs.end());
}

PermutedCholesky::PermutedCholesky() : c_(new cholmod_common) {
  cholmod_start(c_);
  c_->print = 0;       // CHOLMOD would print "not positive definite" for every modified try
  c_->final_asis = 0;  // return LLᵀ, so that an indefinite matrix fails ...
  c_->final_ll = 1;    // ... instead of yielding an LDLᵀ with negative pivots
  // The matrix arrives in CHOLMOD's own fill-reducing (and postordered) order.
  c_->nmethods = 1;
  c_->method[0].ordering = CHOLMOD_NATURAL;
  c_->postorder = 0;
}

PermutedCholesky::~PermutedCholesky() {
  if (L_) cholmod_free_factor(&L_, c_);
  if (X_) cholmod_free_dense(&X_, c_);
  if (Y_) cholmod_free_dense(&Y_, c_);
  if (E_) cholmod_free_dense(&E_, c_);
  cholmod_finish(c_);
  delete c_;
}

void PermutedCholesky::analyze(const SpMat& A, const PermutedPattern& p) {
  if (L_) cholmod_free_factor(&L_, c_);
  pattern_ = &p;
  stype_ = p.upper ? 1 : -1;
  // The same simplicial/supernodal choice CHOLMOD made for the unpermuted matrix (its rule depends
  // only on the factor's structure, which the natural order of P A Pᵀ reproduces).
  c_->supernodal = p.supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  cholmod_sparse s = view(A, stype_);
  L_ = cholmod_analyze(&s, c_);
  UMBRELLA_REQUIRE(L_ != nullptr, "newton: CHOLMOD's analysis failed (status ", c_->status, ")");
  valid_ = false;
}

bool PermutedCholesky::factorize(const SpMat& A) {
  UMBRELLA_REQUIRE(L_ != nullptr, "newton: factorisation before analysis");
  cholmod_sparse s = view(A, stype_);
  cholmod_factorize(&s, L_, c_);
  valid_ = c_->status == CHOLMOD_OK;
  return valid_;
}

Eigen::VectorXd PermutedCholesky::solve(const Eigen::VectorXd& b) {
  UMBRELLA_REQUIRE(valid_, "newton: solve without a valid factorisation");
  const Eigen::Index n = b.size();
  const auto& perm = pattern_->perm;
  bp_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) bp_[i] = b[perm[i]];
  cholmod_dense B = dense_view(bp_);
  cholmod_solve2(CHOLMOD_A, L_, &B, nullptr, &X_, nullptr, &Y_, &E_, c_);
  UMBRELLA_REQUIRE(X_ != nullptr, "newton: CHOLMOD's solve failed (status ", c_->status, ")");
  const double* xp = static_cast<const double*>(X_->x);
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[perm[i]] = xp[i];
  return x;
}

}  // namespace umbrella::simulate::detail
