// SPDX-License-Identifier: GPL-3.0-or-later
// Sparse LDL^T factorisation for detail recovery's systems, with the independent subtrees of the
// elimination tree factored on all cores. Private to the details module.
//
// Each row k of L is the solution of a sparse triangular system whose pattern is the set of k's
// descendants in the elimination tree (up-looking LDL^T, Davis, "Direct Methods for Sparse Linear
// Systems", 2006, ch. 4). Rows of disjoint subtrees read and write disjoint entries, so they are
// computed side by side; the rows above them (the separators at the top of the tree) follow in
// order. Every entry is computed by the same operations in the same order as by one thread: the
// factor does not depend on the thread count.
#pragma once

#include <Eigen/SparseCore>

#include <vector>

namespace rotomill::details_internal {

class SparseLdlt {
 public:
  // Factors `a` in the order given. `a` holds the whole symmetric matrix, column-major and
  // compressed; only the entries on and above the diagonal are read. Returns false, and keeps
  // no factor, when a pivot is zero or not finite (`a` is not positive definite enough).
  bool factorize(const Eigen::SparseMatrix<double>& a);

  // x with A x = b, for the last factor that succeeded.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

  int size() const { return static_cast<int>(diagonal_.size()); }
  long long factor_nonzeros() const { return static_cast<long long>(values_.size()); }
  // Subtrees factored side by side by the last factorize (0: the whole factor in one sequence).
  int parallel_subtrees() const { return parallel_subtrees_; }

 private:
  std::vector<int> column_start_;  // size n + 1: column j of L (below the unit diagonal) starts here
  std::vector<int> row_index_;     // row of each stored entry of L
  std::vector<double> values_;     // value of each stored entry of L
  std::vector<double> diagonal_;   // D
  int parallel_subtrees_ = 0;
};

}  // namespace rotomill::details_internal
