// Internal helpers of the simulation module shared between its translation units.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/simulation.h"

#include <vector>

namespace rotomill::simulation_detail {

// The stock cylinder as voxels: every voxel whose centre lies inside it.
[[nodiscard]] VoxelGrid voxelise_stock(const SimulationStock& stock, double res);

// Disc filter on an nx x ny grid: out(i, j) = extreme of `in` over the nodes within `radius`
// node spacings, row half-widths rounded up (a conservative bound) or down (the lattice disc).
void disc_filter(const std::vector<double>& in, int nx, int ny, double radius, bool round_up, bool maximum,
                 std::vector<double>& out);

// Minimum tip height per block of 4 x 4 nodes, to skip blocks when testing a point.
struct TipIndex {
  static constexpr int block = 4;
  const HeightMap* tip = nullptr;
  int bx = 0, by = 0;
  std::vector<double> min;  // bx * by block minima
};
[[nodiscard]] TipIndex make_tip_index(const HeightMap& tip);

// True when the swept surface at (x, y) is below z: some tool position q on the nodes within the
// cutter radius has tip(q) + profile(|(x, y) - q|) < z. Exact for tools on the grid.
[[nodiscard]] bool swept_below(const TipIndex& index, const Tool& tool, double x, double y, double z);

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
