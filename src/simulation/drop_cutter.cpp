// SPDX-License-Identifier: GPL-3.0-or-later
// Drop-cutter envelope of a ball or flat end mill over a triangle mesh, the swept surface
// (erosion by the cutter profile) and the holder envelope.
#include "envelope_detail.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

namespace rotomill {
namespace {

constexpr double kNone = -std::numeric_limits<double>::infinity();
constexpr int kTile = 8;  // nodes per bucket side

// An edge's constants for the ball contact: start, horizontal unit direction, horizontal length,
// slope and 1 / sqrt(1 + slope^2); len = 0 for vertical or degenerate edges.
struct Edge {
  double x0 = 0, y0 = 0, z0 = 0;
  double ux = 0, uy = 0, len = 0, m = 0, k = 1;
};

Edge make_edge(const Vec3& p0, const Vec3& p1) {
  Edge e;
  e.x0 = p0.x();
  e.y0 = p0.y();
  e.z0 = p0.z();
  const double ex = p1.x() - p0.x(), ey = p1.y() - p0.y();
  const double len2 = ex * ex + ey * ey;
  if (len2 < 1e-24) return e;
  e.len = std::sqrt(len2);
  e.ux = ex / e.len;
  e.uy = ey / e.len;
  e.m = (p1.z() - p0.z()) / e.len;
  e.k = 1.0 / std::sqrt(1.0 + e.m * e.m);
  return e;
}

struct Triangle {
  Vec3 a, b, c;
  std::array<Edge, 3> edges;  // ab, bc, ca
  Vec3 n;  // unit normal with n.z >= 0 (orientation does not matter for the drop-cutter)
  double zmax = 0.0;
  double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
};

// Point (px, py) in the xy projection of triangle t (closed, with a small tolerance).
bool inside_xy(const Triangle& t, double px, double py) {
  const auto edge = [](const Vec3& p, const Vec3& q, double x, double y) {
    return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
  };
  const double e0 = edge(t.a, t.b, px, py), e1 = edge(t.b, t.c, px, py), e2 = edge(t.c, t.a, px, py);
  const double scale = 1e-12 * ((t.xmax - t.xmin) + (t.ymax - t.ymin) + 1e-9) * ((t.xmax - t.xmin) + (t.ymax - t.ymin) + 1e-9);
  return (e0 >= -scale && e1 >= -scale && e2 >= -scale) || (e0 <= scale && e1 <= scale && e2 <= scale);
}

double plane_z(const Triangle& t, double px, double py) {
  return t.a.z() - (t.n.x() * (px - t.a.x()) + t.n.y() * (py - t.a.y())) / t.n.z();
}

// Ball of radius r: tip height touching vertex v, or kNone.
double ball_vertex(const Vec3& v, double px, double py, double r) {
  const double dx = px - v.x(), dy = py - v.y();
  const double d2 = dx * dx + dy * dy;
  if (d2 > r * r) return kNone;
  return v.z() + std::sqrt(r * r - d2) - r;
}

// Ball of radius r touching the interior of edge e: in the vertical plane of the edge the ball's
// section is a circle of radius s = sqrt(r^2 - d^2), d the horizontal distance to the edge.
double ball_edge(const Edge& e, double px, double py, double r) {
  if (e.len == 0.0) return kNone;
  const double wx = px - e.x0, wy = py - e.y0;
  const double d = wx * e.uy - wy * e.ux;
  if (std::abs(d) >= r) return kNone;
  const double t0 = wx * e.ux + wy * e.uy;
  if (t0 < -r || t0 > e.len + r) return kNone;
  const double s = std::sqrt(r * r - d * d);
  const double tc = t0 + s * e.m * e.k;  // contact point along the edge
  if (tc < 0.0 || tc > e.len) return kNone;
  return e.z0 + e.m * tc + s * e.k - r;
}

double ball_facet(const Triangle& t, double px, double py, double r) {
  if (t.n.z() < 1e-12) return kNone;
  const double cx = px - r * t.n.x(), cy = py - r * t.n.y();
  if (!inside_xy(t, cx, cy)) return kNone;
  return plane_z(t, cx, cy) + r * t.n.z() - r;
}

// Flat disc of radius r: highest point of segment p0-p1 on the circle |q - p| = r.
double flat_edge(const Vec3& p0, const Vec3& p1, double px, double py, double r) {
  const double ex = p1.x() - p0.x(), ey = p1.y() - p0.y();
  const double a = ex * ex + ey * ey;
  if (a < 1e-24) return kNone;
  const double wx = p0.x() - px, wy = p0.y() - py;
  const double b = wx * ex + wy * ey;
  const double c = wx * wx + wy * wy - r * r;
  const double disc = b * b - a * c;
  if (disc < 0.0) return kNone;
  const double root = std::sqrt(disc);
  double best = kNone;
  for (const double t : {(-b - root) / a, (-b + root) / a})
    if (t >= 0.0 && t <= 1.0) best = std::max(best, p0.z() + t * (p1.z() - p0.z()));
  return best;
}

double flat_facet(const Triangle& t, double px, double py, double r) {
  if (t.n.z() < 1e-12) return kNone;
  const double gx = -t.n.x() / t.n.z(), gy = -t.n.y() / t.n.z();
  const double g = std::sqrt(gx * gx + gy * gy);
  double qx = px, qy = py;
  if (g > 1e-15) {
    qx += r * gx / g;
    qy += r * gy / g;
  }
  if (!inside_xy(t, qx, qy)) return kNone;
  return plane_z(t, qx, qy);
}

double contact(const Triangle& t, double px, double py, double r, bool ball) {
  double z = kNone;
  if (ball) {
    z = std::max({ball_vertex(t.a, px, py, r), ball_vertex(t.b, px, py, r), ball_vertex(t.c, px, py, r)});
    z = std::max({z, ball_edge(t.edges[0], px, py, r), ball_edge(t.edges[1], px, py, r), ball_edge(t.edges[2], px, py, r)});
    z = std::max(z, ball_facet(t, px, py, r));
  } else {
    for (const Vec3* v : {&t.a, &t.b, &t.c}) {
      const double dx = px - v->x(), dy = py - v->y();
      if (dx * dx + dy * dy <= r * r) z = std::max(z, v->z());
    }
    z = std::max({z, flat_edge(t.a, t.b, px, py, r), flat_edge(t.b, t.c, px, py, r), flat_edge(t.c, t.a, px, py, r)});
    z = std::max(z, flat_facet(t, px, py, r));
  }
  return z;
}

std::vector<Triangle> make_triangles(const Mesh& mesh) {
  std::vector<Triangle> tris;
  tris.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) {
    Triangle t;
    t.a = mesh.vertices[f[0]];
    t.b = mesh.vertices[f[1]];
    t.c = mesh.vertices[f[2]];
    Vec3 n = (t.b - t.a).cross(t.c - t.a);
    const double len = n.norm();
    if (!(len > 0.0)) {
      n = Vec3::Zero();  // degenerate: only vertex and edge contacts
    } else {
      n /= len;
      if (n.z() < 0.0) n = -n;
    }
    t.n = n;
    t.edges = {make_edge(t.a, t.b), make_edge(t.b, t.c), make_edge(t.c, t.a)};
    t.zmax = std::max({t.a.z(), t.b.z(), t.c.z()});
    t.xmin = std::min({t.a.x(), t.b.x(), t.c.x()});
    t.xmax = std::max({t.a.x(), t.b.x(), t.c.x()});
    t.ymin = std::min({t.a.y(), t.b.y(), t.c.y()});
    t.ymax = std::max({t.a.y(), t.b.y(), t.c.y()});
    tris.push_back(t);
  }
  return tris;
}

}  // namespace

void drop_cutter(const Mesh& target, const Tool& tool, HeightMap& tip, const std::vector<char>* nodes) {
  assert(tip.nx > 0 && tip.ny > 0 && tip.z.size() == static_cast<std::size_t>(tip.nx) * tip.ny);
  assert(!nodes || nodes->size() == tip.z.size());
  // Contacts within 1e-9 mm of the cutter's side count as touching, so that exact tangencies
  // (a flat end beside a wall it must not cut) do not depend on rounding.
  const double r = tool.radius() + 1e-9;
  const bool ball = tool.shape == CutterShape::ball;
  const std::vector<Triangle> tris = make_triangles(target);
  const int tx = (tip.nx + kTile - 1) / kTile, ty = (tip.ny + kTile - 1) / kTile;
  const double tile_size = kTile * tip.spacing;
  // Bucket each triangle into every tile its xy box (grown by r) overlaps; CSR layout.
  const auto tile_range = [&](const Triangle& t, int& i0, int& i1, int& j0, int& j1) {
    i0 = std::max(0, static_cast<int>(std::floor((t.xmin - r - tip.x0) / tile_size)));
    i1 = std::min(tx - 1, static_cast<int>(std::floor((t.xmax + r - tip.x0) / tile_size)));
    j0 = std::max(0, static_cast<int>(std::floor((t.ymin - r - tip.y0) / tile_size)));
    j1 = std::min(ty - 1, static_cast<int>(std::floor((t.ymax + r - tip.y0) / tile_size)));
  };
  std::vector<long> start(static_cast<std::size_t>(tx) * ty + 1, 0);
  for (const Triangle& t : tris) {
    int i0, i1, j0, j1;
    tile_range(t, i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++start[static_cast<std::size_t>(i) + static_cast<std::size_t>(tx) * j + 1];
  }
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<int> items(static_cast<std::size_t>(start.back()));
  {
    // Filled highest first (ties by index), so that every tile's list comes sorted.
    std::vector<int> order(tris.size());
    for (int id = 0; id < static_cast<int>(tris.size()); ++id) order[id] = id;
    std::sort(order.begin(), order.end(), [&](int p, int q) {
      return tris[p].zmax != tris[q].zmax ? tris[p].zmax > tris[q].zmax : p < q;
    });
    std::vector<long> fill(start.begin(), start.end() - 1);
    for (const int id : order) {
      int i0, i1, j0, j1;
      tile_range(tris[id], i0, i1, j0, j1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) items[fill[static_cast<std::size_t>(i) + static_cast<std::size_t>(tx) * j]++] = id;
    }
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, tx * ty), [&](const tbb::blocked_range<int>& range) {
    std::vector<int> local;
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int ti = tile % tx, tj = tile / tx;
      const int i_end = std::min(tip.nx, (ti + 1) * kTile), j_end = std::min(tip.ny, (tj + 1) * kTile);
      auto wanted = [&](int i, int j) {
        return !nodes || (*nodes)[static_cast<std::size_t>(i) + static_cast<std::size_t>(tip.nx) * j];
      };
      bool any = false;
      for (int j = tj * kTile; j < j_end && !any; ++j)
        for (int i = ti * kTile; i < i_end && !any; ++i) any = wanted(i, j);
      if (!any) continue;
      // Highest first: a triangle cannot lift the tip above its highest vertex, so stop early.
      local.assign(items.begin() + start[tile], items.begin() + start[tile + 1]);
      for (int j = tj * kTile; j < j_end; ++j) {
        const double py = tip.y(j);
        for (int i = ti * kTile; i < i_end; ++i) {
          if (!wanted(i, j)) continue;
          const double px = tip.x(i);
          double best = kNone;
          for (const int id : local) {
            const Triangle& t = tris[id];
            if (t.zmax <= best) break;
            if (px < t.xmin - r || px > t.xmax + r || py < t.ymin - r || py > t.ymax + r) continue;
            best = std::max(best, contact(t, px, py, r, ball));
          }
          tip.z[static_cast<std::size_t>(i) + static_cast<std::size_t>(tip.nx) * j] =
              best == kNone ? HeightMap::empty : std::max(best, HeightMap::empty);
        }
      }
    }
  });
}

namespace simulation_detail {

namespace {

// The disc as rows: out(i, j) is the extreme over d in [-w, w] of the row j + d's extreme over
// [i - half(d), i + half(d)]. Each input row's window extremes grow by one node a time
// (the window of half-width k is the union of the windows of half-width k - 1 at i - 1 and
// i + 1), and each is combined into the output rows that take it: about 3 w operations per node
// instead of a sliding window per output row and d. Output rows are split in blocks, each
// reading the input rows within w of it, so that no two threads write one row.
template <bool Maximum>
void disc_rows(const std::vector<double>& in, int nx, int ny, const std::vector<int>& half, std::vector<double>& out) {
  const int w = static_cast<int>(half.size()) - 1;
  const auto pick = [](double a, double b) { return Maximum ? (a > b ? a : b) : (a < b ? a : b); };
  const int max_half = w < 0 ? 0 : *std::max_element(half.begin(), half.end());
  // for each half-width k, the offsets d >= 0 whose row takes it
  std::vector<std::vector<int>> takes(static_cast<std::size_t>(max_half) + 1);
  for (int d = 0; d <= w; ++d) takes[half[d]].push_back(d);
  const int block = std::max(32, (ny + 7) / 8);
  const int blocks = (ny + block - 1) / block;
  tbb::parallel_for(0, blocks, [&](int bk) {
    const int j0 = bk * block, j1 = std::min(ny, j0 + block);
    std::vector<double> cur(static_cast<std::size_t>(nx)), next(static_cast<std::size_t>(nx));
    for (int jj = std::max(0, j0 - w); jj < std::min(ny, j1 + w); ++jj) {
      const double* row = &in[static_cast<std::size_t>(nx) * jj];
      std::copy(row, row + nx, cur.begin());
      for (int k = 0; k <= max_half; ++k) {
        if (k == 1) {
          for (int i = 0; i < nx; ++i) {
            double v = row[i];
            if (i > 0) v = pick(v, row[i - 1]);
            if (i + 1 < nx) v = pick(v, row[i + 1]);
            next[i] = v;
          }
          cur.swap(next);
        } else if (k > 1) {
          if (nx == 1) {
            // a one-node row: every window is the node
          } else {
            next[0] = pick(cur[0], cur[1]);
            for (int i = 1; i + 1 < nx; ++i) next[i] = pick(cur[i - 1], cur[i + 1]);
            next[nx - 1] = pick(cur[nx - 2], cur[nx - 1]);
            cur.swap(next);
          }
        }
        for (const int d : takes[k])
          for (const int j : {jj - d, jj + d}) {
            if (j < j0 || j >= j1 || (d == 0 && j != jj)) continue;
            double* target = &out[static_cast<std::size_t>(nx) * j];
            for (int i = 0; i < nx; ++i) target[i] = pick(target[i], cur[i]);
            if (d == 0) break;
          }
      }
    }
  });
}

}  // namespace

void disc_filter(const std::vector<double>& in, int nx, int ny, double radius, bool round_up, bool maximum,
                 std::vector<double>& out) {
  const int w = static_cast<int>(round_up ? std::ceil(radius) : std::floor(radius + 1e-9));
  std::vector<int> half(static_cast<std::size_t>(std::max(0, w)) + 1);
  for (int d = 0; d <= w; ++d) {
    const double extent = std::sqrt(std::max(0.0, radius * radius - static_cast<double>(d) * d));
    half[d] = std::min(nx, static_cast<int>(round_up ? std::ceil(extent) : std::floor(extent + 1e-9)));
  }
  out.assign(in.size(), maximum ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity());
  if (w < 0 || nx <= 0 || ny <= 0) {
    out = in;
    return;
  }
  if (maximum)
    disc_rows<true>(in, nx, ny, half, out);
  else
    disc_rows<false>(in, nx, ny, half, out);
}

TipIndex make_tip_index(const HeightMap& tip) {
  TipIndex index;
  index.tip = &tip;
  index.bx = (tip.nx + TipIndex::block - 1) / TipIndex::block;
  index.by = (tip.ny + TipIndex::block - 1) / TipIndex::block;
  index.min.assign(static_cast<std::size_t>(index.bx) * index.by, std::numeric_limits<double>::infinity());
  for (int j = 0; j < tip.ny; ++j)
    for (int i = 0; i < tip.nx; ++i) {
      double& m = index.min[static_cast<std::size_t>(i / TipIndex::block) + static_cast<std::size_t>(index.bx) * (j / TipIndex::block)];
      m = std::min(m, tip.at(i, j));
    }
  return index;
}

bool swept_below(const TipIndex& index, const Tool& tool, double x, double y, double z) {
  const HeightMap& tip = *index.tip;
  const double r = tool.radius() + 1e-9;
  const bool ball = tool.shape == CutterShape::ball;
  const int i0 = std::max(0, static_cast<int>(std::ceil((x - r - tip.x0) / tip.spacing)));
  const int i1 = std::min(tip.nx - 1, static_cast<int>(std::floor((x + r - tip.x0) / tip.spacing)));
  const int j0 = std::max(0, static_cast<int>(std::ceil((y - r - tip.y0) / tip.spacing)));
  const int j1 = std::min(tip.ny - 1, static_cast<int>(std::floor((y + r - tip.y0) / tip.spacing)));
  constexpr int b = TipIndex::block;
  for (int bj = j0 / b; bj <= j1 / b; ++bj)
    for (int bi = i0 / b; bi <= i1 / b; ++bi) {
      if (index.min[static_cast<std::size_t>(bi) + static_cast<std::size_t>(index.bx) * bj] >= z) continue;
      for (int j = std::max(j0, bj * b); j <= std::min(j1, bj * b + b - 1); ++j) {
        const double dy = tip.y(j) - y;
        for (int i = std::max(i0, bi * b); i <= std::min(i1, bi * b + b - 1); ++i) {
          const double t = tip.at(i, j);
          if (t >= z) continue;
          const double dx = tip.x(i) - x;
          const double d2 = dx * dx + dy * dy;
          if (d2 > r * r) continue;
          const double lift = ball ? cutter_profile(tool, std::sqrt(std::min(d2, tool.radius() * tool.radius()))) : 0.0;
          if (t + lift < z) return true;
        }
      }
    }
  return false;
}

HolderEnvelope holder_envelope(const Mesh& target, const HeightMap& grid, double radius) {
  HolderEnvelope env;
  env.factor = std::max(1, static_cast<int>(std::floor(radius / (25.0 * grid.spacing))));
  const int f = env.factor;
  HeightMap& coarse = env.coarse;
  coarse.spacing = grid.spacing * f;
  coarse.x0 = grid.x0;
  coarse.y0 = grid.y0;
  coarse.nx = (grid.nx + f - 1) / f;
  coarse.ny = (grid.ny + f - 1) / f;
  std::vector<double> cell(static_cast<std::size_t>(coarse.nx) * coarse.ny, HeightMap::empty);
  const auto splat = [&](int i, int j, double z) {
    if (i < 0 || j < 0 || i >= grid.nx || j >= grid.ny) return;
    double& c = cell[static_cast<std::size_t>(i / f) + static_cast<std::size_t>(coarse.nx) * (j / f)];
    c = std::max(c, z);
  };
  // Rasterise: every fine node inside a triangle's projection, and every vertex.
  for (const Triangle& t : make_triangles(target)) {
    for (const Vec3* v : {&t.a, &t.b, &t.c})
      splat(static_cast<int>(std::lround((v->x() - grid.x0) / grid.spacing)),
            static_cast<int>(std::lround((v->y() - grid.y0) / grid.spacing)), v->z());
    if (t.n.z() < 1e-12) continue;
    const int i0 = std::max(0, static_cast<int>(std::ceil((t.xmin - grid.x0) / grid.spacing)));
    const int i1 = std::min(grid.nx - 1, static_cast<int>(std::floor((t.xmax - grid.x0) / grid.spacing)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((t.ymin - grid.y0) / grid.spacing)));
    const int j1 = std::min(grid.ny - 1, static_cast<int>(std::floor((t.ymax - grid.y0) / grid.spacing)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        if (inside_xy(t, grid.x(i), grid.y(j))) splat(i, j, plane_z(t, grid.x(i), grid.y(j)));
  }
  // Disc maximum filter, radius grown by a coarse cell diagonal so the bound is conservative.
  const double rc = radius / coarse.spacing + std::sqrt(2.0);
  disc_filter(cell, coarse.nx, coarse.ny, rc, true, true, coarse.z);
  return env;
}

}  // namespace simulation_detail

HeightMap swept_surface(const HeightMap& tip, const Tool& tool) {
  HeightMap surface = tip;
  const double rn = tool.radius() / tip.spacing;  // radius in nodes
  const int w = static_cast<int>(std::floor(rn + 1e-9));
  if (w == 0) return surface;
  if (tool.shape == CutterShape::flat) {
    simulation_detail::disc_filter(tip.z, tip.nx, tip.ny, rn, false, false, surface.z);
    return surface;
  }
  // Ball: min over the disc of tip + profile, offsets by increasing profile, pruned with a lower
  // bound of the tip heights around each tile.
  struct Offset {
    int di, dj;
    double lift;
  };
  std::vector<Offset> offsets;
  for (int dj = -w; dj <= w; ++dj)
    for (int di = -w; di <= w; ++di) {
      const double rho = std::sqrt(static_cast<double>(di * di + dj * dj)) * tip.spacing;
      if (rho <= tool.radius() + 1e-9 && (di != 0 || dj != 0)) offsets.push_back({di, dj, cutter_profile(tool, rho)});
    }
  std::sort(offsets.begin(), offsets.end(), [](const Offset& a, const Offset& b) {
    return a.lift != b.lift ? a.lift < b.lift : (a.dj != b.dj ? a.dj < b.dj : a.di < b.di);
  });
  const int tx = (tip.nx + kTile - 1) / kTile, ty = (tip.ny + kTile - 1) / kTile;
  std::vector<double> tile_min(static_cast<std::size_t>(tx) * ty, std::numeric_limits<double>::infinity());
  for (int j = 0; j < tip.ny; ++j)
    for (int i = 0; i < tip.nx; ++i) {
      double& m = tile_min[static_cast<std::size_t>(i / kTile) + static_cast<std::size_t>(tx) * (j / kTile)];
      m = std::min(m, tip.at(i, j));
    }
  const int reach = (w + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range2d<int>(0, ty, 0, tx), [&](const tbb::blocked_range2d<int>& range) {
    for (int tj = range.rows().begin(); tj != range.rows().end(); ++tj)
      for (int ti = range.cols().begin(); ti != range.cols().end(); ++ti) {
        double bound = std::numeric_limits<double>::infinity();
        for (int b = std::max(0, tj - reach); b <= std::min(ty - 1, tj + reach); ++b)
          for (int a = std::max(0, ti - reach); a <= std::min(tx - 1, ti + reach); ++a)
            bound = std::min(bound, tile_min[static_cast<std::size_t>(a) + static_cast<std::size_t>(tx) * b]);
        for (int j = tj * kTile; j < std::min(tip.ny, (tj + 1) * kTile); ++j)
          for (int i = ti * kTile; i < std::min(tip.nx, (ti + 1) * kTile); ++i) {
            double best = tip.at(i, j);
            for (const Offset& o : offsets) {
              if (o.lift + bound >= best) break;
              const int ii = i + o.di, jj = j + o.dj;
              if (ii < 0 || jj < 0 || ii >= tip.nx || jj >= tip.ny) continue;
              best = std::min(best, tip.at(ii, jj) + o.lift);
            }
            surface.z[static_cast<std::size_t>(i) + static_cast<std::size_t>(tip.nx) * j] = best;
          }
      }
  });
  return surface;
}

}  // namespace rotomill
