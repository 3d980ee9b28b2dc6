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
  const auto brick_near = [&](int i, int j, int k) {
    // the voxel's brick (floor division by 8), shifted by the padding brick
    const int a = (i >> 3) + 1, b = (j >> 3) + 1, c = (k >> 3) + 1;
    return a >= 0 && b >= 0 && c >= 0 && a < bx && b < by && c < bz && near[near_id(a, b, c)];
  };
  const int steps = static_cast<int>(std::floor((hi.z() - lo.z() + 2.0 * res) / res + 1e-9)) + 1;
  // Where a column's march may start: a sample meets a voxel only inside the voxel's cube, so
  // inside its brick's box; the highest box of a solid brick over a coarse cell bounds what
  // every column through the cell can meet, and the march skips the air above it (the result is
  // the same).
  const double cell = 8.0 * res;
  const int cx = static_cast<int>(std::floor((hi.x() - lo.x()) / cell)) + 3;
  const int cy = static_cast<int>(std::floor((hi.y() - lo.y()) / cell)) + 3;
  const double cx0 = lo.x() - cell, cy0 = lo.y() - cell;
  std::vector<double> start_z(static_cast<std::size_t>(cx) * cy, -std::numeric_limits<double>::infinity());
  const Vec3 brick_half = rot.cwiseAbs() * Vec3::Constant(4.0 * res + 1e-9);  // half a brick, each way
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
        const Vec3 mid = rot * (voxels.center(a * 8, b * 8, c * 8) + Vec3::Constant(3.5 * res)) + shift;
        const Vec3 top = mid + brick_half, bottom = mid - brick_half;
        const int i0 = std::max(0, static_cast<int>(std::floor((bottom.x() - cx0) / cell)));
        const int i1 = std::min(cx - 1, static_cast<int>(std::floor((top.x() - cx0) / cell)));
        const int j0 = std::max(0, static_cast<int>(std::floor((bottom.y() - cy0) / cell)));
        const int j1 = std::min(cy - 1, static_cast<int>(std::floor((top.y() - cy0) / cell)));
        for (int jj = j0; jj <= j1; ++jj)
          for (int ii = i0; ii <= i1; ++ii) {
            double& t = start_z[static_cast<std::size_t>(ii) + static_cast<std::size_t>(cx) * jj];
            t = std::max(t, top.z());
          }
      }
  const Vec3 down = back * Vec3(0.0, 0.0, 1.0);
  const double inverse = 1.0 / res;
  const Vec3 offset(0.5 - voxels.first[0], 0.5 - voxels.first[1], 0.5 - voxels.first[2]);
  // Marching by a voxel at a time meets every voxel whose centre is within half a voxel of the column.
  tbb::parallel_for(0, map.ny, [&](int j) {
    for (int i = 0; i < map.nx; ++i) {
      const Vec3 column(map.x(i), map.y(j), 0.0);
      const int ci = static_cast<int>(std::floor((column.x() - cx0) / cell));
      const int cj = static_cast<int>(std::floor((column.y() - cy0) / cell));
      if (ci < 0 || cj < 0 || ci >= cx || cj >= cy) continue;
      const double highest = start_z[static_cast<std::size_t>(ci) + static_cast<std::size_t>(cx) * cj];
      if (highest == -std::numeric_limits<double>::infinity()) continue;
      const int first = std::max(0, static_cast<int>(std::floor((hi.z() + res - highest) / res)) - 1);
      const Vec3 base = back * (column - shift);
      // The march in lattice units: sample t lies at u0 - t down, its voxel at the floor of that
      // (the nearest centre), with no division per sample.
      const Vec3 u0 = (base + (hi.z() + res) * down) * inverse + offset;
      for (int s = first; s < steps; s += 8) {
        const Vec3 u = u0 - static_cast<double>(s) * down;
        if (!brick_near(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                        static_cast<int>(std::floor(u.z()))))
          continue;
        bool found = false;
        for (int t = s; t < std::min(steps, s + 8) && !found; ++t) {
          const Vec3 u = u0 - static_cast<double>(t) * down;
          if (voxels.solid(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                           static_cast<int>(std::floor(u.z())))) {
            map.z[static_cast<std::size_t>(i) + static_cast<std::size_t>(map.nx) * j] = hi.z() + res - t * res + lift;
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
  // Highest too: a brick entirely above the highest surface over its footprint (inside the map)
  // loses all its voxels at once (the bilinear surface lies between its nodes' extremes).
  std::vector<double> tile_min(static_cast<std::size_t>(tx) * ty, std::numeric_limits<double>::infinity());
  std::vector<double> tile_max(tile_min.size(), -std::numeric_limits<double>::infinity());
  for (int j = 0; j < surface.ny; ++j)
    for (int i = 0; i < surface.nx; ++i) {
      const double z = surface.at(i, j);
      for (int b = std::max(0, (j - 1) / kTile); b <= j / kTile; ++b)
        for (int a = std::max(0, (i - 1) / kTile); a <= i / kTile; ++a) {
          const std::size_t t = static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b;
          tile_min[t] = std::min(tile_min[t], z);
          tile_max[t] = std::max(tile_max[t], z);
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
      double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
      for (int t = tile(blo.y(), surface.y0, surface.ny); t <= tile(bhi.y(), surface.y0, surface.ny); ++t)
        for (int s = tile(blo.x(), surface.x0, surface.nx); s <= tile(bhi.x(), surface.x0, surface.nx); ++s) {
          lowest = std::min(lowest, tile_min[static_cast<std::size_t>(s) + static_cast<std::size_t>(tx) * t]);
          highest = std::max(highest, tile_max[static_cast<std::size_t>(s) + static_cast<std::size_t>(tx) * t]);
        }
      if (bhi.z() <= lowest) continue;
      // the voxel centres' footprint inside the map (a centre off it is kept)
      const double reach = 3.5 * res * std::sqrt(3.0);
      const bool inside = mid.x() - reach >= surface.x0 && mid.y() - reach >= surface.y0 &&
                          mid.x() + reach <= surface.x0 + (surface.nx - 1) * surface.spacing &&
                          mid.y() + reach <= surface.y0 + (surface.ny - 1) * surface.spacing;
      if (inside && mid.z() - reach > highest + 1e-9) {
        for (int z = 0; z < 8; ++z) {
          const int n = std::popcount(words[z]);
          local += n;
          if (x_limit < 1e299)
            for (std::uint64_t w = words[z]; w; w &= w - 1) {
              const int bit = std::countr_zero(w);
              if (std::abs(voxels.center(bi * 8 + (bit & 7), bj * 8 + (bit >> 3), bk * 8 + z).x()) > x_limit) ++local_beyond;
            }
          words[z] = 0;
        }
        continue;
      }
      // Each voxel's centre in the frame from the brick's first: a step along the lattice's axes
      // is a column of the rotation.
      const Vec3 origin = rot * voxels.center(bi * 8, bj * 8, bk * 8) + shift;
      const Vec3 along_x = rot.col(0) * res, along_y = rot.col(1) * res, along_z = rot.col(2) * res;
      for (int z = 0; z < 8; ++z)
        for (std::uint64_t w = words[z]; w; w &= w - 1) {
          const int bit = std::countr_zero(w);
          const Vec3 c = voxels.center(bi * 8 + (bit & 7), bj * 8 + (bit >> 3), bk * 8 + z);
          const Vec3 p = origin + static_cast<double>(bit & 7) * along_x + static_cast<double>(bit >> 3) * along_y +
                         static_cast<double>(z) * along_z;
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
