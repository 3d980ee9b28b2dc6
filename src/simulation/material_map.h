// Private to the G-code simulation (gcode_simulation.cpp): the material as a height map in one
// frame (a side program's A angle, an end's set-up), read by the checks of the tool's sections
// and lowered by its flutes, with the voxels' top to start from.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "envelope_detail.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rotomill::simulation_detail {

constexpr double kNoMaterial = -1.0e6;

// The material as a height map seen from +Z in one frame, with tile maxima (upper bounds, kept
// tight lazily) for the checks of the wide sections.
struct MaterialMap {
  HeightMap top;                  // highest material per node
  HeightMap swept;                // lowest flute surface per node (+large where none)
  static constexpr int kTile = 8;    // nodes per tile side
  static constexpr int kGroup = 8;   // tiles per group side
  int tx = 0, ty = 0, gx = 0, gy = 0;
  std::vector<double> tile_max, group_max;

  [[nodiscard]] std::size_t id(int i, int j) const { return static_cast<std::size_t>(i) + static_cast<std::size_t>(top.nx) * j; }
  void build_tiles() {
    tx = (top.nx + kTile - 1) / kTile;
    ty = (top.ny + kTile - 1) / kTile;
    tile_max.assign(static_cast<std::size_t>(tx) * ty, kNoMaterial);
    for (int j = 0; j < top.ny; ++j)
      for (int i = 0; i < top.nx; ++i) {
        double& t = tile_max[static_cast<std::size_t>(i / kTile) + static_cast<std::size_t>(tx) * (j / kTile)];
        t = std::max(t, top.z[id(i, j)]);
      }
    gx = (tx + kGroup - 1) / kGroup;
    gy = (ty + kGroup - 1) / kGroup;
    group_max.assign(static_cast<std::size_t>(gx) * gy, kNoMaterial);
    for (int b = 0; b < ty; ++b)
      for (int a = 0; a < tx; ++a) {
        double& g = group_max[static_cast<std::size_t>(a / kGroup) + static_cast<std::size_t>(gx) * (b / kGroup)];
        g = std::max(g, tile_max[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b]);
      }
  }
  // Highest material within `radius` of (x, y); stops early once above `limit` is known.
  [[nodiscard]] double highest(double x, double y, double radius, double limit) {
    const double h = top.spacing;
    const int i0 = std::max(0, static_cast<int>(std::floor((x - radius - top.x0) / h)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::ceil((x + radius - top.x0) / h)));
    const int j0 = std::max(0, static_cast<int>(std::floor((y - radius - top.y0) / h)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::ceil((y + radius - top.y0) / h)));
    if (i0 > i1 || j0 > j1) return kNoMaterial;
    double best = kNoMaterial;
    // The lattice disc, as the flutes cut it: material the cutter only touches is not inside it.
    const double r2 = radius * radius + 1e-9;
    for (int b = j0 / kTile; b <= j1 / kTile; ++b)
      for (int a = i0 / kTile; a <= i1 / kTile; ++a) {
        if (group_max[static_cast<std::size_t>(a / kGroup) + static_cast<std::size_t>(gx) * (b / kGroup)] <= limit) {
          a = (a / kGroup + 1) * kGroup - 1;  // the whole group is below: skip to its end
          continue;
        }
        double& t = tile_max[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b];
        if (t <= limit) continue;  // nothing here can reach the section
        double exact = kNoMaterial;
        for (int j = std::max(j0, b * kTile); j <= std::min(j1, b * kTile + kTile - 1); ++j)
          for (int i = std::max(i0, a * kTile); i <= std::min(i1, a * kTile + kTile - 1); ++i) {
            const double dx = top.x(i) - x, dy = top.y(j) - y;
            if (dx * dx + dy * dy > r2) continue;
            exact = std::max(exact, top.z[id(i, j)]);
          }
        best = std::max(best, exact);
        if (best > limit) return best;
      }
    return best;
  }
  // True when no material within `radius` of the segment a-b (in xy) rises above `limit`: the
  // groups and tiles whose maxima lie below it, or that lie farther than the radius from the
  // segment, are skipped whole.
  [[nodiscard]] bool clear_along(double ax, double ay, double bx, double by, double radius, double limit) const {
    const double h = top.spacing;
    const int i0 = std::max(0, static_cast<int>(std::floor((std::min(ax, bx) - radius - top.x0) / h)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::ceil((std::max(ax, bx) + radius - top.x0) / h)));
    const int j0 = std::max(0, static_cast<int>(std::floor((std::min(ay, by) - radius - top.y0) / h)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::ceil((std::max(ay, by) + radius - top.y0) / h)));
    if (i0 > i1 || j0 > j1) return true;
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const auto distance2 = [&](double x, double y) {
      const double px = x - ax, py = y - ay;
      const double t = len2 > 0.0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
      const double ex = px - t * dx, ey = py - t * dy;
      return ex * ex + ey * ey;
    };
    const double r2 = radius * radius + 1e-9;
    const double tile_half = 0.5 * std::sqrt(2.0) * kTile * h, group_half = tile_half * kGroup;
    for (int gb = j0 / kTile / kGroup; gb <= j1 / kTile / kGroup; ++gb)
      for (int ga = i0 / kTile / kGroup; ga <= i1 / kTile / kGroup; ++ga) {
        if (group_max[static_cast<std::size_t>(ga) + static_cast<std::size_t>(gx) * gb] <= limit) continue;
        const double gcx = top.x0 + (ga * kGroup * kTile + 0.5 * kGroup * kTile - 0.5) * h;
        const double gcy = top.y0 + (gb * kGroup * kTile + 0.5 * kGroup * kTile - 0.5) * h;
        if (std::sqrt(distance2(gcx, gcy)) > radius + group_half + h) continue;
        for (int b = std::max(j0 / kTile, gb * kGroup); b <= std::min(j1 / kTile, gb * kGroup + kGroup - 1); ++b)
          for (int a = std::max(i0 / kTile, ga * kGroup); a <= std::min(i1 / kTile, ga * kGroup + kGroup - 1); ++a) {
            if (tile_max[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b] <= limit) continue;
            const double cx = top.x0 + (a * kTile + 0.5 * kTile - 0.5) * h, cy = top.y0 + (b * kTile + 0.5 * kTile - 0.5) * h;
            if (std::sqrt(distance2(cx, cy)) > radius + tile_half + h) continue;
            for (int j = std::max(j0, b * kTile); j <= std::min(j1, b * kTile + kTile - 1); ++j)
              for (int i = std::max(i0, a * kTile); i <= std::min(i1, a * kTile + kTile - 1); ++i)
                if (top.z[id(i, j)] > limit && distance2(top.x(i), top.y(j)) <= r2) return false;
          }
      }
    return true;
  }
  // Recomputes the maxima of the tiles (and their groups) over nodes [i0, i1] x [j0, j1].
  void refresh(int i0, int i1, int j0, int j1) {
    i0 = std::max(i0, 0), j0 = std::max(j0, 0), i1 = std::min(i1, top.nx - 1), j1 = std::min(j1, top.ny - 1);
    if (i0 > i1 || j0 > j1) return;
    for (int b = j0 / kTile; b <= j1 / kTile; ++b)
      for (int a = i0 / kTile; a <= i1 / kTile; ++a) {
        double m = kNoMaterial;
        for (int j = b * kTile; j < std::min(top.ny, (b + 1) * kTile); ++j)
          for (int i = a * kTile; i < std::min(top.nx, (a + 1) * kTile); ++i) m = std::max(m, top.z[id(i, j)]);
        tile_max[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b] = m;
      }
    for (int gb = j0 / kTile / kGroup; gb <= j1 / kTile / kGroup; ++gb)
      for (int ga = i0 / kTile / kGroup; ga <= i1 / kTile / kGroup; ++ga) {
        double m = kNoMaterial;
        for (int b = gb * kGroup; b < std::min(ty, (gb + 1) * kGroup); ++b)
          for (int a = ga * kGroup; a < std::min(tx, (ga + 1) * kGroup); ++a)
            m = std::max(m, tile_max[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b]);
        group_max[static_cast<std::size_t>(ga) + static_cast<std::size_t>(gx) * gb] = m;
      }
  }
  // A flat end moving level at height z from (ax, ay) to (bx, by) lowers the material under the
  // whole swept stadium to z (exact on the lattice, as cutting at every point of the move).
  void cut_level(double ax, double ay, double bx, double by, double z, double r) {
    const double h = top.spacing;
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const int i0 = std::max(0, static_cast<int>(std::ceil((std::min(ax, bx) - r - top.x0) / h - 1e-6)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::floor((std::max(ax, bx) + r - top.x0) / h + 1e-6)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((std::min(ay, by) - r - top.y0) / h - 1e-6)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::floor((std::max(ay, by) + r - top.y0) / h + 1e-6)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double px = top.x(i) - ax, py = top.y(j) - ay;
        const double t = len2 > 0.0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
        const double ex = px - t * dx, ey = py - t * dy;
        if (ex * ex + ey * ey > r * r + 1e-9) continue;
        const std::size_t k = id(i, j);
        swept.z[k] = std::min(swept.z[k], z);
        top.z[k] = std::min(top.z[k], z);
      }
    refresh(i0, i1, j0, j1);
  }
  // A flat end moving straight from a to b (z changing along it) lowers each node of its swept
  // stadium to the lowest tip height at which the node lies within the cutter's disc: the disc
  // covers the node over one interval of the move, and the height is linear along it, so the
  // lowest is at one of its ends (exact, as cutting at every point of the move).
  void cut_flat_move(const Vec3& a, const Vec3& b, double r) {
    const double h = top.spacing;
    const double dx = b.x() - a.x(), dy = b.y() - a.y(), len2 = dx * dx + dy * dy, r2 = r * r + 1e-9;
    const int i0 = std::max(0, static_cast<int>(std::ceil((std::min(a.x(), b.x()) - r - top.x0) / h - 1e-6)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::floor((std::max(a.x(), b.x()) + r - top.x0) / h + 1e-6)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((std::min(a.y(), b.y()) - r - top.y0) / h - 1e-6)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::floor((std::max(a.y(), b.y()) + r - top.y0) / h + 1e-6)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double wx = top.x(i) - a.x(), wy = top.y(j) - a.y();
        const double w2 = wx * wx + wy * wy;
        double lowest = 0.0;
        if (len2 < 1e-18) {
          if (w2 > r2) continue;
          lowest = std::min(a.z(), b.z());
        } else {
          // |w - t d|^2 <= r^2: len2 t^2 - 2 (w.d) t + w2 - r^2 <= 0
          const double wd = wx * dx + wy * dy, disc = wd * wd - len2 * (w2 - r2);
          if (disc < 0.0) continue;
          const double root = std::sqrt(disc);
          const double t0 = std::max(0.0, (wd - root) / len2), t1 = std::min(1.0, (wd + root) / len2);
          if (t0 > t1) continue;
          lowest = std::min(a.z() + t0 * (b.z() - a.z()), a.z() + t1 * (b.z() - a.z()));
        }
        const std::size_t k = id(i, j);
        swept.z[k] = std::min(swept.z[k], lowest);
        top.z[k] = std::min(top.z[k], lowest);
      }
    refresh(i0, i1, j0, j1);
  }
  // How far the material rises above the cutter's lower surface at tip (x, y, z), at most.
  [[nodiscard]] double above_cutter(double x, double y, double z, const ToolAssembly& tool) const {
    const double h = top.spacing, r = tool.radius();
    const int i0 = std::max(0, static_cast<int>(std::ceil((x - r - top.x0) / h - 1e-6)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::floor((x + r - top.x0) / h + 1e-6)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((y - r - top.y0) / h - 1e-6)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::floor((y + r - top.y0) / h + 1e-6)));
    double worst = -1e9;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double dx = top.x(i) - x, dy = top.y(j) - y, d2 = dx * dx + dy * dy;
        if (d2 > r * r + 1e-9) continue;
        const double lift = tool.kind == CutterKind::ball ? r - std::sqrt(std::max(0.0, r * r - d2)) : 0.0;
        worst = std::max(worst, top.z[id(i, j)] - (z + lift));
      }
    return worst;
  }
  // The flutes at tip (x, y, z) lower the material under them (ball or flat profile).
  void cut(double x, double y, double z, const ToolAssembly& tool) {
    const double h = top.spacing, r = tool.radius();
    const int i0 = std::max(0, static_cast<int>(std::ceil((x - r - top.x0) / h - 1e-6)));
    const int i1 = std::min(top.nx - 1, static_cast<int>(std::floor((x + r - top.x0) / h + 1e-6)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((y - r - top.y0) / h - 1e-6)));
    const int j1 = std::min(top.ny - 1, static_cast<int>(std::floor((y + r - top.y0) / h + 1e-6)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double dx = top.x(i) - x, dy = top.y(j) - y, d2 = dx * dx + dy * dy;
        if (d2 > r * r + 1e-9) continue;
        const double lift = tool.kind == CutterKind::ball ? r - std::sqrt(std::max(0.0, r * r - d2)) : 0.0;
        const std::size_t k = id(i, j);
        swept.z[k] = std::min(swept.z[k], z + lift);
        top.z[k] = std::min(top.z[k], z + lift);
      }
    // Tiles every eighth position along a pass: maxima stay upper bounds in between.
    if (++cuts % 8 == 0) refresh(i0 - kTile, i1 + kTile, j0 - kTile, j1 + kTile);
  }
  long cuts = 0;
};

// The material's top in the frame `to_frame` over the stock's box seen from there (grown by a
// holder's reach), with the swept surface to come.
inline MaterialMap material_map(const VoxelGrid& part, const Mat4& to_frame, double radius, double half_length) {
  const Mat3 rot = to_frame.topLeftCorner<3, 3>();
  const Vec3 shift = to_frame.topRightCorner<3, 1>();
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const Vec3 p = rot * Vec3((c & 1) ? half_length : -half_length, (c & 2) ? radius : -radius, (c & 4) ? radius : -radius) + shift;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  MaterialMap map;
  map.top = make_height_map(lo.x() - 12.0, hi.x() + 12.0, lo.y() - 12.0, hi.y() + 12.0, part.spacing);
  voxel_top(part, to_frame, 0.5 * part.spacing, map.top);
  for (double& z : map.top.z) z = std::max(z, kNoMaterial);
  map.swept = map.top;
  std::fill(map.swept.z.begin(), map.swept.z.end(), 1.0e6);
  map.build_tiles();
  return map;
}

}  // namespace rotomill::simulation_detail
