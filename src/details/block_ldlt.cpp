// SPDX-License-Identifier: GPL-3.0-or-later
#include "details/block_ldlt.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <queue>
#include <utility>

namespace rotomill::details_internal {

namespace {

// The blocks on and above the diagonal of a matrix of 3x3 blocks, by block column: for column K,
// the blocks (I, K), I < K, then the diagonal block.
struct BlockColumns {
  std::vector<int> start;  // size n + 1
  std::vector<int> row;    // block row of each block above the diagonal
  std::vector<Eigen::Matrix3d> block;
  std::vector<Eigen::Matrix3d> diagonal;
};

BlockColumns block_columns(const Eigen::SparseMatrix<double>& a) {
  const int n = static_cast<int>(a.cols()) / 3;
  BlockColumns out;
  out.start.assign(n + 1, 0);
  out.diagonal.assign(n, Eigen::Matrix3d::Zero());
  std::vector<int> slot(n, -1);  // block row -> its place in column K's blocks, while K is read
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  const double* value = a.valuePtr();
  for (int k = 0; k < n; ++k) {
    const int first = static_cast<int>(out.row.size());
    for (int c = 0; c < 3; ++c)
      for (int p = outer[3 * k + c]; p < outer[3 * k + c + 1]; ++p) {
        const int i = inner[p], bi = i / 3;
        if (bi > k) break;  // rows are sorted
        if (bi == k) {
          out.diagonal[k](i % 3, c) = value[p];
          continue;
        }
        if (slot[bi] < first) {  // not yet met in this column
          slot[bi] = static_cast<int>(out.row.size());
          out.row.push_back(bi);
          out.block.push_back(Eigen::Matrix3d::Zero());
        }
        out.block[slot[bi]](i % 3, c) = value[p];
      }
    out.start[k + 1] = static_cast<int>(out.row.size());
  }
  return out;
}

// The elimination tree, the number of blocks of each column of L, and the work of each row: the
// block products its triangular solve does (the blocks already in the columns it reads).
struct Symbolic {
  std::vector<int> parent;
  std::vector<int> column_count;
  std::vector<double> row_work;
};

Symbolic analyse(const BlockColumns& a) {
  const int n = static_cast<int>(a.diagonal.size());
  Symbolic s;
  s.parent.assign(n, -1);
  s.column_count.assign(n, 0);
  s.row_work.assign(n, 1.0);
  std::vector<int> flag(n, -1);
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    for (int p = a.start[k]; p < a.start[k + 1]; ++p) {
      // Row k's pattern: every node on the tree path from a block (i, k), i < k, up to k.
      for (int i = a.row[p]; flag[i] != k; i = s.parent[i]) {
        if (s.parent[i] < 0) s.parent[i] = k;
        s.row_work[k] += 1.0 + s.column_count[i];
        ++s.column_count[i];
        flag[i] = k;
      }
    }
  }
  return s;
}

// Splits the tree into the subtrees to factor side by side and the rows above them, factored
// after them in order. Starting from the roots, the heaviest subtree is opened up (its root moves
// to the rows above, its children become subtrees) while that can still shorten the estimated
// time, the work above plus a lower bound on the subtrees spread over the cores; the best split
// seen is kept. Returns each tree node's subtree, -1 for the rows above; `count` receives the
// number of subtrees.
std::vector<int> split_tree(const Symbolic& s, int threads, int& count) {
  const int n = static_cast<int>(s.parent.size());
  std::vector<double> subtree_work(s.row_work);
  for (int v = 0; v < n; ++v)  // a parent comes after its children
    if (s.parent[v] >= 0) subtree_work[s.parent[v]] += subtree_work[v];
  std::vector<int> child_start(n + 1, 0), children(n);
  for (int v = 0; v < n; ++v)
    if (s.parent[v] >= 0) ++child_start[s.parent[v] + 1];
  for (int v = 0; v < n; ++v) child_start[v + 1] += child_start[v];
  {
    std::vector<int> fill(child_start.begin(), child_start.end() - 1);
    for (int v = 0; v < n; ++v)
      if (s.parent[v] >= 0) children[fill[s.parent[v]]++] = v;
  }

  // Subtrees by work, heaviest first; equal works by node, so the split is deterministic.
  auto lighter = [&](int u, int v) {
    return subtree_work[u] != subtree_work[v] ? subtree_work[u] < subtree_work[v] : u > v;
  };
  std::priority_queue<int, std::vector<int>, decltype(lighter)> open(lighter);
  double below = 0.0;  // work of the open subtrees
  for (int v = 0; v < n; ++v)
    if (s.parent[v] < 0) {
      open.push(v);
      below += subtree_work[v];
    }
  const double total = below;

  // The estimated time: the rows above, then the subtrees packed on the cores, which take at
  // least the heaviest one and at least an equal share each.
  std::vector<int> opened;  // in the order opened
  double above = 0.0;
  auto estimate = [&]() { return above + std::max(subtree_work[open.top()], below / threads); };
  double best = estimate();
  std::size_t best_opened = 0;
  // Opening pays while the heaviest subtree outweighs a share; it stops for small ones.
  while (!open.empty() && subtree_work[open.top()] * threads > below && subtree_work[open.top()] > 0.01 * total) {
    const int heaviest = open.top();
    open.pop();
    opened.push_back(heaviest);
    above += s.row_work[heaviest];
    below -= subtree_work[heaviest];
    for (int c = child_start[heaviest]; c < child_start[heaviest + 1]; ++c) {
      open.push(children[c]);
      below += subtree_work[children[c]];
    }
    if (open.empty()) break;
    const double t = estimate();
    if (t < best) {
      best = t;
      best_opened = opened.size();
    }
  }

  // Replay the best split: the first best_opened opened nodes are the rows above.
  std::vector<int> subtree_of(n, -2);
  for (std::size_t i = 0; i < best_opened; ++i) subtree_of[opened[i]] = -1;
  count = 0;
  for (int v = n - 1; v >= 0; --v) {  // parents first
    if (subtree_of[v] == -1) continue;
    const int p = s.parent[v];
    subtree_of[v] = (p < 0 || subtree_of[p] == -1) ? count++ : subtree_of[p];
  }
  return subtree_of;
}

}  // namespace

bool BlockLdlt::factorize(const Eigen::SparseMatrix<double>& a) {
  assert(a.rows() == a.cols() && a.cols() % 3 == 0 && a.isCompressed());
  const int n = static_cast<int>(a.cols()) / 3;
  parallel_subtrees_ = 0;
  const BlockColumns input = block_columns(a);
  const Symbolic s = analyse(input);
  column_start_.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) column_start_[j + 1] = column_start_[j] + s.column_count[j];
  // Every stored block and pivot is written before it is read: sized, not filled, so that the
  // pages are first touched by the rows that write them, on all cores.
  row_of_.resize(column_start_[n]);
  blocks_.resize(column_start_[n]);
  pivots_.resize(n);

  // Work space shared by all rows: a row touches only its own subtree's blocks.
  std::vector<Eigen::Matrix3d> y(n, Eigen::Matrix3d::Zero());
  std::vector<int> flag(n, -1), filled(n, 0);
  // Block row k of L and D(k); `stack` has room for k's pattern. False for a pivot block that is
  // not positive definite.
  auto factor_row = [&](int k, std::vector<int>& stack) {
    int top = static_cast<int>(stack.size());
    flag[k] = k;
    for (int p = input.start[k]; p < input.start[k + 1]; ++p) {
      int i = input.row[p];
      y[i] += input.block[p];  // A(i, k)
      int len = 0;
      int* path = stack.data();  // the path is built below the pattern, then moved on top of it
      for (; flag[i] != k; i = s.parent[i]) {
        path[len++] = i;
        flag[i] = k;
      }
      while (len > 0) stack[--top] = path[--len];
    }
    // With y(j) = D(j) L(k, j)^T once all of j's descendants are subtracted:
    // L(k, j) = y(j)^T D(j)^-1 and D(k) = A(k, k) - sum_j L(k, j) y(j).
    Eigen::Matrix3d d = input.diagonal[k];
    for (int t = top; t < static_cast<int>(stack.size()); ++t) {
      const int j = stack[t];
      const Eigen::Matrix3d yj = y[j];
      y[j].setZero();
      const int begin = column_start_[j], end = begin + filled[j];
      for (int p = begin; p < end; ++p) y[row_of_[p]].noalias() -= blocks_[p] * yj;
      // D(j)^-1 = C^-T C^-1 with D(j) = C C^T, so L(k, j) = (C^-1 y(j))^T C^-1.
      const Eigen::Matrix3d z = pivots_[j] * yj;
      const Eigen::Matrix3d l = z.transpose() * pivots_[j];
      d.noalias() -= l * yj;
      row_of_[end] = k;
      blocks_[end] = l;
      ++filled[j];
    }
    const Eigen::Matrix3d symmetric = 0.5 * (d + d.transpose());
    const Eigen::LLT<Eigen::Matrix3d> cholesky(symmetric);
    if (cholesky.info() != Eigen::Success || !symmetric.allFinite()) return false;
    pivots_[k] = cholesky.matrixL().solve(Eigen::Matrix3d::Identity());
    return pivots_[k].allFinite();
  };

  const int threads = n > 0 ? tbb::this_task_arena::max_concurrency() : 1;
  int subtrees = 0;
  std::vector<int> subtree_of = threads > 1 ? split_tree(s, threads, subtrees) : std::vector<int>(n, 0);
  if (threads <= 1) subtrees = n > 0 ? 1 : 0;
  std::vector<std::vector<int>> rows(subtrees);
  std::vector<int> above;
  for (int v = 0; v < n; ++v) (subtree_of[v] < 0 ? above : rows[subtree_of[v]]).push_back(v);

  bool ok = true;
  if (subtrees > 1) {
    std::vector<char> good(subtrees, 1);
    std::vector<int> order(subtrees);
    for (int t = 0; t < subtrees; ++t) order[t] = t;
    std::stable_sort(order.begin(), order.end(), [&](int u, int v) { return rows[u].size() > rows[v].size(); });
    tbb::parallel_for(0, subtrees, 1, [&](int i) {
      const std::vector<int>& mine = rows[order[i]];
      std::vector<int> stack(mine.size());  // a row's pattern lies in its subtree
      for (int k : mine)
        if (!factor_row(k, stack)) {
          good[order[i]] = 0;
          return;
        }
    });
    ok = std::all_of(good.begin(), good.end(), [](char g) { return g != 0; });
  } else if (subtrees == 1) {
    above.insert(above.begin(), rows[0].begin(), rows[0].end());
    std::sort(above.begin(), above.end());
  }
  if (ok) {
    std::vector<int> stack(n);
    for (int k : above)
      if (!factor_row(k, stack)) {
        ok = false;
        break;
      }
  }
  parallel_subtrees_ = subtrees > 1 ? subtrees : 0;
  if (!ok) {
    column_start_.clear();
    row_of_.clear();
    blocks_.clear();
    pivots_.clear();
  }
  return ok;
}

Eigen::VectorXd BlockLdlt::solve(const Eigen::VectorXd& b) const {
  const int n = static_cast<int>(pivots_.size());
  assert(b.size() == 3 * n);
  Eigen::VectorXd x = b;
  auto part = [&x](int j) { return x.segment<3>(3 * j); };
  for (int j = 0; j < n; ++j)  // L z = b
    for (int p = column_start_[j]; p < column_start_[j + 1]; ++p) part(row_of_[p]) -= blocks_[p] * x.segment<3>(3 * j);
  for (int j = 0; j < n; ++j) part(j) = pivots_[j].transpose() * (pivots_[j] * x.segment<3>(3 * j));
  for (int j = n - 1; j >= 0; --j)  // L^T x = D^-1 z
    for (int p = column_start_[j]; p < column_start_[j + 1]; ++p)
      part(j) -= blocks_[p].transpose() * x.segment<3>(3 * row_of_[p]);
  return x;
}

}  // namespace rotomill::details_internal
