// Private to the fabrication stage: the stock chain of paper section 3.5.3 (stock_chain.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/progress.h"
#include "rotomill/mesh.h"
#include "rotomill/types.h"

#include <functional>
#include <string>
#include <vector>

namespace rotomill::fabrication_internal {

struct StockChain {
  std::vector<Mesh> results;   // results[i] = part ∪ (stock ∩ K_0 ∩ ... ∩ K_i), machine frame
  // What fell away from each stock ∩ K_0 ∩ ... ∩ K_i (rounded chain): it keeps its shell of
  // largest volume and the pieces that meet the part; the others the step cut free (chips, never
  // carried into later steps). Empty counts in the exact chain, which keeps them: the results'
  // own loose shells tell (fabrication.cpp).
  std::vector<ShellCleanup> cut_free;
  bool exact = false;          // true when the exact kernel computed them (asked for, or the rounded chain broke)
  double chain_seconds = 0.0;  // until the last intersection was done
  double union_tail_seconds = 0.0;  // from then until the last union was done
};

// Removal solid K_i (closed, machine frame) of step i, in milling order. The chain asks for each
// when it needs it, so that a solid may still be in the making when the chain starts.
using RemovalSolids = std::function<const Mesh&(std::size_t)>;

// Called with each result i as soon as it is made, on the thread that made it, while the chain
// goes on: the work that needs only that result (its shells, its step-frame copies) fills the
// cores the chain leaves idle. The exact chain calls it again for every result when the rounded
// chain broke, so it must only overwrite what it writes for i. It may change the result.
using ResultReady = std::function<void(std::size_t, Mesh&)>;

// The results of every step, in milling order, for `count` removal solids K_i. Unless `exact_only`, the Booleans run with rounded points (rounded_intersection / rounded_union)
// and every intermediate solid is checked; if one is not a valid solid, or a Boolean fails, the
// whole chain is computed again on exact coordinates. `local_booleans`: the rounded Booleans corefine
// only the faces that can meet the other operand (booleans.h). `what(i, operation)` names step i in error messages; `progress`
// (optional) advances once per intersection and once per union. `ready` (optional) takes each
// result as it is made. Throws Error naming the step
// when a Boolean fails in the exact arithmetic.
[[nodiscard]] StockChain stock_chain(const Mesh& stock, std::size_t count, const RemovalSolids& removal_solid,
                                     const Mesh& part, bool exact_only, bool local_booleans,
                                     const std::function<std::string(std::size_t, const char*)>& what, Progress* progress,
                                     const ResultReady& ready = {});

}  // namespace rotomill::fabrication_internal
