// SPDX-License-Identifier: GPL-3.0-or-later
// Sparse block LDL^T factorisation for detail recovery's systems (three unknowns per vertex), with
// the independent subtrees of the elimination tree factored on all cores. Private to the details
// module.
//
// The matrix is taken as 3x3 blocks, one per pair of coupled vertices: L is block unit lower
// triangular and D block diagonal. Each block row K of L is the solution of a sparse triangular
// system whose pattern is the set of K's descendants in the elimination tree of the vertex graph
// (up-looking LDL^T, Davis, "Direct Methods for Sparse Linear Systems", 2006, ch. 4, here on 3x3
// blocks: a third of the tree to walk and a ninth of the indices of the scalar method, for the
// same arithmetic; D's blocks are kept as the inverses of their Cholesky factors, so that every
// block operation is a fixed-size 3x3 product). Rows of disjoint subtrees read and write disjoint blocks, so they are computed
// side by side; the rows above them (the separators at the top of the tree) follow in order.
// Every block is computed by the same operations in the same order as by one thread: the factor
// does not depend on the thread count.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

namespace rotomill::details_internal {

class BlockLdlt {
 public:
  // Factors `a` in the order given. `a` holds the whole symmetric matrix, column-major and
  // compressed with sorted rows (as setFromTriplets leaves it), its unknowns vertex-major
  // (3 v + c); only the entries on and above the diagonal are read. Returns false, and keeps no factor, when a pivot block is not positive definite
  // (or not finite): `a` is not positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& a);

  // x with A x = b, for the last factor that succeeded.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

  int size() const { return 3 * static_cast<int>(pivots_.size()); }
  // 3x3 blocks of L below the diagonal.
  long long factor_blocks() const { return static_cast<long long>(blocks_.size()); }
  // Subtrees factored side by side by the last factorize (0: the whole factor in one sequence).
  int parallel_subtrees() const { return parallel_subtrees_; }

 private:
  std::vector<int> column_start_;        // size n + 1: block column J of L starts here
  std::vector<int> row_of_;              // block row of each stored block of L
  std::vector<Eigen::Matrix3d> blocks_;  // the blocks of L
  std::vector<Eigen::Matrix3d> pivots_;  // C^-1 for each block of D = C C^T (C lower triangular)
  int parallel_subtrees_ = 0;
};

}  // namespace rotomill::details_internal
