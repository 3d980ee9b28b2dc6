// SPDX-License-Identifier: GPL-3.0-or-later
// Height maps of a step for the tool paths: the material's top, the cutter's floor over the
// target, and the floors that keep the tool's sections out of the material and the held zones.
#include "simulation/envelope_detail.h"
#include "toolpath/toolpath_detail.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotomill::toolpath_detail {

namespace {

HeightMap with_shape(const StepGrid& grid) {
  HeightMap map = grid.shape;
  map.z.assign(grid.size(), HeightMap::empty);
  return map;
}

}  // namespace

std::vector<double> top_of(const Mesh& mesh, const StepGrid& grid) {
  // Each face's projection rasterised: the nodes inside it (or within a fraction of a micrometre
  // of its edges, so that no node falls between two faces that share an edge) take its plane's
  // height. Faces standing vertical cover no area; the faces they meet along their top edge
  // carry that edge's height. (A drop of a cutter of a micrometre gives the same map at far
  // more cost.)
  constexpr double kEdge = 5e-4;  // mm: a node this close outside a face's edge is on it
  const HeightMap& g = grid.shape;
  std::vector<double> top(grid.size(), HeightMap::empty);
  for (const Face& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const double area2 = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area2) < 1e-12) continue;
    const double sign = area2 > 0.0 ? 1.0 : -1.0;
    // signed distance of (x, y) inside the edge p -> q (positive inside)
    struct Edge {
      double nx, ny, d;
    };
    const auto edge = [&](const Vec3& p, const Vec3& q) {
      const double ex = q.x() - p.x(), ey = q.y() - p.y(), len = std::hypot(ex, ey);
      Edge e{-ey * sign / len, ex * sign / len, 0.0};
      e.d = -(e.nx * p.x() + e.ny * p.y());
      return e;
    };
    const Edge e0 = edge(a, b), e1 = edge(b, c), e2 = edge(c, a);
    // the plane z = a.z + gx (x - a.x) + gy (y - a.y)
    const double gx = ((b.z() - a.z()) * (c.y() - a.y()) - (c.z() - a.z()) * (b.y() - a.y())) / area2;
    const double gy = ((c.z() - a.z()) * (b.x() - a.x()) - (b.z() - a.z()) * (c.x() - a.x())) / area2;
    const double xmin = std::min({a.x(), b.x(), c.x()}) - kEdge, xmax = std::max({a.x(), b.x(), c.x()}) + kEdge;
    const double ymin = std::min({a.y(), b.y(), c.y()}) - kEdge, ymax = std::max({a.y(), b.y(), c.y()}) + kEdge;
    const double zmax = std::max({a.z(), b.z(), c.z()});
    const int i0 = std::max(0, static_cast<int>(std::ceil((xmin - g.x0) / g.spacing)));
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::floor((xmax - g.x0) / g.spacing)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((ymin - g.y0) / g.spacing)));
    const int j1 = std::min(g.ny - 1, static_cast<int>(std::floor((ymax - g.y0) / g.spacing)));
    for (int j = j0; j <= j1; ++j) {
      const double y = g.y(j);
      for (int i = i0; i <= i1; ++i) {
        const double x = g.x(i);
        if (e0.nx * x + e0.ny * y + e0.d < -kEdge || e1.nx * x + e1.ny * y + e1.d < -kEdge ||
            e2.nx * x + e2.ny * y + e2.d < -kEdge)
          continue;
        // a node just outside a steep face's edge would take its plane far beyond the face
        const double z = std::min(zmax, a.z() + gx * (x - a.x()) + gy * (y - a.y()));
        double& t = top[grid.id(i, j)];
        t = std::max(t, z);
      }
    }
  }
  return top;
}

std::vector<double> cutter_floor(const Mesh& mesh, const ToolAssembly& cutter, double offset, const StepGrid& grid,
                                 const std::vector<char>* nodes) {
  Tool tool;
  tool.shape = cutter.kind == CutterKind::ball ? CutterShape::ball : CutterShape::flat;
  tool.diameter = cutter.diameter + 2.0 * offset;
  tool.holder_diameter = 0.0;
  HeightMap map = with_shape(grid);
  drop_cutter(mesh, tool, map, nodes);
  // A ball grown by the offset has its tip `offset` lower than the real ball whose offset
  // surface it follows; a flat end's tip sits `offset` above the offset surface's contact.
  const double lift = cutter.kind == CutterKind::ball ? 0.0 : offset;
  for (double& z : map.z)
    if (z > HeightMap::empty) z += lift;
  return std::move(map.z);
}

std::vector<double> disc_max(const std::vector<double>& field, const StepGrid& grid, double radius, bool exact,
                             double block) {
  const double h = grid.shape.spacing;
  const int nx = grid.shape.nx, ny = grid.shape.ny;
  std::vector<double> out;
  // A wide disc (a holder over a fine grid) is taken on blocks of f x f nodes, each holding the
  // largest value among its nodes: any node within the radius of a node lies in a block whose
  // centre is within radius + (f - 1) h sqrt 2 of the centre of the node's own block, so the
  // coarse disc of that radius covers it (conservative, reaching at most 2% of the radius
  // further) at 1 / f^3 of the cost.
  int f = exact || radius < 16.0 * h ? 1 : 1 + static_cast<int>(std::floor(0.02 * radius / (h * std::sqrt(2.0))));
  if (!exact && block > 0.0) f = std::max(f, static_cast<int>(std::lround(block / h)));
  if (f == 1) {
    simulation_detail::disc_filter(field, nx, ny, radius / h, !exact, true, out);
    return out;
  }
  const int cx = (nx + f - 1) / f, cy = (ny + f - 1) / f;
  std::vector<double> blocks(static_cast<std::size_t>(cx) * cy, -std::numeric_limits<double>::infinity());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      double& b = blocks[static_cast<std::size_t>(i / f) + static_cast<std::size_t>(cx) * (j / f)];
      b = std::max(b, field[grid.id(i, j)]);
    }
  std::vector<double> coarse;
  simulation_detail::disc_filter(blocks, cx, cy, (radius + (f - 1) * h * std::sqrt(2.0)) / (f * h), true, true, coarse);
  out.resize(field.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) out[grid.id(i, j)] = coarse[static_cast<std::size_t>(i / f) + static_cast<std::size_t>(cx) * (j / f)];
  return out;
}

namespace {

// One band of the tool's profile as the floors take it: its bottom `lo` above the tip, and the
// disc it sweeps (radius `reach`; `exact` for the lattice disc, else rounded up).
struct SectionBand {
  double lo = 0.0;
  double reach = 0.0;
  bool exact = false;
};

// The bands of `tool` from `from_height` up whose radius lies in (min_radius, max_radius]: each
// section, tapers split in bands of at most 2 mm taken at their largest radius. A section no
// wider than the cutter, in its cut, sees the lattice disc the cutter's own passes clear, not
// the uncut node just beyond it; the others reach half a cell diagonal further, so that material
// between the nodes within their radius lies under a node they see. A band whose disc lies in
// another's and whose bottom is no lower asks nothing more of the tip: it is left out.
std::vector<SectionBand> section_bands(const ToolAssembly& tool, double from_height, double min_radius, double max_radius,
                                       bool in_cut, double spacing) {
  constexpr double kBand = 2.0;
  std::vector<SectionBand> bands;
  for (const ProfileSection& s : tool_profile(tool)) {
    if (s.z1 <= from_height + 1e-12) continue;
    const double z0 = std::max(s.z0, from_height);
    const bool tapered = std::abs(s.r1 - s.r0) > 1e-12;
    const int count = tapered ? std::max(1, static_cast<int>(std::ceil((s.z1 - z0) / kBand - 1e-9))) : 1;
    for (int b = 0; b < count; ++b) {
      const double lo = z0 + (s.z1 - z0) * b / count, hi = z0 + (s.z1 - z0) * (b + 1) / count;
      const auto radius_at = [&](double z) { return s.r0 + (s.r1 - s.r0) * (z - s.z0) / (s.z1 - s.z0); };
      const double r = std::max(radius_at(lo), radius_at(hi));
      if (r <= min_radius || r > max_radius) continue;
      const bool exact = in_cut && r <= tool.radius() + 1e-9;
      bands.push_back({lo, exact ? r : r + 0.5 * std::sqrt(2.0) * spacing, exact});
    }
  }
  // An exact disc lies in any disc at least as wide; a rounded-up one only in another rounded-up one.
  const auto inside = [](const SectionBand& a, const SectionBand& b) {
    return a.reach <= b.reach + 1e-12 && (a.exact || !b.exact);
  };
  std::vector<SectionBand> kept;
  for (std::size_t a = 0; a < bands.size(); ++a) {
    bool dominated = false;
    for (std::size_t b = 0; b < bands.size() && !dominated; ++b) {
      if (a == b || !inside(bands[a], bands[b]) || bands[a].lo < bands[b].lo - 1e-12) continue;
      // of two equal bands, keep the first
      const bool equal = inside(bands[b], bands[a]) && bands[b].lo >= bands[a].lo - 1e-12;
      dominated = !equal || b < a;
    }
    if (!dominated) kept.push_back(bands[a]);
  }
  return kept;
}

}  // namespace

std::vector<double> sections_floor(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool,
                                   double from_height, double min_radius, double max_radius, bool in_cut, double block) {
  std::vector<double> floor(grid.size(), HeightMap::empty);
  for (const SectionBand& band : section_bands(tool, from_height, min_radius, max_radius, in_cut, grid.shape.spacing)) {
    const std::vector<double> reach = disc_max(top, grid, band.reach, band.exact, block);
    for (std::size_t k = 0; k < floor.size(); ++k)
      if (reach[k] > HeightMap::empty) floor[k] = std::max(floor[k], reach[k] - band.lo);
  }
  return floor;
}

NodeMask above(const std::vector<double>& field, const StepGrid& grid, double z) {
  NodeMask mask;
  mask.nx = grid.shape.nx;
  mask.ny = grid.shape.ny;
  mask.words = (mask.nx + 63) / 64;
  mask.bits.assign(static_cast<std::size_t>(mask.words) * mask.ny, 0);
  for (int j = 0; j < mask.ny; ++j) {
    std::uint64_t* row = &mask.bits[static_cast<std::size_t>(mask.words) * j];
    for (int i = 0; i < mask.nx; ++i)
      if (field[grid.id(i, j)] > z) row[i >> 6] |= std::uint64_t{1} << (i & 63);
  }
  return mask;
}

namespace {

// out = in shifted by s nodes towards higher i (s > 0) or lower i (s < 0), OR-ed into `out`.
void or_shifted(const std::uint64_t* in, int words, int s, std::uint64_t* out) {
  const int whole = std::abs(s) / 64, bit = std::abs(s) % 64;
  if (s >= 0) {
    for (int w = words - 1; w >= whole; --w) {
      std::uint64_t v = in[w - whole] << bit;
      if (bit && w - whole - 1 >= 0) v |= in[w - whole - 1] >> (64 - bit);
      out[w] |= v;
    }
  } else {
    for (int w = 0; w + whole < words; ++w) {
      std::uint64_t v = in[w + whole] >> bit;
      if (bit && w + whole + 1 < words) v |= in[w + whole + 1] << (64 - bit);
      out[w] |= v;
    }
  }
}

}  // namespace

NodeMask dilate(const NodeMask& mask, const StepGrid& grid, double radius, bool exact) {
  const double rn = radius / grid.shape.spacing;
  const int w = static_cast<int>(exact ? std::floor(rn + 1e-9) : std::ceil(rn));
  const int words = mask.words, ny = mask.ny;
  const std::size_t row = static_cast<std::size_t>(words);
  // Half-width of each row of the disc, as disc_filter takes it.
  std::vector<int> half(static_cast<std::size_t>(w) + 1);
  for (int dj = 0; dj <= w; ++dj) {
    const double h = std::sqrt(std::max(0.0, rn * rn - static_cast<double>(dj) * dj));
    half[dj] = static_cast<int>(exact ? std::floor(h + 1e-9) : std::ceil(h));
  }
  // The mask widened along the rows by 0, 1, 2, ... nodes in turn; at each width, OR-ed into the
  // result at the row offsets of the disc that have that half-width.
  NodeMask out = mask;
  std::fill(out.bits.begin(), out.bits.end(), 0);
  std::vector<std::uint64_t> wide = mask.bits, grown(wide.size());
  const std::uint64_t last = mask.nx % 64 ? (std::uint64_t{1} << (mask.nx % 64)) - 1 : ~std::uint64_t{0};
  for (int width = 0; width <= half[0]; ++width) {
    if (width > 0) {
      // widened by `width` = widened by width - 1, plus the mask shifted by +-width
      grown = wide;
      for (int j = 0; j < ny; ++j) {
        or_shifted(&mask.bits[row * j], words, width, &grown[row * j]);
        or_shifted(&mask.bits[row * j], words, -width, &grown[row * j]);
        grown[row * j + words - 1] &= last;
      }
      wide.swap(grown);
    }
    for (int dj = 0; dj <= w; ++dj) {
      if (half[dj] != width) continue;
      for (const int sign : {1, -1}) {
        if (dj == 0 && sign < 0) continue;
        // output row j reads row j + sign * dj
        for (int j = 0; j < ny; ++j) {
          const int src = j + sign * dj;
          if (src < 0 || src >= ny) continue;
          const std::uint64_t* in = &wide[row * src];
          std::uint64_t* o = &out.bits[row * j];
          for (int k = 0; k < words; ++k) o[k] |= in[k];
        }
      }
    }
  }
  return out;
}

NodeMask sections_hit(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool, double from_height,
                      double z, bool in_cut) {
  NodeMask hit = above(top, grid, std::numeric_limits<double>::infinity());
  for (const SectionBand& band : section_bands(tool, from_height, -1.0, 1e9, in_cut, grid.shape.spacing)) {
    const NodeMask reach = dilate(above(top, grid, z + band.lo), grid, band.reach, band.exact);
    for (std::size_t k = 0; k < hit.bits.size(); ++k) hit.bits[k] |= reach.bits[k];
  }
  return hit;
}

double clear_at(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool, double x, double y,
                double from_height, double max_radius) {
  const double h = grid.shape.spacing;
  const double u = (x - grid.shape.x0) / h, v = (y - grid.shape.y0) / h;
  double lowest = HeightMap::empty;
  for (const SectionBand& band : section_bands(tool, from_height, -1.0, max_radius, false, h)) {
    // The nodes within the band's reach of the point (the point may lie between nodes).
    const double rn = band.reach / h;
    const int j0 = std::max(0, static_cast<int>(std::ceil(v - rn))), j1 = std::min(grid.shape.ny - 1, static_cast<int>(std::floor(v + rn)));
    double best = HeightMap::empty;
    for (int j = j0; j <= j1; ++j) {
      const double half = std::sqrt(std::max(0.0, rn * rn - (j - v) * (j - v)));
      const int i0 = std::max(0, static_cast<int>(std::ceil(u - half))), i1 = std::min(grid.shape.nx - 1, static_cast<int>(std::floor(u + half)));
      for (int i = i0; i <= i1; ++i) best = std::max(best, top[grid.id(i, j)]);
    }
    if (best > HeightMap::empty) lowest = std::max(lowest, best - band.lo);
  }
  return lowest;
}

std::vector<double> zones_floor(const std::vector<HeldZone>& zones, const StepGrid& grid, const ToolAssembly& tool,
                                const Mat4& to_step) {
  std::vector<double> floor(grid.size(), HeightMap::empty);
  if (zones.empty()) return floor;
  // The zones are cylinders about X; a side step's frame turns about X, so they stay such
  // cylinders there, with their x range mapped along (the frames keep X as X).
  const double x_sign = to_step(0, 0) >= 0.0 ? 1.0 : -1.0;
  const std::vector<ProfileSection> sections = tool_profile(tool);
  for (int j = 0; j < grid.shape.ny; ++j)
    for (int i = 0; i < grid.shape.nx; ++i) {
      const double x = grid.x(i), y = grid.y(j);
      double lowest = HeightMap::empty;
      for (const HeldZone& zone : zones) {
        const double a = std::min(x_sign * zone.x_min, x_sign * zone.x_max), b = std::max(x_sign * zone.x_min, x_sign * zone.x_max);
        for (const ProfileSection& s : sections) {
          // A node wider: the material the passes remove between nodes stays out of the zone too.
          const double r = s.max_radius() + grid.shape.spacing;
          if (x + r <= a || x - r >= b) continue;  // no overlap along the axis
          const double dy = std::max(0.0, std::abs(y) - r);
          if (dy >= zone.radius) continue;
          // The section must pass above the zone: its bottom above the cylinder at dy.
          lowest = std::max(lowest, std::sqrt(zone.radius * zone.radius - dy * dy) - s.z0);
        }
      }
      floor[grid.id(i, j)] = lowest;
    }
  return floor;
}

double nearest(const std::vector<double>& field, const StepGrid& grid, double x, double y) {
  const int i = std::clamp(static_cast<int>(std::lround((x - grid.shape.x0) / grid.shape.spacing)), 0, grid.shape.nx - 1);
  const int j = std::clamp(static_cast<int>(std::lround((y - grid.shape.y0) / grid.shape.spacing)), 0, grid.shape.ny - 1);
  return field[grid.id(i, j)];
}

double max_along(const std::vector<double>& field, const StepGrid& grid, const Vec3& p, const Vec3& q) {
  const double h = grid.shape.spacing;
  const double len = std::hypot(q.x() - p.x(), q.y() - p.y());
  const int n = std::max(1, static_cast<int>(std::ceil(len / h)));
  double best = HeightMap::empty;
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    const double x = p.x() + t * (q.x() - p.x()), y = p.y() + t * (q.y() - p.y());
    // The nodes of the cell around the sample and their neighbours: the tool between samples.
    const int i0 = static_cast<int>(std::floor((x - grid.shape.x0) / h)), j0 = static_cast<int>(std::floor((y - grid.shape.y0) / h));
    for (int dj = -1; dj <= 2; ++dj)
      for (int di = -1; di <= 2; ++di) {
        const int i = std::clamp(i0 + di, 0, grid.shape.nx - 1), j = std::clamp(j0 + dj, 0, grid.shape.ny - 1);
        best = std::max(best, field[grid.id(i, j)]);
      }
  }
  return best;
}

namespace {

// Calls row(j, i0, i1) for every row in [row_begin, row_end) that the stadium of `radius` about
// the segment a-b (in xy) meets, with the nodes i0..i1 inside it. The stadium is convex, so it
// meets each row in an interval: the union of its two end discs' and its band's intervals,
// found analytically, then its two ends settled by the node test itself (so that a node exactly
// at the radius counts as it does in that test).
template <typename Row>
void stadium_rows(const StepGrid& grid, const Vec3& a, const Vec3& b, double radius, int row_begin, int row_end, Row&& row) {
  const double h = grid.shape.spacing, r2 = radius * radius + 1e-9, rr = std::sqrt(r2);
  const double dx = b.x() - a.x(), dy = b.y() - a.y(), len2 = dx * dx + dy * dy, len = std::sqrt(len2);
  const int j0 = std::max(row_begin, static_cast<int>(std::ceil((std::min(a.y(), b.y()) - radius - grid.shape.y0) / h - 1e-6)));
  const int j1 = std::min(row_end - 1, static_cast<int>(std::floor((std::max(a.y(), b.y()) + radius - grid.shape.y0) / h + 1e-6)));
  const auto inside = [&](int i, int j) {
    const double px = grid.x(i) - a.x(), py = grid.y(j) - a.y();
    const double t = len2 > 0.0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
    const double ex = px - t * dx, ey = py - t * dy;
    return ex * ex + ey * ey <= r2;
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int j = j0; j <= j1; ++j) {
    const double py = grid.y(j) - a.y();  // the row, relative to a
    double lo = kInf, hi = -kInf;
    const auto disc = [&](double cx, double cy) {
      const double s = r2 - (py - cy) * (py - cy);
      if (s < 0.0) return;
      lo = std::min(lo, cx - std::sqrt(s));
      hi = std::max(hi, cx + std::sqrt(s));
    };
    disc(0.0, 0.0);
    disc(dx, dy);
    if (len2 > 0.0) {
      // the band: 0 <= px dx + py dy <= len2 and |px dy - py dx| <= r len, each an interval of px
      double blo = -kInf, bhi = kInf;
      const auto clip = [&](double coefficient, double min_value, double max_value) {
        if (std::abs(coefficient) < 1e-300) {
          if (min_value > 0.0 || max_value < 0.0) blo = kInf;  // 0 must lie in [min, max]
          return;
        }
        double u = min_value / coefficient, v = max_value / coefficient;
        if (u > v) std::swap(u, v);
        blo = std::max(blo, u);
        bhi = std::min(bhi, v);
      };
      clip(dx, -py * dy, len2 - py * dy);
      clip(dy, py * dx - rr * len, py * dx + rr * len);
      if (blo <= bhi) {
        lo = std::min(lo, blo);
        hi = std::max(hi, bhi);
      }
    }
    if (!(lo <= hi)) continue;
    int i0 = std::max(0, static_cast<int>(std::floor((lo + a.x() - grid.shape.x0) / h)) - 1);
    int i1 = std::min(grid.shape.nx - 1, static_cast<int>(std::ceil((hi + a.x() - grid.shape.x0) / h)) + 1);
    while (i0 <= i1 && !inside(i0, j)) ++i0;
    while (i1 >= i0 && !inside(i1, j)) --i1;
    if (i0 <= i1) row(j, i0, i1);
  }
}

// lower_under_segment on the rows [row_begin, row_end) only.
void lower_rows(std::vector<double>& material, const StepGrid& grid, const Vec3& a, const Vec3& b, double radius,
                int row_begin, int row_end) {
  const double z = a.z();
  stadium_rows(grid, a, b, radius, row_begin, row_end, [&](int j, int i0, int i1) {
    double* row = &material[grid.id(0, j)];
    for (int i = i0; i <= i1; ++i) row[i] = std::min(row[i], z);
  });
}

}  // namespace

void lower_under_segment(std::vector<double>& material, const StepGrid& grid, const Vec3& a, const Vec3& b, double radius) {
  lower_rows(material, grid, a, b, radius, 0, grid.shape.ny);
}

double max_in_stadium(const std::vector<double>& field, const StepGrid& grid, const Vec3& a, const Vec3& b, double radius) {
  double best = HeightMap::empty;
  stadium_rows(grid, a, b, radius, 0, grid.shape.ny, [&](int j, int i0, int i1) {
    const double* row = &field[grid.id(0, j)];
    for (int i = i0; i <= i1; ++i) best = std::max(best, row[i]);
  });
  return best;
}

double clear_along(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool, const Vec3& a,
                   const Vec3& b, double from_height, double max_radius) {
  double lowest = HeightMap::empty;
  for (const SectionBand& band : section_bands(tool, from_height, -1.0, max_radius, false, grid.shape.spacing)) {
    const double best = max_in_stadium(top, grid, a, b, band.reach);
    if (best > HeightMap::empty) lowest = std::max(lowest, best - band.lo);
  }
  return lowest;
}

void lower_under_level_moves(std::vector<double>& material, const StepGrid& grid, const Toolpath& path, double radius) {
  // Lowering takes the minimum, so the order of the moves does not matter: bands of rows in
  // parallel, each taking every move's part in it.
  std::vector<std::size_t> level_moves;
  for (std::size_t m = 1; m < path.moves.size(); ++m)
    if (path.moves[m].kind == MoveKind::feed && std::abs(path.moves[m - 1].tip.z() - path.moves[m].tip.z()) <= 1e-9)
      level_moves.push_back(m);
  const int ny = grid.shape.ny, band = std::max(8, (ny + 31) / 32);
  tbb::parallel_for(0, (ny + band - 1) / band, [&](int b) {
    const int j0 = b * band, j1 = std::min(ny, j0 + band);
    const double y0 = grid.y(j0) - radius - grid.shape.spacing, y1 = grid.y(j1 - 1) + radius + grid.shape.spacing;
    for (const std::size_t m : level_moves) {
      const Vec3& a = path.moves[m - 1].tip;
      const Vec3& e = path.moves[m].tip;
      if (std::max(a.y(), e.y()) < y0 || std::min(a.y(), e.y()) > y1) continue;
      lower_rows(material, grid, a, e, radius, j0, j1);
    }
  });
}

void PathWriter::rapid(const Vec3& p) {
  if (started_) path_.rapid_length += (p - position_).norm();
  if (started_ && (p - position_).norm() < 1e-9) return;
  path_.moves.push_back({MoveKind::rapid, p, 0.0});
  position_ = p;
  started_ = true;
}

void PathWriter::feed(const Vec3& p, double feed) {
  if (started_ && (p - position_).norm() < 1e-9) return;
  if (started_) path_.cut_length += (p - position_).norm();
  path_.moves.push_back({MoveKind::feed, p, feed});
  position_ = p;
  started_ = true;
}

void PathWriter::retract(double safe_z) {
  if (!started_) return;
  if (position_.z() < safe_z) rapid(Vec3(position_.x(), position_.y(), safe_z));
}

void PathWriter::link(const Vec3& start, const std::vector<double>& clear, const StepGrid& grid, double clearance,
                      double safe_z, double plunge, std::optional<double> free_over) {
  if (!started_) {
    rapid(Vec3(start.x(), start.y(), safe_z));
  } else {
    const double over = max_along(clear, grid, position_, start) + clearance;
    const double height = std::max({std::min(over, safe_z), position_.z(), start.z()});
    rapid(Vec3(position_.x(), position_.y(), height));
    rapid(Vec3(start.x(), start.y(), height));
  }
  const double above = std::max(start.z(), (free_over ? *free_over : max_along(clear, grid, start, start)) + clearance);
  if (above < position_.z()) rapid(Vec3(start.x(), start.y(), above));
  feed(start, plunge);
}

}  // namespace rotomill::toolpath_detail
