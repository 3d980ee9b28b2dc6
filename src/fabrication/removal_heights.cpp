// SPDX-License-Identifier: GPL-3.0-or-later
// The removal height field of a step (paper 3.5.1, Fig. 10b): tilted-wall cones from the step's
// chart floors and the clearance envelope of the whole part, on a regular grid.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace rotomill {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Grid {
  double x0, y0, h;
  int nx, ny;
  [[nodiscard]] double x(int i) const { return x0 + h * i; }
  [[nodiscard]] double y(int j) const { return y0 + h * j; }
  [[nodiscard]] std::size_t index(int i, int j) const { return static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j; }
  // Grid index range [lo, hi] covering [a, b] along one axis, clamped to the grid.
  [[nodiscard]] std::pair<int, int> range_x(double a, double b) const { return range(a, b, x0, nx); }
  [[nodiscard]] std::pair<int, int> range_y(double a, double b) const { return range(a, b, y0, ny); }

 private:
  [[nodiscard]] std::pair<int, int> range(double a, double b, double origin, int n) const {
    const int lo = std::max(0, static_cast<int>(std::ceil((a - origin) / h - 1e-9)));
    const int hi = std::min(n - 1, static_cast<int>(std::floor((b - origin) / h + 1e-9)));
    return {lo, hi};
  }
};

// Distance in the plane from p to the segment ab.
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Distance in the plane from p to the triangle abc (0 inside), any orientation or degeneracy.
double triangle_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const Eigen::Vector2d& c) {
  const double area = cross2(b - a, c - a);
  if (area != 0.0) {
    const double s = area > 0.0 ? 1.0 : -1.0;
    if (s * cross2(b - a, p - a) >= 0.0 && s * cross2(c - b, p - b) >= 0.0 && s * cross2(a - c, p - c) >= 0.0) return 0.0;
  }
  return std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

// Highest point of the chart floors at each grid point they cover (their upper envelope, so a part
// of a chart hidden under another part of it never lowers the floor); -inf elsewhere.
std::vector<double> floor_envelope(const Mesh& part, const std::vector<int>& floor_faces, const Grid& grid) {
  std::vector<double> top(static_cast<std::size_t>(grid.nx) * grid.ny, -kInfinity);
  for (int f : floor_faces) {
    const Vec3& a = part.vertices[part.faces[f][0]];
    const Vec3& b = part.vertices[part.faces[f][1]];
    const Vec3& c = part.vertices[part.faces[f][2]];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-14) continue;  // seen edge-on from +Z: the boundary samples cover it
    const auto [i0, i1] = grid.range_x(std::min({a.x(), b.x(), c.x()}), std::max({a.x(), b.x(), c.x()}));
    const auto [j0, j1] = grid.range_y(std::min({a.y(), b.y(), c.y()}), std::max({a.y(), b.y(), c.y()}));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double px = grid.x(i), py = grid.y(j);
        // Barycentric coordinates in the plane; a small tolerance closes the cracks between faces.
        const double wa = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double wb = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        double& z = top[grid.index(i, j)];
        z = std::max(z, wa * a.z() + wb * b.z() + wc * c.z());
      }
  }
  return top;
}

// Edges of the floor faces that no other floor face shares: the chart borders.
std::vector<std::pair<int, int>> floor_border(const Mesh& part, const std::vector<int>& floor_faces) {
  std::map<std::pair<int, int>, int> count;
  for (int f : floor_faces)
    for (int k = 0; k < 3; ++k) {
      const int u = part.faces[f][k], v = part.faces[f][(k + 1) % 3];
      ++count[{std::min(u, v), std::max(u, v)}];
    }
  std::vector<std::pair<int, int>> border;
  for (const auto& [edge, n] : count)
    if (n == 1) border.push_back(edge);
  return border;
}

// Lower envelope of the cones z >= h_s + rise * |p - s| over the sources s: every grid point keeps
// the source that gives it the lowest height, and sources spread by raster sweeps (a vector
// distance transform, so distances stay Euclidean up to rare sub-cell errors, which only raise H).
void spread_cones(const Grid& grid, double rise, std::vector<double>& height, std::vector<Vec3>& source) {
  auto relax = [&](int i, int j, int di, int dj) {
    const int ni = i + di, nj = j + dj;
    if (ni < 0 || nj < 0 || ni >= grid.nx || nj >= grid.ny) return;
    const std::size_t n = grid.index(ni, nj);
    if (height[n] == kInfinity) return;
    const Vec3& s = source[n];
    const double candidate = s.z() + rise * std::hypot(grid.x(i) - s.x(), grid.y(j) - s.y());
    const std::size_t p = grid.index(i, j);
    if (candidate < height[p]) {
      height[p] = candidate;
      source[p] = s;
    }
  };
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (int j = 0; j < grid.ny; ++j) {
      for (int i = 0; i < grid.nx; ++i) {
        relax(i, j, -1, 0);
        relax(i, j, -1, -1);
        relax(i, j, 0, -1);
        relax(i, j, 1, -1);
      }
      for (int i = grid.nx - 1; i >= 0; --i) relax(i, j, 1, 0);
    }
    for (int j = grid.ny - 1; j >= 0; --j) {
      for (int i = grid.nx - 1; i >= 0; --i) {
        relax(i, j, 1, 0);
        relax(i, j, 1, 1);
        relax(i, j, 0, 1);
        relax(i, j, -1, 1);
      }
      for (int i = 0; i < grid.nx; ++i) relax(i, j, -1, 0);
    }
  }
}

// The clearance envelope: at each grid point, `clearance` above the highest vertex of every part
// face passing within `clearance` of it (conservative: a whole face's top counts); -inf where no
// face is near.
std::vector<double> clearance_envelope(const Mesh& part, const Grid& grid, double clearance) {
  std::vector<double> top(static_cast<std::size_t>(grid.nx) * grid.ny, -kInfinity);
  for (const Face& t : part.faces) {
    const Vec3& a = part.vertices[t[0]];
    const Vec3& b = part.vertices[t[1]];
    const Vec3& c = part.vertices[t[2]];
    const double zmax = std::max({a.z(), b.z(), c.z()}) + clearance;
    const Eigen::Vector2d a2(a.x(), a.y()), b2(b.x(), b.y()), c2(c.x(), c.y());
    const auto [i0, i1] = grid.range_x(std::min({a.x(), b.x(), c.x()}) - clearance, std::max({a.x(), b.x(), c.x()}) + clearance);
    const auto [j0, j1] = grid.range_y(std::min({a.y(), b.y(), c.y()}) - clearance, std::max({a.y(), b.y(), c.y()}) + clearance);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        double& z = top[grid.index(i, j)];
        if (zmax <= z) continue;
        if (triangle_distance({grid.x(i), grid.y(j)}, a2, b2, c2) <= clearance) z = zmax;
      }
  }
  return top;
}

}  // namespace

double HeightGrid::height(double x, double y) const {
  const double u = std::clamp((x - x0) / spacing, 0.0, static_cast<double>(nx - 1));
  const double v = std::clamp((y - y0) / spacing, 0.0, static_cast<double>(ny - 1));
  const int i = std::min(static_cast<int>(u), nx - 2);
  const int j = std::min(static_cast<int>(v), ny - 2);
  const double fu = u - i, fv = v - j;
  const double z00 = at(i, j), z10 = at(i + 1, j), z01 = at(i, j + 1), z11 = at(i + 1, j + 1);
  // The two triangles of a cell share the (i, j)-(i+1, j+1) diagonal.
  if (fu >= fv) return z00 + fu * (z10 - z00) + fv * (z11 - z10);
  return z00 + fv * (z01 - z00) + fu * (z11 - z01);
}

HeightGrid removal_heights(const Mesh& part, const std::vector<int>& floor_faces, const std::vector<int>& protected_faces,
                           const RemovalDomain& domain, const FabricationOptions& options) {
  if (!(options.grid_spacing > 0.0) || !(options.clearance > 0.0) || !(options.wall_angle_deg >= 1.0 && options.wall_angle_deg <= 80.0))
    throw InputError("fabrication options: grid spacing and clearance must be positive and the wall angle in [1, 80] degrees");
  if (!(domain.x_max > domain.x_min && domain.y_max > domain.y_min && domain.z_top > domain.z_bottom))
    throw Error("removal_heights: empty domain");
  const double h = options.grid_spacing;
  // The grid starts a fraction of a cell off the domain corner, so that its points avoid the
  // round coordinates of the stock's vertices (coincidences slow corefinement down).
  Grid grid{domain.x_min - 0.3819 * h, domain.y_min - 0.2361 * h, h, static_cast<int>(std::ceil((domain.x_max - domain.x_min) / h)) + 2,
            static_cast<int>(std::ceil((domain.y_max - domain.y_min) / h)) + 2};
  const std::size_t count = static_cast<std::size_t>(grid.nx) * grid.ny;
  // Height rise per unit of horizontal distance of a wall leaning wall_angle from the vertical.
  const double rise = 1.0 / std::tan(options.wall_angle_deg * M_PI / 180.0);

  // Cone apexes: the floor itself, slightly inside the part, and samples along the chart borders.
  std::vector<double> cone(count, kInfinity);
  std::vector<Vec3> source(count, Vec3::Zero());
  const std::vector<double> floor = floor_envelope(part, floor_faces, grid);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t p = grid.index(i, j);
      if (floor[p] == -kInfinity) continue;
      cone[p] = floor[p] - options.floor_offset;
      source[p] = Vec3(grid.x(i), grid.y(j), cone[p]);
    }
  for (const auto& [u, v] : floor_border(part, floor_faces)) {
    const Vec3& a = part.vertices[u];
    const Vec3& b = part.vertices[v];
    const int samples = 1 + static_cast<int>(std::ceil((b - a).head<2>().norm() / (h / 3.0)));
    for (int s = 0; s <= samples; ++s) {
      const Vec3 q = a + (b - a) * (static_cast<double>(s) / samples);
      const auto [i0, i1] = grid.range_x(q.x() - 1.5 * h, q.x() + 1.5 * h);
      const auto [j0, j1] = grid.range_y(q.y() - 1.5 * h, q.y() + 1.5 * h);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const std::size_t p = grid.index(i, j);
          const double candidate = q.z() + rise * std::hypot(grid.x(i) - q.x(), grid.y(j) - q.y());
          if (candidate < cone[p]) {
            cone[p] = candidate;
            source[p] = q;
          }
        }
    }
  }
  spread_cones(grid, rise, cone, source);

  const std::vector<double> clear = clearance_envelope(part, grid, options.clearance);
  const std::vector<double> cover = floor_envelope(part, protected_faces, grid);
  HeightGrid out{grid.x0, grid.y0, h, grid.nx, grid.ny, std::vector<double>(count)};
  const double lowest = domain.z_bottom + std::max(1.0, h);  // keeps the solid's top above its bottom
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t p = grid.index(i, j);
      const double x = grid.x(i);
      const bool clearing = x >= domain.clear_x_min && x <= domain.clear_x_max;
      const double cleared = clearing ? std::max(clear[p], domain.clear_floor) : domain.z_top;
      const double covered = cover[p] == -kInfinity ? -kInfinity : cover[p] + options.protect_offset;
      out.z[p] = std::clamp(std::max(std::min(cone[p], cleared), covered), lowest, domain.z_top);
    }
  return out;
}

Mesh height_grid_solid(const HeightGrid& grid, double z_bottom, double z_top) {
  if (grid.nx < 2 || grid.ny < 2 || grid.z.size() != static_cast<std::size_t>(grid.nx) * grid.ny)
    throw Error("height_grid_solid: malformed grid");
  // Columns kept: all between the first and last column that dips below z_top (one more each side)
  // plus the two outermost; the flat columns between are merged into single wide cells.
  int first = grid.nx, last = -1;
  for (int i = 0; i < grid.nx; ++i)
    for (int j = 0; j < grid.ny; ++j)
      if (grid.at(i, j) < z_top) {
        first = std::min(first, i);
        last = std::max(last, i);
        break;
      }
  std::vector<int> columns{0};
  if (last >= 0)
    for (int i = std::max(1, first - 1); i <= std::min(grid.nx - 2, last + 1); ++i) columns.push_back(i);
  columns.push_back(grid.nx - 1);
  const int m = static_cast<int>(columns.size());
  const int ny = grid.ny;

  Mesh solid;
  solid.vertices.reserve(static_cast<std::size_t>(m) * ny + 2 * (m + ny) + 1);
  for (int j = 0; j < ny; ++j)
    for (int c = 0; c < m; ++c) {
      const double z = grid.at(columns[c], j);
      if (!(z > z_bottom)) throw Error("height_grid_solid: the height field reaches the bottom of the solid");
      solid.vertices.emplace_back(grid.x0 + grid.spacing * columns[c], grid.y0 + grid.spacing * j, z);
    }
  auto top = [m](int c, int j) { return c + m * j; };
  for (int j = 0; j + 1 < ny; ++j)
    for (int c = 0; c + 1 < m; ++c) {
      const int v00 = top(c, j), v10 = top(c + 1, j), v01 = top(c, j + 1), v11 = top(c + 1, j + 1);
      solid.faces.push_back({v00, v10, v11});
      solid.faces.push_back({v00, v11, v01});
    }
  // The border of the top, counter-clockwise seen from above.
  std::vector<int> ring;
  for (int c = 0; c < m - 1; ++c) ring.push_back(top(c, 0));
  for (int j = 0; j < ny - 1; ++j) ring.push_back(top(m - 1, j));
  for (int c = m - 1; c > 0; --c) ring.push_back(top(c, ny - 1));
  for (int j = ny - 1; j > 0; --j) ring.push_back(top(0, j));
  const int base = solid.num_vertices();
  for (int v : ring) solid.vertices.emplace_back(solid.vertices[v].x(), solid.vertices[v].y(), z_bottom);
  const int centre = solid.num_vertices();
  solid.vertices.emplace_back(grid.x0 + 0.5 * grid.spacing * (grid.nx - 1), grid.y0 + 0.5 * grid.spacing * (ny - 1), z_bottom);
  const int r = static_cast<int>(ring.size());
  for (int k = 0; k < r; ++k) {
    const int ta = ring[k], tb = ring[(k + 1) % r];
    const int ba = base + k, bb = base + (k + 1) % r;
    solid.faces.push_back({ta, ba, bb});
    solid.faces.push_back({ta, bb, tb});
    solid.faces.push_back({centre, bb, ba});
  }
  return solid;
}

}  // namespace rotomill
