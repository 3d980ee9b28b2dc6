// SPDX-License-Identifier: GPL-3.0-or-later
// Chart ordering of paper 3.5.2: the greedy choice of eq. 8 against the cost of eq. 7.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <cmath>

namespace rotomill {

std::vector<int> conflict_order(const std::vector<std::vector<double>>& conflicts) {
  const int n = static_cast<int>(conflicts.size());
  double total = 0.0;
  for (const auto& row : conflicts) {
    if (static_cast<int>(row.size()) != n) throw Error("conflict_order: the conflict matrix is not square");
    for (double v : row) total += std::abs(v);
  }
  const double tie = 1e-9 * std::max(total, 1.0);
  std::vector<char> placed(n, 0);
  std::vector<int> order;
  order.reserve(n);
  for (int step = 0; step < n; ++step) {
    int best = -1;
    double best_cost = 0.0, best_gain = 0.0;
    for (int c = 0; c < n; ++c) {
      if (placed[c]) continue;
      // cost: surface of the charts still to mill that milling c now would take from them (eq. 8);
      // gain: surface of c that the others would take, which stops conflicting once c is done.
      double cost = 0.0, gain = 0.0;
      for (int d = 0; d < n; ++d)
        if (d != c && !placed[d]) {
          cost += conflicts[c][d];
          gain += conflicts[d][c];
        }
      if (best < 0 || cost < best_cost - tie || (std::abs(cost - best_cost) <= tie && gain > best_gain + tie)) {
        best = c;
        best_cost = cost;
        best_gain = gain;
      }
    }
    placed[best] = 1;
    order.push_back(best);
  }
  return order;
}

double order_cost(const std::vector<std::vector<double>>& conflicts, const std::vector<int>& order) {
  double cost = 0.0;
  for (std::size_t i = 0; i < order.size(); ++i)
    for (std::size_t j = i + 1; j < order.size(); ++j) cost += conflicts[order[i]][order[j]];
  return cost;
}

}  // namespace rotomill
