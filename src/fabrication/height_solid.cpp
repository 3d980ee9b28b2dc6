// SPDX-License-Identifier: GPL-3.0-or-later
// The removal solid of a step, {z_bottom <= z <= S(x, y)}, with S an adaptive triangulation of
// the height grid: a right-triangulated irregular network (RTIN, the binary triangle hierarchy of
// terrain rendering), split only where a grid point would leave its band [z_low, z_high]. Flat
// clearing, the space above the stock and the slack over waste then take a few large triangles,
// and the exact Booleans downstream handle a fraction of the faces of the full grid.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace rotomill {
namespace {

struct Point2i {
  int i = 0, j = 0;
};

Point2i midpoint(Point2i a, Point2i b) { return {(a.i + b.i) / 2, (a.j + b.j) / 2}; }

// The right-angle corner of the hierarchy triangle whose hypotenuse runs from a to b: the
// half-hypotenuse m -> a turned a quarter turn counter-clockwise about the midpoint m (in doubled
// coordinates, since m is not a grid point on the finest level).
Point2i corner(Point2i a, Point2i b) {
  return {(a.i + b.i - (a.j - b.j)) / 2, (a.j + b.j + (a.i - b.i)) / 2};
}

// Violations below this are rounding, mm.
constexpr double kRounding = 1e-9;
// A slack bound at least this large spares the scan: far above the rounding of the bound's own
// arithmetic, so the decision is the scan's, mm.
constexpr double kSlackMargin = 1e-7;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Largest jitter of a banded vertex off the middle of its band, mm: far below any tolerance of the
// milling, far above the rounding error of the Booleans' interval filters.
constexpr double kJitter = 1e-4;

// A fixed pseudo-random value in [-1, 1] for grid point p (SplitMix64 finaliser).
double unit_noise(std::size_t p) {
  std::uint64_t x = static_cast<std::uint64_t>(p) + 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  return static_cast<double>(x >> 11) * 0x1.0p-52 - 1.0;
}

std::int64_t cross(Point2i o, Point2i a, Point2i b) {
  return static_cast<std::int64_t>(a.i - o.i) * (b.j - o.j) - static_cast<std::int64_t>(a.j - o.j) * (b.i - o.i);
}

class Network {
 public:
  explicit Network(const HeightGrid& grid) : grid_(grid), n_(grid.nx - 1) {
    int levels = 0;
    while ((1 << levels) < n_) ++levels;
    // Triangles of level l have a grid point at the middle of their hypotenuse for l <= last_.
    last_ = 2 * levels - 1;
    split_.assign(grid.z.size(), 0);
  }

  // Bottom-up: whether each hierarchy triangle must split, kept at its hypotenuse midpoint
  // (shared with the neighbour across the hypotenuse) and implied by its children's, so that a
  // triangle splits whenever a descendant or its hypotenuse neighbour must: the result has no
  // T-junctions. A triangle whose split is already implied is not scanned at all. Within a level
  // the order does not matter: a flag only ever goes from 0 to 1.
  //
  // Most of the scanning went to coarse triangles over wide bands (the clearing floors, the space
  // above the stock, the sunk floors), whose points every level below had scanned already. A
  // triangle that does not split keeps a lower bound of its slack (how far its plane stays inside
  // the bands, over its points) at its hypotenuse midpoint, the smaller of the two triangles that
  // share it. The parent's plane differs from a child's by lambda * delta inside the child, with
  // delta the parent's miss at its hypotenuse midpoint and lambda in [0, 1]: when the children's
  // slack exceeds |delta| the parent cannot violate, and is not scanned. The decisions are those of
  // the full scan (the bound keeps a margin far above the rounding of its arithmetic).
  void measure() {
    slack_.assign(split_.size(), kInfinity);
    for (int level = last_; level >= 0; --level)
      for_each_triangle(level, [&](Point2i a, Point2i b) {
        const std::size_t m = index(midpoint(a, b));
        if (split_[m]) return;
        const Point2i c = corner(a, b);
        double slack = -kInfinity;
        if (level < last_) {
          const std::size_t ca = index(midpoint(c, a)), bc = index(midpoint(b, c));
          if (split_[ca] || split_[bc]) {
            split_[m] = 1;
            return;
          }
          const double delta = value(m) - 0.5 * (value(index(a)) + value(index(b)));
          slack = std::min(slack_[ca], slack_[bc]) - std::abs(delta);
        }
        if (!(slack >= kSlackMargin)) slack = scan_slack(a, b, c);
        if (slack < -kRounding) split_[m] = 1;
        else slack_[m] = std::min(slack_[m], slack);
      });
  }

  // Top-down: the coarsest conforming triangulation whose every triangle keeps its grid points in
  // their bands. Faces counter-clockwise seen from +Z; vertices are the grid points used.
  [[nodiscard]] Mesh extract() const {
    Mesh top;
    std::vector<int> vertex(grid_.z.size(), -1);
    auto vertex_of = [&](Point2i p) {
      int& v = vertex[index(p)];
      if (v < 0) {
        v = top.num_vertices();
        top.vertices.emplace_back(grid_.x0 + grid_.spacing * p.i, grid_.y0 + grid_.spacing * p.j, value(index(p)));
      }
      return v;
    };
    walk([&](Point2i a, Point2i b, int level) { return level <= last_ && split_[index(midpoint(a, b))]; },
         [&](Point2i a, Point2i b, int) {
           const Point2i c = corner(a, b);
           Face f{vertex_of(a), vertex_of(b), vertex_of(c)};
           if (cross(a, b, c) < 0) std::swap(f[1], f[2]);
           top.faces.push_back(f);
         });
    return top;
  }

 private:
  [[nodiscard]] std::size_t index(Point2i p) const {
    return static_cast<std::size_t>(p.i) + static_cast<std::size_t>(n_ + 1) * static_cast<std::size_t>(p.j);
  }
  [[nodiscard]] double low(std::size_t p) const { return grid_.z_low.empty() ? grid_.z[p] : grid_.z_low[p]; }
  // The surface passes grid points at the middle of their bands, which leaves the most room to
  // the planes between them whichever way the field curves, plus a tiny fixed jitter (below
  // kJitter and a tenth of the half band): where H is flat (the clearing planes) neighbouring
  // triangles would otherwise be coplanar, and another solid's surface crossing such a region
  // meets it in exactly collinear points, each of which costs corefinement an exact evaluation.
  [[nodiscard]] double value(std::size_t p) const {
    const double half_band = 0.5 * (high(p) - low(p));
    return 0.5 * (low(p) + high(p)) + std::min(kJitter, 0.1 * half_band) * unit_noise(p);
  }
  [[nodiscard]] double high(std::size_t p) const { return grid_.z_high.empty() ? grid_.z[p] : grid_.z_high[p]; }

  // Depth first through the hierarchy from the square's two halves: a triangle (hypotenuse a, b)
  // for which descend(a, b, level) holds is replaced by its children (b, c) and (c, a), c its
  // corner; every other one is passed to leaf(a, b, level).
  template <class Descend, class Leaf>
  void walk(Descend&& descend, Leaf&& leaf) const {
    struct Item {
      Point2i a, b;
      int level;
    };
    std::vector<Item> stack{{{n_, n_}, {0, 0}, 0}, {{0, 0}, {n_, n_}, 0}};
    while (!stack.empty()) {
      const Item item = stack.back();
      stack.pop_back();
      if (!descend(item.a, item.b, item.level)) {
        leaf(item.a, item.b, item.level);
        continue;
      }
      const Point2i c = corner(item.a, item.b);
      stack.push_back({item.b, c, item.level + 1});
      stack.push_back({c, item.a, item.level + 1});
    }
  }

  // Calls visit(a, b) for the hypotenuse (a, b) of every hierarchy triangle of a level, directly
  // (walking down from the root for every level cost more than the levels' own work). Level 2m
  // halves the squares of side n / 2^m along a diagonal (the main one where the square's indices
  // add up to an even number, the other one elsewhere); level 2m + 1 splits them into four
  // triangles about their centre, each with a side of the square as its hypotenuse. Each (a, b)
  // is ordered so that corner(a, b) is the triangle's right angle, as the walk orders it.
  template <class Visit>
  void for_each_triangle(int level, Visit&& visit) const {
    const int m = level / 2, s = n_ >> m, squares = 1 << m;
    for (int qj = 0; qj < squares; ++qj)
      for (int qi = 0; qi < squares; ++qi) {
        const int x0 = qi * s, y0 = qj * s, x1 = x0 + s, y1 = y0 + s;
        if (level % 2 == 0) {
          const Point2i p = (qi + qj) % 2 == 0 ? Point2i{x0, y0} : Point2i{x1, y0};
          const Point2i q = (qi + qj) % 2 == 0 ? Point2i{x1, y1} : Point2i{x0, y1};
          visit(q, p);
          visit(p, q);
        } else {  // counter-clockwise around the square: the centre lies to the left of each (b -> a)
          visit(Point2i{x1, y0}, Point2i{x0, y0});
          visit(Point2i{x1, y1}, Point2i{x1, y0});
          visit(Point2i{x0, y1}, Point2i{x1, y1});
          visit(Point2i{x0, y0}, Point2i{x0, y1});
        }
      }
  }

  // How far the plane through the triangle's corners stays inside the bands of the grid points in
  // it (closed triangle), the least over them; as soon as it is below -kRounding (a violation),
  // that value. Each row is scanned over the exact span where the three edge functions keep the
  // triangle's sign, not over the bounding box (twice as many points).
  [[nodiscard]] double scan_slack(Point2i a, Point2i b, Point2i c) const {
    if (cross(a, b, c) < 0) std::swap(b, c);  // counter-clockwise from here on
    const std::int64_t det = cross(a, b, c);
    const double za = value(index(a)), zb = value(index(b)), zc = value(index(c));
    const int j0 = std::min({a.j, b.j, c.j}), j1 = std::max({a.j, b.j, c.j});
    const int i_min = std::min({a.i, b.i, c.i}), i_max = std::max({a.i, b.i, c.i});
    double least = kInfinity;
    for (int j = j0; j <= j1; ++j) {
      // Edge (o, d) keeps q on its left when cross(o, d, q) = alpha * q.i + beta >= 0.
      int lo = i_min, hi = i_max;
      for (const auto& [o, d] : {std::pair{b, c}, std::pair{c, a}, std::pair{a, b}}) {
        const std::int64_t alpha = -static_cast<std::int64_t>(d.j - o.j);
        const std::int64_t beta = static_cast<std::int64_t>(d.i - o.i) * (j - o.j) - alpha * o.i;
        if (alpha > 0) lo = std::max<std::int64_t>(lo, ceil_div(-beta, alpha));
        else if (alpha < 0) hi = std::min<std::int64_t>(hi, floor_div(beta, -alpha));
        else if (beta < 0) hi = lo - 1;
      }
      for (int i = lo; i <= hi; ++i) {
        const Point2i q{i, j};
        const std::int64_t wa = cross(b, c, q), wb = cross(c, a, q), wc = det - wa - wb;
        const double s = (static_cast<double>(wa) * za + static_cast<double>(wb) * zb + static_cast<double>(wc) * zc) /
                         static_cast<double>(det);
        const std::size_t p = index(q);
        least = std::min({least, s - low(p), high(p) - s});
        if (least < -kRounding) return least;
      }
    }
    return least;
  }

  static std::int64_t floor_div(std::int64_t x, std::int64_t y) {  // y > 0
    return x >= 0 ? x / y : -((-x + y - 1) / y);
  }
  static std::int64_t ceil_div(std::int64_t x, std::int64_t y) { return -floor_div(-x, y); }

  const HeightGrid& grid_;
  int n_;
  int last_ = 0;
  std::vector<char> split_;  // per grid point: the triangles whose hypotenuse it halves must split
  std::vector<double> slack_;  // per grid point: a lower bound of those triangles' slack, when they do not split
};

// S at every grid point, from the triangles of the top surface (vertices on grid points).
HeightGrid sample_surface(const HeightGrid& grid, const Mesh& top) {
  HeightGrid out{grid.x0, grid.y0, grid.spacing, grid.nx, grid.ny, grid.z, {}, {}};
  auto to_grid = [&](const Vec3& p) {
    return Point2i{static_cast<int>(std::lround((p.x() - grid.x0) / grid.spacing)),
                   static_cast<int>(std::lround((p.y() - grid.y0) / grid.spacing))};
  };
  for (const Face& f : top.faces) {
    const Point2i a = to_grid(top.vertices[f[0]]), b = to_grid(top.vertices[f[1]]), c = to_grid(top.vertices[f[2]]);
    const std::int64_t det = cross(a, b, c);
    for (int j = std::min({a.j, b.j, c.j}); j <= std::max({a.j, b.j, c.j}); ++j)
      for (int i = std::min({a.i, b.i, c.i}); i <= std::max({a.i, b.i, c.i}); ++i) {
        const Point2i q{i, j};
        const std::int64_t wa = cross(b, c, q), wb = cross(c, a, q), wc = cross(a, b, q);
        if (wa < 0 || wb < 0 || wc < 0) continue;  // faces are counter-clockwise: det > 0
        out.z[static_cast<std::size_t>(i) + static_cast<std::size_t>(grid.nx) * j] =
            (static_cast<double>(wa) * top.vertices[f[0]].z() + static_cast<double>(wb) * top.vertices[f[1]].z() +
             static_cast<double>(wc) * top.vertices[f[2]].z()) /
            static_cast<double>(det);
      }
  }
  return out;
}

}  // namespace

HeightSolid height_grid_solid(const HeightGrid& grid, double z_bottom) {
  const std::size_t count = static_cast<std::size_t>(grid.nx) * static_cast<std::size_t>(grid.ny);
  const int n = grid.nx - 1;
  if (grid.nx != grid.ny || n < 2 || (n & (n - 1)) != 0 || grid.z.size() != count ||
      (!grid.z_low.empty() && grid.z_low.size() != count) || (!grid.z_high.empty() && grid.z_high.size() != count))
    throw Error("height_grid_solid: the grid must be square with 2^k + 1 points a side and bands of its size");
  for (std::size_t p = 0; p < count; ++p) {
    const double lo = grid.z_low.empty() ? grid.z[p] : grid.z_low[p];
    const double hi = grid.z_high.empty() ? grid.z[p] : grid.z_high[p];
    if (!(lo > z_bottom)) throw Error("height_grid_solid: the height field reaches the bottom of the solid");
    if (!(lo <= grid.z[p] && grid.z[p] <= hi)) throw Error("height_grid_solid: a height lies outside its band");
  }
  Network network(grid);
  network.measure();
  HeightSolid out;
  Mesh& solid = out.solid;
  solid = network.extract();
  out.surface = sample_surface(grid, solid);

  // Walls and bottom: the used grid points of the square's border, counter-clockwise seen from
  // above, each dropped to z_bottom; the bottom is a fan about the square's centre.
  std::vector<int> at_border(count, -1);
  for (int v = 0; v < solid.num_vertices(); ++v) {
    const int i = static_cast<int>(std::lround((solid.vertices[v].x() - grid.x0) / grid.spacing));
    const int j = static_cast<int>(std::lround((solid.vertices[v].y() - grid.y0) / grid.spacing));
    if (i == 0 || j == 0 || i == n || j == n) at_border[static_cast<std::size_t>(i) + static_cast<std::size_t>(grid.nx) * j] = v;
  }
  std::vector<int> ring;
  auto take = [&](int i, int j) {
    const int v = at_border[static_cast<std::size_t>(i) + static_cast<std::size_t>(grid.nx) * j];
    if (v >= 0) ring.push_back(v);
  };
  for (int i = 0; i < n; ++i) take(i, 0);
  for (int j = 0; j < n; ++j) take(n, j);
  for (int i = n; i > 0; --i) take(i, n);
  for (int j = n; j > 0; --j) take(0, j);
  const int base = solid.num_vertices();
  for (int v : ring) solid.vertices.emplace_back(solid.vertices[v].x(), solid.vertices[v].y(), z_bottom);
  const int centre = solid.num_vertices();
  solid.vertices.emplace_back(grid.x0 + 0.5 * grid.spacing * n, grid.y0 + 0.5 * grid.spacing * n, z_bottom);
  const int r = static_cast<int>(ring.size());
  for (int k = 0; k < r; ++k) {
    const int ta = ring[k], tb = ring[(k + 1) % r];
    const int ba = base + k, bb = base + (k + 1) % r;
    solid.faces.push_back({ta, ba, bb});
    solid.faces.push_back({ta, bb, tb});
    solid.faces.push_back({centre, bb, ba});
  }
  return out;
}

}  // namespace rotomill
