// SPDX-License-Identifier: GPL-3.0-or-later
// The removal height field of a step (paper 3.5.1, Fig. 10b): tilted-wall cones from the step's
// chart floors, the cover over other charts and the ball-offset clearance of the whole part, on a
// square grid, with the bands within which the removal solid may follow it.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/simulation.h"  // the ball drop-cutter gives the clearance offset

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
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

// The grid points within a cell of some face's footprint (bounding box), 1 each.
std::vector<std::uint8_t> near_faces(const Mesh& part, const std::vector<int>& faces, const Grid& grid) {
  std::vector<std::uint8_t> near(static_cast<std::size_t>(grid.nx) * grid.ny, 0);
  const double h = grid.h;
  for (int f : faces) {
    const Vec3& a = part.vertices[part.faces[f][0]];
    const Vec3& b = part.vertices[part.faces[f][1]];
    const Vec3& c = part.vertices[part.faces[f][2]];
    const auto [i0, i1] = grid.range_x(std::min({a.x(), b.x(), c.x()}) - h, std::max({a.x(), b.x(), c.x()}) + h);
    const auto [j0, j1] = grid.range_y(std::min({a.y(), b.y(), c.y()}) - h, std::max({a.y(), b.y(), c.y()}) + h);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) near[grid.index(i, j)] = 1;
  }
  return near;
}

// The removal surface is interpolated between grid points, so the cover at the points alone
// lets it cut through a steep protected face whose footprint holds no grid point. Each grid
// point within a cell of a protected face's footprint, and not within a cell of the step's own
// faces (whose reach must not shrink), is raised to the most the face reaches over the four cells
// around the point: at most its highest corner, at most its plane's highest value over those cells.
void cover_between_points(const Mesh& part, const std::vector<int>& protected_faces, const Grid& grid,
                          const std::vector<std::uint8_t>& near_own, std::vector<double>& cover) {
  const double h = grid.h;
  for (int f : protected_faces) {
    const Vec3& a = part.vertices[part.faces[f][0]];
    const Vec3& b = part.vertices[part.faces[f][1]];
    const Vec3& c = part.vertices[part.faces[f][2]];
    const Vec3 n = (b - a).cross(c - a);
    const double top = std::max({a.z(), b.z(), c.z()});
    // The plane z = z0 + gx x + gy y, where it is one (a face seen edge-on has none).
    const bool plane = std::abs(n.z()) > 1e-12 * n.norm();
    const double gx = plane ? -n.x() / n.z() : 0.0, gy = plane ? -n.y() / n.z() : 0.0;
    const auto [i0, i1] = grid.range_x(std::min({a.x(), b.x(), c.x()}) - h, std::max({a.x(), b.x(), c.x()}) + h);
    const auto [j0, j1] = grid.range_y(std::min({a.y(), b.y(), c.y()}) - h, std::max({a.y(), b.y(), c.y()}) + h);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const std::size_t p = grid.index(i, j);
        if (near_own[p]) continue;
        double z = top;
        if (plane) z = std::min(z, a.z() + gx * (grid.x(i) - a.x()) + gy * (grid.y(j) - a.y()) + (std::abs(gx) + std::abs(gy)) * h);
        cover[p] = std::max(cover[p], z);
      }
  }
}

// Edges of the floor faces that no other floor face shares: the chart borders, in ascending order.
std::vector<std::pair<int, int>> floor_border(const Mesh& part, const std::vector<int>& floor_faces) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * floor_faces.size());
  for (int f : floor_faces)
    for (int k = 0; k < 3; ++k) {
      const int u = part.faces[f][k], v = part.faces[f][(k + 1) % 3];
      edges.emplace_back(std::min(u, v), std::max(u, v));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::pair<int, int>> border;
  for (std::size_t a = 0; a < edges.size();) {
    std::size_t b = a + 1;
    while (b < edges.size() && edges[b] == edges[a]) ++b;
    if (b - a == 1) border.push_back(edges[a]);
    a = b;
  }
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
    const double dx = grid.x(i) - s.x(), dy = grid.y(j) - s.y();
    const double candidate = s.z() + rise * std::sqrt(dx * dx + dy * dy);  // not hypot: 16M calls a step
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

// The clearance envelope: at each grid point, the height of the centre of a ball of radius
// `clearance` dropped onto the part (a ball-end drop-cutter), so that the removal region keeps
// exactly `clearance` from the part in space; -inf where no face is near. It is the smooth offset
// surface of the part, which the adaptive removal solid takes with few triangles, and offsets of
// different radii never cross.
std::vector<double> clearance_envelope(const Mesh& part, const Grid& grid, double clearance, const std::vector<char>& wanted) {
  HeightMap tip;
  tip.x0 = grid.x0;
  tip.y0 = grid.y0;
  tip.spacing = grid.h;
  tip.nx = grid.nx;
  tip.ny = grid.ny;
  tip.z.assign(static_cast<std::size_t>(grid.nx) * grid.ny, HeightMap::empty);
  Tool ball;
  ball.shape = CutterShape::ball;
  ball.diameter = 2.0 * clearance;
  drop_cutter(part, ball, tip, &wanted);
  std::vector<double> centre(tip.z.size(), -kInfinity);
  for (std::size_t p = 0; p < tip.z.size(); ++p)
    if (!wanted[p]) centre[p] = kInfinity;
    else if (tip.z[p] > HeightMap::empty) centre[p] = tip.z[p] + clearance;
  return centre;
}

// At every grid point where `floor` is set, the highest surface of the part strictly below it (the
// far side of the material under the floor); -inf where there is none.
std::vector<double> surface_below(const Mesh& part, const Grid& grid, const std::vector<double>& floor) {
  std::vector<double> below(floor.size(), -kInfinity);
  for (const Face& t : part.faces) {
    const Vec3& a = part.vertices[t[0]];
    const Vec3& b = part.vertices[t[1]];
    const Vec3& c = part.vertices[t[2]];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-14) continue;
    const auto [i0, i1] = grid.range_x(std::min({a.x(), b.x(), c.x()}), std::max({a.x(), b.x(), c.x()}));
    const auto [j0, j1] = grid.range_y(std::min({a.y(), b.y(), c.y()}), std::max({a.y(), b.y(), c.y()}));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const std::size_t p = grid.index(i, j);
        if (floor[p] == -kInfinity) continue;
        const double px = grid.x(i), py = grid.y(j);
        const double wa = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double wb = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        const double z = wa * a.z() + wb * b.z() + wc * c.z();
        if (z < floor[p] - 1e-6) below[p] = std::max(below[p], z);
      }
  }
  return below;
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

RemovalField removal_field(const Mesh& part, const std::vector<int>& floor_faces, const std::vector<int>& protected_faces,
                           const RemovalDomain& domain, const FabricationOptions& options, const Mesh* stock) {
  if (!(options.grid_spacing > 0.0) || !(options.clearance > 0.0) || !(options.wall_angle_deg >= 1.0 && options.wall_angle_deg <= 80.0))
    throw InputError("fabrication options: grid spacing and clearance must be positive and the wall angle in [1, 80] degrees");
  if (!(options.surface_tolerance >= 0.0) || !(options.clearance_tolerance >= 0.0) || !(options.floor_sink >= 0.0) ||
      !(options.floor_sink_slope >= 0.0) ||
      !(options.clearance_step >= 0.0) || !(domain.clearance_extra >= 0.0))
    throw InputError("fabrication options: the tolerances, the floor sink and the clearance step must not be negative");
  if (!(domain.x_max > domain.x_min && domain.y_max > domain.y_min && domain.z_top > domain.z_bottom))
    throw Error("removal_heights: empty domain");
  const double h = options.grid_spacing;
  // A square grid of 2^k + 1 points a side (what the adaptive removal solid needs), centred on the
  // domain, shifted by the domain's phase.
  const double extent = std::max(domain.x_max - domain.x_min, domain.y_max - domain.y_min);
  int cells = 2;
  while (cells * h < extent + 2.0 * h) cells *= 2;
  // Each step keeps about ten arrays of the grid in memory while its solid is built, and two
  // steps are built at once: 2049 points a side (about 0.4 GB a step) is the most allowed.
  constexpr int kMaxCells = 2048;
  if (cells > kMaxCells) {
    std::ostringstream msg;
    msg << "the fabrication grid of " << h << " mm would need " << cells + 1 << " x " << cells + 1
        << " points per step for this stock; use --fabrication-grid "
        << std::ceil(extent / (kMaxCells - 2) * 1e4) / 1e4 << " or more";
    throw UsageError(msg.str());
  }
  const double half = 0.5 * cells * h;
  Grid grid{0.5 * (domain.x_min + domain.x_max) - half - domain.phase_x * h, 0.5 * (domain.y_min + domain.y_max) - half - domain.phase_y * h, h,
            cells + 1, cells + 1};
  const std::size_t count = static_cast<std::size_t>(grid.nx) * grid.ny;
  // Height rise per unit of horizontal distance of a wall leaning wall_angle from the vertical.
  const double rise = 1.0 / std::tan(options.wall_angle_deg * M_PI / 180.0);

  // Cone apexes: the floor itself, slightly inside the part, and samples along the chart borders.
  std::vector<double> cone(count, kInfinity);
  std::vector<Vec3> source(count, Vec3::Zero());
  std::vector<double> floor = floor_envelope(part, floor_faces, grid);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t p = grid.index(i, j);
      if (floor[p] == -kInfinity) continue;
      cone[p] = floor[p] - options.floor_offset;
      source[p] = Vec3(grid.x(i), grid.y(j), cone[p]);
    }
  // And the distance to the border samples, spread the same way (a cone of slope 1 from z = 0).
  std::vector<double> border(count, kInfinity);
  std::vector<Vec3> border_source(count, Vec3::Zero());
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
          const double d = std::hypot(grid.x(i) - q.x(), grid.y(j) - q.y());
          const double candidate = q.z() + rise * d;
          if (candidate < cone[p]) {
            cone[p] = candidate;
            source[p] = q;
          }
          if (d < border[p]) {
            border[p] = d;
            border_source[p] = Vec3(q.x(), q.y(), 0.0);
          }
        }
    }
  }
  spread_cones(grid, rise, cone, source);
  spread_cones(grid, 1.0, border, border_source);

  RemovalField field;
  field.under = surface_below(part, grid, floor);
  field.cover = floor_envelope(part, protected_faces, grid);
  // Where the stock is, with a cell's margin: above it any height removes the same (nothing).
  std::vector<double>& ceiling = field.ceiling;
  if (stock) {
    ceiling.assign(count, -kInfinity);
    std::vector<int> all(stock->num_faces());
    for (int f = 0; f < stock->num_faces(); ++f) all[f] = f;
    const std::vector<double> stock_top = floor_envelope(*stock, all, grid);
    // The highest of the 3 x 3 grid points around, as two passes of three.
    std::vector<double> across(count, -kInfinity);
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i) {
        double& c = across[grid.index(i, j)];
        for (int ni = std::max(0, i - 1); ni <= std::min(grid.nx - 1, i + 1); ++ni) c = std::max(c, stock_top[grid.index(ni, j)]);
      }
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i) {
        double& c = ceiling[grid.index(i, j)];
        for (int nj = std::max(0, j - 1); nj <= std::min(grid.ny - 1, j + 1); ++nj) c = std::max(c, across[grid.index(i, nj)]);
      }
  }

  const double lowest = domain.z_bottom + std::max(1.0, h);
  field.walls = HeightGrid{grid.x0, grid.y0, h, grid.nx, grid.ny, std::vector<double>(count), {}, {}};
  for (std::size_t p = 0; p < count; ++p) {
    const double covered = field.cover[p] == -kInfinity ? -kInfinity : field.cover[p] + options.protect_offset;
    field.walls.z[p] = std::clamp(std::max(cone[p], covered), lowest, domain.z_top);
  }
  field.cone = std::move(cone);
  field.floor = std::move(floor);
  field.border_distance = std::move(border);
  return field;
}

void cover_between_grid_points(RemovalField& field, const Mesh& part, const std::vector<int>& own_faces,
                               const std::vector<int>& faces) {
  const HeightGrid& w = field.walls;
  const Grid grid{w.x0, w.y0, w.spacing, w.nx, w.ny};
  cover_between_points(part, faces, grid, near_faces(part, own_faces, grid), field.cover);
}

HeightGrid removal_heights(const RemovalField& field, const Mesh& part, const RemovalDomain& domain,
                           const FabricationOptions& options) {
  if (!(domain.clearance_extra >= 0.0)) throw InputError("fabrication: the extra clearance must not be negative");
  const HeightGrid& w = field.walls;
  const Grid grid{w.x0, w.y0, w.spacing, w.nx, w.ny};
  const double h = w.spacing;
  const std::size_t count = w.z.size();
  const std::vector<double>& cone = field.cone;
  const std::vector<double>& cover = field.cover;
  const std::vector<double>& floor = field.floor;
  const std::vector<double>& under = field.under;
  const std::vector<double>& ceiling = field.ceiling;
  const bool stock = !ceiling.empty();
  // The clearance decides H only where it lies below the walls and above the cover. A ball resting
  // on the part has its centre at least its radius above the highest surface of its column, which
  // is at least the step's own floor and the cover there: where the walls are no higher than that
  // (over the step's own chart floors, for one), or no higher than the clearing floor or the cover,
  // or outside the columns the step clears, the clearance cannot decide. The ball is dropped only
  // onto the other columns; the rest keep +inf (no clearance), which gives the same H and bands.
  const double radius = options.clearance + domain.clearance_extra;
  std::vector<char> wanted(count, 0);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t p = grid.index(i, j);
      const double x = grid.x(i);
      const double highest_surface = std::max(floor[p], cover[p]);  // a lower bound; -inf where neither
      const double covered = cover[p] == -kInfinity ? -kInfinity : cover[p] + options.protect_offset;
      wanted[p] = x >= domain.clear_x_min && x <= domain.clear_x_max && cone[p] > domain.clear_floor &&
                  cone[p] > highest_surface + radius && cone[p] > covered;
    }
  const std::vector<double> clear = clearance_envelope(part, grid, radius, wanted);
  HeightGrid out{grid.x0, grid.y0, h, grid.nx, grid.ny, std::vector<double>(count), std::vector<double>(count), std::vector<double>(count)};
  const double lowest = domain.z_bottom + std::max(1.0, h);  // keeps the solid's top above its bottom
  // A surface above the stock stays this far above it, so that the two never touch.
  const double above_stock = std::max(options.floor_offset, 2.0 * options.surface_tolerance);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t p = grid.index(i, j);
      const double x = grid.x(i);
      const bool clearing = x >= domain.clear_x_min && x <= domain.clear_x_max;
      const double cleared = clearing ? std::max(clear[p], domain.clear_floor) : domain.z_top;
      const double covered = cover[p] == -kInfinity ? -kInfinity : cover[p] + options.protect_offset;
      const double z = std::clamp(std::max(std::min(cone[p], cleared), covered), lowest, domain.z_top);
      out.z[p] = z;
      // Walls, floors and cover shape the part: `surface_tolerance`. The clearance only keeps the
      // tool off surfaces: the looser `clearance_tolerance`, less than half the step between the
      // nested clearances of two steps, so that their surfaces still do not cross.
      const bool clearance_decides = cleared < cone[p] && cleared > covered && z > lowest;
      const double tol = clearance_decides ? options.clearance_tolerance : options.surface_tolerance;
      double lo = std::max(lowest, z - tol);
      double hi = std::min(domain.z_top, z + tol);
      if (floor[p] > -kInfinity && z <= floor[p] - options.floor_offset) {
        // Under a floor the material of the part lies below: the surface may sink into it, at most
        // floor_sink at the chart's border, deeper away from it, and never past the middle of the
        // part's thickness there. Near the border a sunk surface would reach, between grid points,
        // under the neighbouring chart's surface; farther in, sinking keeps the surface away from
        // the part's faces, which the unions with the part then meet less often (kitten: the
        // unions took 15% less CPU with a slope of 3 than with none, 25% with 6; steeper slopes brought
        // little more and began to raise the wrong-direction area: 1.77% at 6, 1.83% at 12, 1.99% at 25).
        const double middle = under[p] > -kInfinity ? 0.5 * (floor[p] + under[p]) : z;
        const double away = field.border_distance[p];
        const double sink = options.floor_sink + (options.floor_sink_slope > 0.0 ? options.floor_sink_slope * away : 0.0);
        lo = std::max(lowest, std::min(lo, std::max(z - sink, middle)));
      }
      if (stock && ceiling[p] == -kInfinity) {
        lo = lowest, hi = domain.z_top;  // no stock in this column or next to it
      } else if (stock && z >= ceiling[p] + above_stock) {
        lo = std::max(lowest, ceiling[p] + above_stock);  // <= z
        hi = domain.z_top;
      }
      out.z_low[p] = lo;
      out.z_high[p] = hi;
    }
  return out;
}

HeightGrid removal_heights(const Mesh& part, const std::vector<int>& floor_faces, const std::vector<int>& protected_faces,
                           const RemovalDomain& domain, const FabricationOptions& options, const Mesh* stock) {
  return removal_heights(removal_field(part, floor_faces, protected_faces, domain, options, stock), part, domain, options);
}

}  // namespace rotomill
