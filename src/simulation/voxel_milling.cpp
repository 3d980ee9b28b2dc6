// SPDX-License-Identifier: GPL-3.0-or-later
// The voxel material model and the step-by-step milling simulation.
#include "envelope_detail.h"
#include "rotomill/errors.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

namespace rotomill {

// ---------------------------------------------------------------------------------------------
// VoxelGrid

long long VoxelGrid::count() const {
  long long n = 0;
  for (const std::uint64_t w : words) n += std::popcount(w);
  return n;
}

double VoxelGrid::occupancy(const Vec3& p) const {
  const double u = p.x() / spacing - first[0], v = p.y() / spacing - first[1], w = p.z() / spacing - first[2];
  const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v)), k = static_cast<int>(std::floor(w));
  const double fu = u - i, fv = v - j, fw = w - k;
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    if (!solid(i + di, j + dj, k + dk)) continue;
    sum += (di ? fu : 1 - fu) * (dj ? fv : 1 - fv) * (dk ? fw : 1 - fw);
  }
  return sum;
}

int SimulationResult::collision_count() const {
  int n = 0;
  for (const StepReport& s : steps) n += (s.holder_collided() ? 1 : 0) + (s.end_zone_collided() ? 1 : 0);
  return n;
}

namespace {

using simulation_detail::HolderEnvelope;

constexpr double kEps = 1e-9;

}  // namespace

VoxelGrid simulation_detail::voxelise_stock(const SimulationStock& stock, double res) {
  VoxelGrid g;
  g.spacing = res;
  const double half = 0.5 * stock.length, radius = 0.5 * stock.diameter;
  const int x0 = static_cast<int>(std::ceil(-half / res - kEps)), x1 = static_cast<int>(std::floor(half / res + kEps));
  const int r0 = static_cast<int>(std::ceil(-radius / res - kEps)), r1 = static_cast<int>(std::floor(radius / res + kEps));
  g.first = {x0, r0, r0};
  g.size = {x1 - x0 + 1, r1 - r0 + 1, r1 - r0 + 1};
  for (int a = 0; a < 3; ++a) g.bricks[a] = (g.size[a] + 7) / 8;
  const std::size_t nb = static_cast<std::size_t>(g.bricks[0]) * g.bricks[1] * g.bricks[2];
  g.words.assign(nb * 8, 0);
  const double r2 = radius * radius * (1 + 1e-12);
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    const int bi = static_cast<int>(b % g.bricks[0]);
    const int bj = static_cast<int>((b / g.bricks[0]) % g.bricks[1]);
    const int bk = static_cast<int>(b / (static_cast<std::size_t>(g.bricks[0]) * g.bricks[1]));
    for (int z = 0; z < 8; ++z) {
      std::uint64_t w = 0;
      const int k = bk * 8 + z;
      if (k >= g.size[2]) break;
      for (int y = 0; y < 8; ++y) {
        const int j = bj * 8 + y;
        if (j >= g.size[1]) break;
        const double py = (g.first[1] + j) * res, pz = (g.first[2] + k) * res;
        if (py * py + pz * pz > r2) continue;
        for (int x = 0; x < 8; ++x)
          if (bi * 8 + x < g.size[0]) w |= std::uint64_t{1} << (x + 8 * y);
      }
      g.words[b * 8 + z] = w;
    }
  });
  return g;
}

namespace {

void check_rigid(const SimulationStep& step) {
  const Mat3 r = step.machine_to_step.topLeftCorner<3, 3>();
  const double err = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
  const Eigen::RowVector4d last = step.machine_to_step.row(3);
  if (!(err < 1e-6) || !(std::abs(r.determinant() - 1.0) < 1e-6) || !last.isApprox(Eigen::RowVector4d(0, 0, 0, 1)) ||
      !step.machine_to_step.allFinite())
    throw InputError("step " + std::to_string(step.index) + ": transform is not a rigid motion");
}

void atomic_min(std::atomic<double>& target, double value) {
  double current = target.load(std::memory_order_relaxed);
  while (value < current && !target.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
  }
}

struct Tally {
  long long removed = 0;
  long long zone_removed = 0;
  double zone_depth = 0.0;
};

// Mills one step into `part`, filling the volume and end-zone fields of `report`.
void mill_step(VoxelGrid& part, const SimulationStock& stock, const SimulationStep& step, const Tool& tool,
               double tolerance, StepReport& report) {
  const double res = part.spacing;
  const Mat3 rot = step.machine_to_step.topLeftCorner<3, 3>();
  const Vec3 shift = step.machine_to_step.topRightCorner<3, 1>();
  const double half = 0.5 * stock.length, radius = 0.5 * stock.diameter;

  // Grid over the stock's box as seen from the step, grown by the cutter radius.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? half : -half, (c & 2) ? radius : -radius, (c & 4) ? radius : -radius);
    const Vec3 p = rot * corner + shift;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double grow = tool.radius() + 2 * res;
  HeightMap tip = make_height_map(lo.x() - grow, hi.x() + grow, lo.y() - grow, hi.y() + grow, res);
  drop_cutter(step.target, tool, tip);
  const HeightMap surface = swept_surface(tip, tool);

  // Min / max of the swept surface per tile of 8x8 nodes, including the next row and column so
  // that every bilinear sample whose base node is in the tile is bounded by the tile's range.
  constexpr int kTile = 8;
  const int tx = (surface.nx - 1 + kTile - 1) / kTile, ty = (surface.ny - 1 + kTile - 1) / kTile;
  std::vector<double> tmin(static_cast<std::size_t>(tx) * ty, std::numeric_limits<double>::infinity());
  std::vector<double> tmax(tmin.size(), -std::numeric_limits<double>::infinity());
  for (int t = 0; t < tx * ty; ++t) {
    const int ti = t % tx, tj = t / tx;
    for (int j = tj * kTile; j <= std::min(surface.ny - 1, (tj + 1) * kTile); ++j)
      for (int i = ti * kTile; i <= std::min(surface.nx - 1, (ti + 1) * kTile); ++i) {
        tmin[t] = std::min(tmin[t], surface.at(i, j));
        tmax[t] = std::max(tmax[t], surface.at(i, j));
      }
  }
  // Lowest removed material per tile: where the tool has to go down to.
  std::vector<std::atomic<double>> zlow(tmin.size());
  for (auto& z : zlow) z.store(std::numeric_limits<double>::infinity(), std::memory_order_relaxed);

  // Whether a voxel centre is above the swept surface: bilinear between the four nodes around it
  // where they agree within a node spacing; where they differ more (a wall of the swept surface
  // passes between them) and the centre's height lies between them, decided exactly from the tip
  // heights of every tool position within reach.
  const simulation_detail::TipIndex tip_index = simulation_detail::make_tip_index(tip);
  const auto above = [&](double px, double py, double pz) {
    const double u = std::clamp((px - surface.x0) / res, 0.0, static_cast<double>(surface.nx - 1));
    const double v = std::clamp((py - surface.y0) / res, 0.0, static_cast<double>(surface.ny - 1));
    const int i = std::min(static_cast<int>(u), surface.nx - 2), j = std::min(static_cast<int>(v), surface.ny - 2);
    const double a = surface.at(i, j), b = surface.at(i + 1, j), c = surface.at(i, j + 1), d = surface.at(i + 1, j + 1);
    const double lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
    if (pz > hi + kEps) return true;
    if (pz <= lo + kEps) return false;
    if (hi - lo <= res) return pz > surface.sample(px, py) + kEps;
    return simulation_detail::swept_below(tip_index, tool, px, py, pz - kEps);
  };
  const double zone = half - stock.margin;
  const bool zones_apply = step.kind == "side";
  const Vec3 ex = rot.col(0) * res, ey = rot.col(1) * res, ez = rot.col(2) * res;
  const Vec3 brick_extent = rot.cwiseAbs() * Vec3::Constant(3.5 * res);
  const std::size_t nb = part.words.size() / 8;
  tbb::enumerable_thread_specific<Tally> tallies;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nb, 64), [&](const tbb::blocked_range<std::size_t>& range) {
    Tally& tally = tallies.local();
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      std::uint64_t* words = &part.words[b * 8];
      std::uint64_t any = 0;
      for (int z = 0; z < 8; ++z) any |= words[z];
      if (!any) continue;
      const int bi = static_cast<int>(b % part.bricks[0]);
      const int bj = static_cast<int>((b / part.bricks[0]) % part.bricks[1]);
      const int bk = static_cast<int>(b / (static_cast<std::size_t>(part.bricks[0]) * part.bricks[1]));
      const Vec3 origin = part.center(bi * 8, bj * 8, bk * 8);  // machine frame, voxel (0,0,0) of the brick
      const Vec3 mid = rot * (origin + Vec3::Constant(3.5 * res)) + shift;
      const Vec3 blo = mid - brick_extent, bhi = mid + brick_extent;
      const auto node = [&](double v, double v0, int n) {
        return std::clamp(static_cast<int>(std::floor((v - v0) / res)), 0, n - 2);
      };
      const int t0 = node(blo.x(), surface.x0, surface.nx) / kTile, t1 = node(bhi.x(), surface.x0, surface.nx) / kTile;
      const int u0 = node(blo.y(), surface.y0, surface.ny) / kTile, u1 = node(bhi.y(), surface.y0, surface.ny) / kTile;
      double smin = std::numeric_limits<double>::infinity(), smax = -smin;
      for (int u = u0; u <= u1; ++u)
        for (int t = t0; t <= t1; ++t) {
          smin = std::min(smin, tmin[static_cast<std::size_t>(t) + static_cast<std::size_t>(tx) * u]);
          smax = std::max(smax, tmax[static_cast<std::size_t>(t) + static_cast<std::size_t>(tx) * u]);
        }
      if (bhi.z() <= smin + kEps) continue;  // entirely below the swept surface: kept
      std::uint64_t removed[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      double lowest = std::numeric_limits<double>::infinity();
      if (blo.z() > smax + kEps) {  // entirely above: removed
        for (int z = 0; z < 8; ++z) removed[z] = words[z];
        lowest = blo.z();
      } else {
        const Vec3 base = rot * origin + shift;
        for (int z = 0; z < 8; ++z) {
          std::uint64_t w = words[z];
          while (w) {
            const int bit = std::countr_zero(w);
            w &= w - 1;
            const Vec3 p = base + (bit & 7) * ex + (bit >> 3) * ey + z * ez;
            if (above(p.x(), p.y(), p.z())) {
              removed[z] |= std::uint64_t{1} << bit;
              lowest = std::min(lowest, p.z());
            }
          }
        }
      }
      long long count = 0;
      for (int z = 0; z < 8; ++z) {
        words[z] &= ~removed[z];
        count += std::popcount(removed[z]);
      }
      if (count == 0) continue;
      tally.removed += count;
      for (int u = u0; u <= u1; ++u)
        for (int t = t0; t <= t1; ++t) atomic_min(zlow[static_cast<std::size_t>(t) + static_cast<std::size_t>(tx) * u], lowest);
      if (zones_apply && (std::abs(origin.x()) > zone - 8 * res || std::abs(origin.x() + 7 * res) > zone - 8 * res)) {
        // Voxels of the stock's outer skin (within one voxel of the cylinder) do not count: a
        // target whose cylinder is a polygon inscribed in the stock lets the tool shave them.
        for (int z = 0; z < 8; ++z)
          for (std::uint64_t m = removed[z]; m; m &= m - 1) {
            const int bit = std::countr_zero(m);
            const Vec3 p = origin + Vec3((bit & 7) * res, (bit >> 3) * res, z * res);
            const double depth = std::abs(p.x()) - zone;
            if (depth <= kEps || std::hypot(p.y(), p.z()) > radius - res) continue;
            ++tally.zone_removed;
            tally.zone_depth = std::max(tally.zone_depth, depth);
          }
      }
    }
  });
  Tally total;
  for (const Tally& t : tallies) {
    total.removed += t.removed;
    total.zone_removed += t.zone_removed;
    total.zone_depth = std::max(total.zone_depth, t.zone_depth);
  }
  const double voxel = res * res * res;
  report.removed_mm3 = static_cast<double>(total.removed) * voxel;
  report.end_zone_removed_mm3 = static_cast<double>(total.zone_removed) * voxel;
  report.end_zone_max_depth_mm = total.zone_depth;

  // Holder: at every node of a tile where material was removed, the tip goes down to the lowest
  // removed material there (or the envelope, if higher); the holder starts flute_length above.
  if (tool.holder_diameter > 0.0) {
    const HolderEnvelope holder = simulation_detail::holder_envelope(step.target, tip, 0.5 * tool.holder_diameter);
    long hits = 0;
    double depth = 0.0;
    for (int t = 0; t < tx * ty; ++t) {
      const double low = zlow[t].load(std::memory_order_relaxed);
      if (!std::isfinite(low)) continue;
      const int ti = t % tx, tj = t / tx;
      for (int j = tj * kTile; j < std::min(tip.ny, (tj + 1) * kTile); ++j)
        for (int i = ti * kTile; i < std::min(tip.nx, (ti + 1) * kTile); ++i) {
          const double bottom = std::max(tip.at(i, j), low) + tool.flute_length;
          const double d = holder.at_fine(i, j) - bottom;
          if (d > tolerance) {
            ++hits;
            depth = std::max(depth, d);
            report.holder_collision_points.emplace_back(tip.x(i), tip.y(j), bottom);
          }
        }
    }
    // Evenly thinned, in the order found (tiles, then rows): the same points whatever the threads.
    std::vector<Vec3>& points = report.holder_collision_points;
    if (points.size() > kMaxCollisionPoints) {
      const std::size_t stride = (points.size() + kMaxCollisionPoints - 1) / kMaxCollisionPoints;
      std::size_t kept = 0;
      for (std::size_t k = 0; k < points.size(); k += stride) points[kept++] = points[k];
      points.resize(kept);
    }
    report.holder_collisions = hits;
    report.holder_collision_area_mm2 = static_cast<double>(hits) * res * res;
    report.holder_max_depth_mm = depth;
  }
}

double outside_stock(const SimulationStep& step, const SimulationStock& stock) {
  const Mat3 rot = step.machine_to_step.topLeftCorner<3, 3>();
  const Vec3 shift = step.machine_to_step.topRightCorner<3, 1>();
  double worst = 0.0;
  for (const Vec3& v : step.target.vertices) {
    const Vec3 p = rot.transpose() * (v - shift);
    worst = std::max({worst, std::abs(p.x()) - 0.5 * stock.length, std::hypot(p.y(), p.z()) - 0.5 * stock.diameter});
  }
  return worst;
}

}  // namespace

SimulationResult simulate_plan(const SimulationStock& stock, const std::vector<SimulationStep>& steps, const Tool& tool,
                               const SimulationOptions& options, Progress* progress) {
  if (!(options.resolution > 0.0)) throw UsageError("--resolution must be positive");
  if (!(stock.diameter > 0.0) || !(stock.length > 0.0)) throw InputError("stock: diameter and length must be positive");
  if (!(tool.diameter > 0.0) || !(tool.flute_length > 0.0)) throw UsageError("--tool: diameter and flute length must be positive");
  const double tolerance = options.collision_tolerance < 0.0 ? options.resolution : options.collision_tolerance;
  SimulationResult result;
  result.part = simulation_detail::voxelise_stock(stock, options.resolution);
  result.stock_mm3 = result.part.volume();
  if (progress) progress->start_bar(static_cast<long>(steps.size()));
  for (const SimulationStep& step : steps) {
    const auto start = std::chrono::steady_clock::now();
    check_rigid(step);
    if (step.target.empty())
      throw InputError("step " + std::to_string(step.index) + ": the target mesh is empty");
    StepReport report;
    report.index = step.index;
    report.kind = step.kind;
    report.label = step.label;
    report.target_faces = step.target.num_faces();
    report.target_outside_stock_mm = outside_stock(step, stock);
    mill_step(result.part, stock, step, tool, tolerance, report);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.steps.push_back(report);
    if (progress) progress->advance(1);
  }
  return result;
}

}  // namespace rotomill
