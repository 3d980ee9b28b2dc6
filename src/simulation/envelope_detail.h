// Internal helpers of the simulation module shared between its translation units.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/simulation.h"

#include <vector>

namespace rotomill::simulation_detail {

// Sliding minimum (or maximum) over the window [i - h, i + h] clipped to [0, n).
void sliding_extreme(const double* in, int n, int h, double* out, bool maximum);

// The swept surface at an arbitrary point (x, y): min over the tool positions q on the nodes of
// `tip` within the cutter radius of tip(q) + profile(|(x, y) - q|). Exact for tools on the grid.
// Returns early with a value below `stop` as soon as one is found (the caller only compares).
[[nodiscard]] double swept_height_at(const HeightMap& tip, const Tool& tool, double x, double y, double stop);

// Upper bound of the target's height under a holder disc of `radius` centred at each node of a
// coarsened copy of `grid` (factor fine nodes per coarse cell): the highest rasterised target
// point within radius + one coarse cell diagonal. Fine node (i, j) reads cell (i / factor, j / factor).
struct HolderEnvelope {
  HeightMap coarse;
  int factor = 1;
  [[nodiscard]] double at_fine(int i, int j) const { return coarse.at(i / factor, j / factor); }
};
[[nodiscard]] HolderEnvelope holder_envelope(const Mesh& target, const HeightMap& grid, double radius);

}  // namespace rotomill::simulation_detail
