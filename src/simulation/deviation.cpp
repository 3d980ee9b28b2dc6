// SPDX-License-Identifier: GPL-3.0-or-later
// Signed deviation of the simulated part from the model, and the volumes left and gouged.
#include "rotomill/simulation.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

namespace rotomill {
namespace {

// Area-weighted statistics of values >= 0.
DeviationStats stats_of(std::vector<std::pair<double, double>> values) {  // (value, area)
  DeviationStats s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double area = 0.0, weighted = 0.0;
  for (const auto& [v, a] : values) {
    area += a;
    weighted += v * a;
  }
  s.area_mm2 = area;
  s.mean_mm = area > 0.0 ? weighted / area : 0.0;
  s.max_mm = values.back().first;
  double acc = 0.0;
  s.p95_mm = values.back().first;
  for (const auto& [v, a] : values) {
    acc += a;
    if (acc >= 0.95 * area) {
      s.p95_mm = v;
      break;
    }
  }
  return s;
}

// Signed distance along unit direction n from p to the 0.5 occupancy level: searches +n when p
// is inside, -n when outside, in half-voxel steps refined by bisection. Returns false if none.
bool march(const VoxelGrid& g, const Vec3& p, const Vec3& n, double max_distance, double& signed_distance) {
  const bool inside = g.occupancy(p) >= 0.5;
  const Vec3 dir = inside ? n : Vec3(-n);
  const double step = 0.5 * g.spacing;
  double t_prev = 0.0;
  for (double t = step; t <= max_distance + step; t += step) {
    if ((g.occupancy(p + t * dir) >= 0.5) != inside) {
      double lo = t_prev, hi = t;
      for (int it = 0; it < 10; ++it) {
        const double mid = 0.5 * (lo + hi);
        if ((g.occupancy(p + mid * dir) >= 0.5) != inside) hi = mid;
        else lo = mid;
      }
      const double d = 0.5 * (lo + hi);
      signed_distance = inside ? d : -d;
      return true;
    }
    t_prev = t;
  }
  signed_distance = inside ? max_distance : -max_distance;
  return false;
}

// Where the march along the normal finds no surface (a vertex whose normal is torn, on a spike or
// a crease thinner than the voxels), the distance to the nearest voxel of the other state instead,
// less half a voxel (the 0.5 level lies between the centres), searched in cubic shells out to
// `max_distance`. Returns false if there is none.
bool nearest_other_state(const VoxelGrid& g, const Vec3& p, double max_distance, double& signed_distance) {
  const bool inside = g.occupancy(p) >= 0.5;
  const double h = g.spacing;
  const int ci = static_cast<int>(std::lround(p.x() / h)) - g.first[0];
  const int cj = static_cast<int>(std::lround(p.y() / h)) - g.first[1];
  const int ck = static_cast<int>(std::lround(p.z() / h)) - g.first[2];
  const int reach = static_cast<int>(std::ceil(max_distance / h)) + 1;
  const auto state = [&](int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= g.size[0] || j >= g.size[1] || k >= g.size[2]) return false;
    return g.solid(i, j, k);
  };
  double best = std::numeric_limits<double>::infinity();
  for (int m = 0; m <= reach; ++m) {
    // every voxel of the shell lies at least (m - 1/2) h from p: none nearer than `best` remains
    if ((m - 0.5) * h > best) break;
    for (int k = ck - m; k <= ck + m; ++k)
      for (int j = cj - m; j <= cj + m; ++j) {
        const bool face = std::abs(k - ck) == m || std::abs(j - cj) == m;
        for (int i = ci - m; i <= ci + m; i += face ? 1 : std::max(1, 2 * m)) {
          if (state(i, j, k) == inside) continue;
          best = std::min(best, (g.center(i, j, k) - p).norm());
        }
      }
  }
  if (!(best - 0.5 * h <= max_distance)) return false;
  const double d = std::max(0.0, best - 0.5 * h);
  signed_distance = inside ? d : -d;
  return true;
}

// Number of set bits of `row` (bit i = voxel i) in [a, b].
long long range_count(const std::vector<std::uint64_t>& row, int a, int b) {
  if (a > b) return 0;
  long long n = 0;
  for (int w = a >> 6; w <= (b >> 6); ++w) {
    std::uint64_t m = row[w];
    const int lo = std::max(a, w * 64) - w * 64, hi = std::min(b, w * 64 + 63) - w * 64;
    m >>= lo;
    if (hi - lo < 63) m &= (std::uint64_t{1} << (hi - lo + 1)) - 1;
    n += std::popcount(m);
  }
  return n;
}

struct VolumeTally {
  long long inside = 0, solid_inside = 0, solid = 0, solid_inner = 0, solid_inside_inner = 0;
};

// Voxel counts inside the model by ray parity along +X on every voxel row.
VolumeTally count_volumes(const VoxelGrid& g, const Mesh& model, double zone) {
  const double res = g.spacing;
  const int cy = g.bricks[1], cz = g.bricks[2];
  // Bucket the model's triangles by brick column (8 x 8 voxel rows).
  std::vector<std::vector<int>> buckets(static_cast<std::size_t>(cy) * cz);
  for (int f = 0; f < model.num_faces(); ++f) {
    const Face& face = model.faces[f];
    double ylo = 1e300, yhi = -1e300, zlo = 1e300, zhi = -1e300;
    for (const int v : face) {
      ylo = std::min(ylo, model.vertices[v].y());
      yhi = std::max(yhi, model.vertices[v].y());
      zlo = std::min(zlo, model.vertices[v].z());
      zhi = std::max(zhi, model.vertices[v].z());
    }
    const auto col = [&](double v, int first, int n) {
      return std::clamp(static_cast<int>(std::floor((v / res - first) / 8.0)), 0, n - 1);
    };
    for (int b = col(zlo - res, g.first[2], cz); b <= col(zhi + res, g.first[2], cz); ++b)
      for (int a = col(ylo - res, g.first[1], cy); a <= col(yhi + res, g.first[1], cy); ++a)
        buckets[static_cast<std::size_t>(a) + static_cast<std::size_t>(cy) * b].push_back(f);
  }
  const int inner0 = std::max(0, static_cast<int>(std::ceil(-zone / res - 1e-9)) - g.first[0]);
  const int inner1 = std::min(g.size[0] - 1, static_cast<int>(std::floor(zone / res + 1e-9)) - g.first[0]);
  tbb::enumerable_thread_specific<VolumeTally> tallies;
  tbb::parallel_for(0, cy * cz, [&](int column) {
    VolumeTally& t = tallies.local();
    const int bj = column % cy, bk = column / cy;
    const std::vector<int>& tris = buckets[column];
    std::vector<std::uint64_t> row(static_cast<std::size_t>((g.size[0] + 63) / 64));
    std::vector<double> hits;
    for (int k = bk * 8; k < std::min(g.size[2], bk * 8 + 8); ++k)
      for (int j = bj * 8; j < std::min(g.size[1], bj * 8 + 8); ++j) {
        std::fill(row.begin(), row.end(), 0);
        for (int bi = 0; bi < g.bricks[0]; ++bi) {
          const std::uint64_t w = g.words[(static_cast<std::size_t>(bi) + static_cast<std::size_t>(g.bricks[0]) *
                                           (static_cast<std::size_t>(bj) + static_cast<std::size_t>(g.bricks[1]) * bk)) * 8 + (k & 7)];
          const std::uint64_t byte = (w >> (8 * (j & 7))) & 0xFF;
          if (byte) row[(bi * 8) >> 6] |= byte << ((bi * 8) & 63);
        }
        const long long solid = range_count(row, 0, g.size[0] - 1);
        t.solid += solid;
        t.solid_inner += range_count(row, inner0, inner1);
        // Slightly perturbed ray so it avoids the mesh's edges and vertices on the lattice.
        const double y = (g.first[1] + j) * res + 1.2345678e-7 * res, z = (g.first[2] + k) * res + 2.3456789e-7 * res;
        hits.clear();
        for (const int f : tris) {
          const Vec3& a = model.vertices[model.faces[f][0]];
          const Vec3& b = model.vertices[model.faces[f][1]];
          const Vec3& c = model.vertices[model.faces[f][2]];
          const double e0 = (b.y() - a.y()) * (z - a.z()) - (b.z() - a.z()) * (y - a.y());
          const double e1 = (c.y() - b.y()) * (z - b.z()) - (c.z() - b.z()) * (y - b.y());
          const double e2 = (a.y() - c.y()) * (z - c.z()) - (a.z() - c.z()) * (y - c.y());
          if (!((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0))) continue;
          const Vec3 n = (b - a).cross(c - a);
          if (std::abs(n.x()) < 1e-300) continue;
          hits.push_back(a.x() - (n.y() * (y - a.y()) + n.z() * (z - a.z())) / n.x());
        }
        std::sort(hits.begin(), hits.end());
        for (std::size_t h = 0; h + 1 < hits.size(); h += 2) {
          const int i0 = std::max(0, static_cast<int>(std::ceil(hits[h] / res - 1e-12)) - g.first[0]);
          const int i1 = std::min(g.size[0] - 1, static_cast<int>(std::floor(hits[h + 1] / res + 1e-12)) - g.first[0]);
          if (i0 > i1) continue;
          t.inside += i1 - i0 + 1;
          t.solid_inside += range_count(row, i0, i1);
          t.solid_inside_inner += range_count(row, std::max(i0, inner0), std::min(i1, inner1));
        }
      }
  });
  VolumeTally total;
  for (const VolumeTally& t : tallies) {
    total.inside += t.inside;
    total.solid_inside += t.solid_inside;
    total.solid += t.solid;
    total.solid_inner += t.solid_inner;
    total.solid_inside_inner += t.solid_inside_inner;
  }
  return total;
}

}  // namespace

DeviationReport measure_deviation(const SimulationResult& simulation, const Mesh& model, const SimulationStock& stock,
                                  const DeviationOptions& options) {
  const VoxelGrid& g = simulation.part;
  DeviationReport report;
  const int nv = model.num_vertices();
  std::vector<Vec3> normals(nv, Vec3::Zero());
  std::vector<double> areas(nv, 0.0);
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& v : model.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  report.diagonal_mm = nv ? (hi - lo).norm() : 0.0;
  for (const Face& f : model.faces) {
    const Vec3 n = (model.vertices[f[1]] - model.vertices[f[0]]).cross(model.vertices[f[2]] - model.vertices[f[0]]);
    const double area = 0.5 * n.norm();
    report.area_mm2 += area;
    for (const int v : f) {
      normals[v] += n;
      areas[v] += area / 3.0;
    }
  }
  const double max_distance = options.max_distance > 0.0 ? options.max_distance : stock.diameter;
  constexpr double kNearestSearch = 5.0;  // mm the fallback searches around a vertex the march leaves
  report.vertex_deviation.assign(nv, 0.0);
  std::vector<char> resolved(nv, 1);
  tbb::parallel_for(0, nv, [&](int v) {
    const double len = normals[v].norm();
    const Vec3 n = len > 0.0 ? Vec3(normals[v] / len) : Vec3::UnitZ();
    resolved[v] = march(g, model.vertices[v], n, max_distance, report.vertex_deviation[v]) ||
                          nearest_other_state(g, model.vertices[v], std::min(max_distance, kNearestSearch),
                                              report.vertex_deviation[v])
                      ? 1
                      : 0;
  });
  std::vector<std::pair<double, double>> left, gouge;
  for (int v = 0; v < nv; ++v) {
    const double d = report.vertex_deviation[v];
    if (!resolved[v]) ++report.unresolved_vertices;
    if (std::abs(d) <= options.tolerance) report.within_tolerance_mm2 += areas[v];
    if (d > 0.0) left.emplace_back(d, areas[v]);
    else if (d < 0.0) gouge.emplace_back(-d, areas[v]);
  }
  report.vertex_area = std::move(areas);
  report.material_left = stats_of(std::move(left));
  report.gouge = stats_of(std::move(gouge));
  const VolumeTally volumes = count_volumes(g, model, 0.5 * stock.length - stock.margin);
  const double voxel = g.spacing * g.spacing * g.spacing;
  report.model_mm3 = static_cast<double>(volumes.inside) * voxel;
  report.left_beyond_model_mm3 = static_cast<double>(volumes.solid - volumes.solid_inside) * voxel;
  report.left_beyond_model_inner_mm3 = static_cast<double>(volumes.solid_inner - volumes.solid_inside_inner) * voxel;
  report.gouged_mm3 = static_cast<double>(volumes.inside - volumes.solid_inside) * voxel;
  return report;
}

}  // namespace rotomill
