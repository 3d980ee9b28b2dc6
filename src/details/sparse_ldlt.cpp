// SPDX-License-Identifier: GPL-3.0-or-later
#include "details/sparse_ldlt.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <queue>
#include <utility>

namespace rotomill::details_internal {

namespace {

// The elimination tree, the number of entries of each column of L, and the work of each row: the
// multiply-adds its triangular solve does (the entries already in the columns it reads).
struct Symbolic {
  std::vector<int> parent;
  std::vector<int> column_count;
  std::vector<double> row_work;
};

Symbolic analyse(const Eigen::SparseMatrix<double>& a) {
  const int n = static_cast<int>(a.cols());
  Symbolic s;
  s.parent.assign(n, -1);
  s.column_count.assign(n, 0);
  s.row_work.assign(n, 1.0);
  std::vector<int> flag(n, -1);
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    for (int p = outer[k]; p < outer[k + 1]; ++p) {
      // Row k's pattern: every node on the tree path from an entry A(i, k), i < k, up to k.
      for (int i = inner[p]; i < k && flag[i] != k; i = s.parent[i]) {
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
// to the rows above, its children become subtrees) as long as that shortens the estimated time:
// the work above plus a lower bound on the subtrees spread over the cores. Returns each tree node's subtree, -1 for the rows
// above; `count` receives the number of subtrees.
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

bool SparseLdlt::factorize(const Eigen::SparseMatrix<double>& a) {
  assert(a.rows() == a.cols() && a.isCompressed());
  const int n = static_cast<int>(a.cols());
  parallel_subtrees_ = 0;
  const Symbolic s = analyse(a);
  column_start_.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) column_start_[j + 1] = column_start_[j] + s.column_count[j];
  row_index_.assign(column_start_[n], 0);
  values_.assign(column_start_[n], 0.0);
  diagonal_.assign(n, 0.0);

  // Work space shared by all rows: a row touches only its own subtree's entries.
  std::vector<double> y(n, 0.0);
  std::vector<int> flag(n, -1), filled(n, 0);
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  const double* value = a.valuePtr();
  // Row k of L and D(k); `stack` has room for k's pattern. False for a bad pivot.
  auto factor_row = [&](int k, std::vector<int>& stack) {
    int top = static_cast<int>(stack.size());
    flag[k] = k;
    for (int p = outer[k]; p < outer[k + 1]; ++p) {
      int i = inner[p];
      if (i > k) continue;
      y[i] += value[p];
      int len = 0;
      int* path = stack.data();  // the path is built below the pattern, then moved on top of it
      for (; i < k && flag[i] != k; i = s.parent[i]) {
        path[len++] = i;
        flag[i] = k;
      }
      while (len > 0) stack[--top] = path[--len];
    }
    double d = y[k];
    y[k] = 0.0;
    for (int t = top; t < static_cast<int>(stack.size()); ++t) {
      const int j = stack[t];
      const double yj = y[j];
      y[j] = 0.0;
      const int begin = column_start_[j], end = begin + filled[j];
      for (int p = begin; p < end; ++p) y[row_index_[p]] -= values_[p] * yj;
      const double l = yj / diagonal_[j];
      d -= l * yj;
      row_index_[end] = k;
      values_[end] = l;
      ++filled[j];
    }
    diagonal_[k] = d;
    return d != 0.0 && std::isfinite(d);
  };

  const int threads = n > 0 ? tbb::this_task_arena::max_concurrency() : 1;
  int subtrees = 0;
  std::vector<int> subtree_of = threads > 1 ? split_tree(s, threads, subtrees) : std::vector<int>(n, 0);
  if (threads <= 1) subtrees = 1;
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
    row_index_.clear();
    values_.clear();
    diagonal_.clear();
  }
  return ok;
}

Eigen::VectorXd SparseLdlt::solve(const Eigen::VectorXd& b) const {
  const int n = size();
  assert(b.size() == n);
  Eigen::VectorXd x = b;
  for (int j = 0; j < n; ++j)  // L z = b
    for (int p = column_start_[j]; p < column_start_[j + 1]; ++p) x[row_index_[p]] -= values_[p] * x[j];
  for (int j = 0; j < n; ++j) x[j] /= diagonal_[j];
  for (int j = n - 1; j >= 0; --j)  // L^T x = D^-1 z
    for (int p = column_start_[j]; p < column_start_[j + 1]; ++p) x[j] -= values_[p] * x[row_index_[p]];
  return x;
}

}  // namespace rotomill::details_internal
