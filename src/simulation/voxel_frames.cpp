// SPDX-License-Identifier: GPL-3.0-or-later
// The voxel material seen from a milling frame: its top as a height map, and the removal of
// what lies above a surface. Shared by the G-code simulation and by the tool paths, which plan
// each step from the material the steps before it really left.
#include "envelope_detail.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>

namespace rotomill {

VoxelGrid stock_voxels(const SimulationStock& stock, double resolution) {
  return simulation_detail::voxelise_stock(stock, resolution);
}

namespace {

// The voxels' box in the frame: the range a column has to march through.
void frame_range(const VoxelGrid& v, const Mat3& rot, const Vec3& shift, Vec3& lo, Vec3& hi) {
  lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner = v.center((c & 1) ? v.size[0] - 1 : 0, (c & 2) ? v.size[1] - 1 : 0, (c & 4) ? v.size[2] - 1 : 0);
    const Vec3 p = rot * corner + shift;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
}

}  // namespace

void voxel_top(const VoxelGrid& voxels, const Mat4& to_frame, double lift, HeightMap& map) {
  const double res = voxels.spacing;
  const Mat3 rot = to_frame.topLeftCorner<3, 3>(), back = rot.transpose();
  const Vec3 shift = to_frame.topRightCorner<3, 1>();
  Vec3 lo, hi;
  frame_range(voxels, rot, shift, lo, hi);
  map.z.assign(static_cast<std::size_t>(map.nx) * map.ny, HeightMap::empty);
  // Bricks with a solid voxel in them or in one of their 26 neighbours, on a lattice padded by a
  // brick on every side: eight samples of a column's march lie within one brick of the first,
  // so where the first's brick has no solid neighbour all eight are empty and are skipped.
  const int bx = voxels.bricks[0] + 2, by = voxels.bricks[1] + 2, bz = voxels.bricks[2] + 2;
  std::vector<char> near(static_cast<std::size_t>(bx) * by * bz, 0);
  const auto near_id = [&](int a, int b, int c) {
    return static_cast<std::size_t>(a) + static_cast<std::size_t>(bx) * (static_cast<std::size_t>(b) + static_cast<std::size_t>(by) * c);
  };
  for (int c = 0; c < voxels.bricks[2]; ++c)
    for (int b = 0; b < voxels.bricks[1]; ++b)
      for (int a = 0; a < voxels.bricks[0]; ++a) {
        const std::uint64_t* words = &voxels.words[(static_cast<std::size_t>(a) + static_cast<std::size_t>(voxels.bricks[0]) *
                                                    (static_cast<std::size_t>(b) + static_cast<std::size_t>(voxels.bricks[1]) * c)) * 8];
        std::uint64_t any = 0;
        for (int z = 0; z < 8; ++z) any |= words[z];
        if (!any) continue;
        for (int dc = 0; dc <= 2; ++dc)
          for (int db = 0; db <= 2; ++db)
            for (int da = 0; da <= 2; ++da) near[near_id(a + da, b + db, c + dc)] = 1;
      }
  const auto voxel_index = [&](double machine, int axis) {
    return static_cast<int>(std::floor(machine / res + 0.5)) - voxels.first[axis];
  };
  const auto brick_near = [&](const Vec3& m) {
    // floor division by 8, shifted by the padding brick
    const int a = (voxel_index(m.x(), 0) >> 3) + 1, b = (voxel_index(m.y(), 1) >> 3) + 1, c = (voxel_index(m.z(), 2) >> 3) + 1;
    return a >= 0 && b >= 0 && c >= 0 && a < bx && b < by && c < bz && near[near_id(a, b, c)];
  };
  const int steps = static_cast<int>(std::floor((hi.z() - lo.z() + 2.0 * res) / res + 1e-9)) + 1;
  // Marching by a voxel at a time meets every voxel whose centre is within half a voxel of the column.
  tbb::parallel_for(0, map.ny, [&](int j) {
    for (int i = 0; i < map.nx; ++i) {
      const Vec3 column(map.x(i), map.y(j), 0.0);
      for (int s = 0; s < steps; s += 8) {
        if (!brick_near(back * (column + Vec3(0.0, 0.0, hi.z() + res - s * res) - shift))) continue;
        bool found = false;
        for (int t = s; t < std::min(steps, s + 8) && !found; ++t) {
          const double z = hi.z() + res - t * res;
          const Vec3 m = back * (column + Vec3(0.0, 0.0, z) - shift);
          if (voxels.solid(voxel_index(m.x(), 0), voxel_index(m.y(), 1), voxel_index(m.z(), 2))) {
            map.z[static_cast<std::size_t>(i) + static_cast<std::size_t>(map.nx) * j] = z + lift;
            found = true;
          }
        }
        if (found) break;
      }
    }
  });
}

long remove_above(VoxelGrid& voxels, const Mat4& to_frame, const HeightMap& surface, double x_limit, long* beyond_x) {
  const double res = voxels.spacing;
  const Mat3 rot = to_frame.topLeftCorner<3, 3>();
  const Vec3 shift = to_frame.topRightCorner<3, 1>();
  // Lowest surface per tile of 8 x 8 nodes (with the next row and column): a brick entirely
  // below the lowest surface under its footprint keeps all its voxels.
  constexpr int kTile = 8;
  const int tx = (surface.nx + kTile - 1) / kTile, ty = (surface.ny + kTile - 1) / kTile;
  std::vector<double> tile_min(static_cast<std::size_t>(tx) * ty, std::numeric_limits<double>::infinity());
  for (int j = 0; j < surface.ny; ++j)
    for (int i = 0; i < surface.nx; ++i) {
      const double z = surface.at(i, j);
      for (int b = std::max(0, (j - 1) / kTile); b <= j / kTile; ++b)
        for (int a = std::max(0, (i - 1) / kTile); a <= i / kTile; ++a) {
          double& t = tile_min[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b];
          t = std::min(t, z);
        }
    }
  const Vec3 half_extent = rot.cwiseAbs() * Vec3::Constant(4.0 * res);
  const std::size_t nb = voxels.words.size() / 8;
  std::atomic<long> removed{0}, beyond{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nb, 64), [&](const tbb::blocked_range<std::size_t>& range) {
    long local = 0, local_beyond = 0;
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      std::uint64_t* words = &voxels.words[b * 8];
      std::uint64_t any = 0;
      for (int z = 0; z < 8; ++z) any |= words[z];
      if (!any) continue;
      const int bi = static_cast<int>(b % voxels.bricks[0]);
      const int bj = static_cast<int>((b / voxels.bricks[0]) % voxels.bricks[1]);
      const int bk = static_cast<int>(b / (static_cast<std::size_t>(voxels.bricks[0]) * voxels.bricks[1]));
      const Vec3 mid = rot * (voxels.center(bi * 8, bj * 8, bk * 8) + Vec3::Constant(3.5 * res)) + shift;
      const Vec3 blo = mid - half_extent, bhi = mid + half_extent;
      const auto tile = [&](double v, double v0, int n) {
        return std::clamp(static_cast<int>(std::floor((v - v0) / surface.spacing)), 0, n - 1) / kTile;
      };
      double lowest = std::numeric_limits<double>::infinity();
      for (int t = tile(blo.y(), surface.y0, surface.ny); t <= tile(bhi.y(), surface.y0, surface.ny); ++t)
        for (int s = tile(blo.x(), surface.x0, surface.nx); s <= tile(bhi.x(), surface.x0, surface.nx); ++s)
          lowest = std::min(lowest, tile_min[static_cast<std::size_t>(s) + static_cast<std::size_t>(tx) * t]);
      if (bhi.z() <= lowest) continue;
      for (int z = 0; z < 8; ++z)
        for (std::uint64_t w = words[z]; w; w &= w - 1) {
          const int bit = std::countr_zero(w);
          const Vec3 c = voxels.center(bi * 8 + (bit & 7), bj * 8 + (bit >> 3), bk * 8 + z);
          const Vec3 p = rot * c + shift;
          const double u = (p.x() - surface.x0) / surface.spacing, v = (p.y() - surface.y0) / surface.spacing;
          if (u < 0 || v < 0 || u > surface.nx - 1 || v > surface.ny - 1) continue;
          if (p.z() <= surface.sample(p.x(), p.y()) + 1e-9) continue;
          words[z] &= ~(std::uint64_t{1} << bit);
          ++local;
          if (std::abs(c.x()) > x_limit) ++local_beyond;
        }
    }
    removed += local;
    beyond += local_beyond;
  });
  if (beyond_x) *beyond_x = beyond;
  return removed;
}

}  // namespace rotomill
