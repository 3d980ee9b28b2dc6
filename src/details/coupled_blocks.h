// Private to detail recovery (detail_recovery.cpp): the split of a solve into independent blocks.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <Eigen/SparseCore>

#include <vector>

namespace rotomill::details_internal {

// Splits the free vertices `region` (local[v] >= 0 for them, -1 elsewhere; block_of[v] == -1 for
// all) into the blocks that the symmetric `coupling` links (an entry (i, j) links i and j): two
// blocks share no entry, so each is a system of its own. Each block lists its vertices in a
// fill-reducing elimination order (AMD on the block's graph). On return local[v] is v's place in
// its block and block_of[v] the block's index; blocks come largest first, ties in the order their
// first vertex has in `region`. Deterministic.
[[nodiscard]] std::vector<std::vector<int>> coupled_blocks(const Eigen::SparseMatrix<double>& coupling,
                                                           const std::vector<int>& region, std::vector<int>& local,
                                                           std::vector<int>& block_of);

}  // namespace rotomill::details_internal
