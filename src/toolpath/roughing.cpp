// SPDX-License-Identifier: GPL-3.0-or-later
// Roughing: z-level clearing of stock minus target with a flat end mill, leaving the allowance.
// Levels go down by the tool's step-down, with extra levels at the flat floors; at each level the
// passes run along +Y in columns that advance along +X by the step-over, then, on every line,
// along +X in rows that advance along -Y and along +Y again over what the first passes' ends
// left beside the walls, so the uncut
// material is always on the cutter's right: climb milling with a clockwise (M3) spindle. A pass enters from open air where the cutter's disc is
// free at the level within a short lead-in, else by a ramp along the pass. The non-cutting
// sections (shank, holder) and the held zones are kept out of the material as it stands at the
// start of each level (the passes only lower it), so nothing but the flutes ever meets material.
#include "toolpath/toolpath_detail.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace rotomill::toolpath_detail {

namespace {

// Highest material under the cutter's disc at node (i, j), as it stands now.
double footprint_now(const std::vector<double>& material, const StepGrid& grid, int i, int j, double radius) {
  const double h = grid.shape.spacing;
  const int w = static_cast<int>(std::ceil(radius / h));
  double best = HeightMap::empty;
  for (int dj = -w; dj <= w; ++dj) {
    const int jj = j + dj;
    if (jj < 0 || jj >= grid.shape.ny) continue;
    const int half = static_cast<int>(std::ceil(std::sqrt(std::max(0.0, radius * radius / (h * h) - dj * dj))));
    for (int ii = std::max(0, i - half); ii <= std::min(grid.shape.nx - 1, i + half); ++ii)
      best = std::max(best, material[grid.id(ii, jj)]);
  }
  return best;
}

// The passes of one level run along lines of the grid: along Y in columns advancing along +X, or
// along X in rows advancing along -Y. Either way the uncut material lies on the cutter's right
// (climb milling with a clockwise spindle).
struct Raster {
  const StepGrid& grid;
  bool along_y = true;
  [[nodiscard]] int lines() const { return along_y ? grid.shape.nx : grid.shape.ny; }
  [[nodiscard]] int positions() const { return along_y ? grid.shape.ny : grid.shape.nx; }
  // Node (i, j) of position `pos` on line `line` (lines counted in the order they are cut).
  [[nodiscard]] int i(int line, int pos) const { return along_y ? line : pos; }
  [[nodiscard]] int j(int line, int pos) const { return along_y ? pos : grid.shape.ny - 1 - line; }
  [[nodiscard]] std::size_t id(int line, int pos) const { return grid.id(i(line, pos), j(line, pos)); }
  [[nodiscard]] Vec3 point(int line, int pos, double z) const { return Vec3(grid.x(i(line, pos)), grid.y(j(line, pos)), z); }
  // The node `offset` lines to the side of (line, pos), or none off the grid.
  [[nodiscard]] bool beside(int line, int pos, int offset, std::size_t& k) const {
    const int l = line + offset;
    if (l < 0 || l >= lines()) return false;
    k = id(l, pos);
    return true;
  }
};

// Heights of the flat parts of the cutter's floor (at least `min_nodes` nodes within 0.01 mm of
// one height, under material): z levels at a fixed step leave them too high otherwise.
std::vector<double> flat_levels(const std::vector<double>& floor, const std::vector<double>& material, double bottom,
                                double top, double min_cut, std::size_t min_nodes) {
  std::vector<long> keys;
  for (std::size_t k = 0; k < floor.size(); ++k)
    if (floor[k] > bottom && floor[k] < top && material[k] > floor[k] + min_cut) keys.push_back(std::lround(floor[k] * 100.0));
  std::sort(keys.begin(), keys.end());
  std::vector<double> flats;
  for (std::size_t a = 0; a < keys.size();) {
    std::size_t b = a;
    while (b < keys.size() && keys[b] == keys[a]) ++b;
    if (b - a >= min_nodes) flats.push_back(static_cast<double>(keys[a]) / 100.0 + 0.005);
    a = b;
  }
  return flats;
}

}  // namespace

RoughingResult plan_roughing(const Mesh& target, const std::vector<double>& stock_top, const StepGrid& grid,
                             const ToolAssembly& tool, const std::vector<double>& zone_floor, double safe_z,
                             const ToolpathOptions& options) {
  RoughingResult result;
  result.path.operation = "roughing";
  result.path.tool = tool.number;
  result.material = stock_top;
  std::vector<double>& material = result.material;
  const double r = tool.radius(), h = grid.shape.spacing;
  const CuttingData& cut = tool.cutting;
  const std::vector<double> floor = cutter_floor(target, tool, options.stock_allowance, grid);

  // From the stock's top down to the lowest floor under material worth removing.
  double lowest_target = std::numeric_limits<double>::infinity();
  for (const Vec3& v : target.vertices) lowest_target = std::min(lowest_target, v.z());
  double top = HeightMap::empty, bottom = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < material.size(); ++k) {
    if (material[k] <= HeightMap::empty) continue;
    top = std::max(top, material[k]);
    const double lowest = std::max({floor[k], zone_floor[k], lowest_target});
    if (material[k] > lowest + options.min_cut_depth) bottom = std::min(bottom, lowest);
  }
  if (!(bottom < top)) return result;
  std::vector<double> levels;
  for (double z = top - cut.step_down; z > bottom + 1e-6; z -= cut.step_down) levels.push_back(z);
  if (levels.empty() || levels.back() > bottom + 1e-6) levels.push_back(bottom);
  // Flat floors of at least a square millimetre get a level of their own (within 0.01 mm above),
  // cleared over the flat only.
  std::vector<char> is_flat(levels.size(), 0);
  for (const double flat : flat_levels(floor, material, bottom, top, options.min_cut_depth,
                                       static_cast<std::size_t>(std::ceil(1.0 / (h * h))))) {
    bool near = false;
    for (const double z : levels) near = near || std::abs(z - flat) < 0.05;
    if (near) continue;
    levels.push_back(flat);
    is_flat.push_back(1);
  }
  std::vector<std::size_t> order(levels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return levels[a] > levels[b]; });

  PathWriter writer(result.path);
  const int step_nodes = std::max(1, static_cast<int>(std::floor(cut.step_over / h + 1e-9)));
  const int lead_nodes = static_cast<int>(std::ceil(r / h)) + 4;
  const int gap_nodes = static_cast<int>(std::ceil((2.0 * r + 2.0) / h));
  const int side_nodes = std::max(1, static_cast<int>(std::floor(0.9 * r / h)));
  const double tan_ramp = std::tan(cut.ramp_angle_deg * M_PI / 180.0);
  for (const std::size_t level : order) {
    const double z = levels[level];
    const bool flat = is_flat[level];
    // The material as it stands at the start of the level: the passes only lower it. Where the
    // shank or holder would meet it with the tip at z, and where the cutter has something to cut.
    const NodeMask blocked = sections_hit(material, grid, tool, tool.flute_length, z);
    const NodeMask to_cut = dilate(above(material, grid, z + options.min_cut_depth), grid, r);
    // The links' heights: every section over the material, on blocks of two nodes (links only
    // need to pass above, 0.35 mm more conservative costs nothing).
    const std::vector<double> sections = sections_floor(material, grid, tool, 0.0, -1.0, 1e9, false, 2.0 * h);
    std::vector<double> clear(grid.size());
    std::vector<char> allowed(grid.size()), cuts(grid.size());
    for (int j = 0; j < grid.shape.ny; ++j)
      for (int i = 0; i < grid.shape.nx; ++i) {
        const std::size_t k = grid.id(i, j);
        clear[k] = std::max(sections[k], zone_floor[k]);
        allowed[k] = floor[k] <= z && zone_floor[k] <= z && !blocked.test(i, j);
        cuts[k] = to_cut.test(i, j);
      }
    // Columns along Y first; then, on every line, rows along X and columns along Y over what
    // the first passes left between their ends and the walls.
    for (int sweep = 0; sweep < 3; ++sweep) {
      const bool along_y = sweep != 1, cleanup = sweep > 0;
      const Raster raster{grid, along_y};
      std::vector<char> need(grid.size());
      if (flat && cleanup) continue;
      if (!cleanup) {
        for (std::size_t k = 0; k < grid.size(); ++k)
          need[k] = allowed[k] && cuts[k] && (!flat || floor[k] > z - 0.02);
      } else {
        // Only along the border of the allowed region: between the first passes nothing is left.
        const NodeMask now = dilate(above(material, grid, z + options.min_cut_depth), grid, r);
        const int nx = grid.shape.nx, ny = grid.shape.ny;
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            const std::size_t k = grid.id(i, j);
            if (!allowed[k] || !now.test(i, j)) continue;
            bool border = false;
            for (int dj = -1; dj <= 1 && !border; ++dj)
              for (int di = -1; di <= 1 && !border; ++di) {
                const int a = i + di, b = j + dj;
                border = a >= 0 && b >= 0 && a < nx && b < ny && !allowed[grid.id(a, b)];
              }
            need[k] = border;
          }
      }
      // The clean-up takes every line, and asks the material as it stands whether a node still
      // needs the cutter: what one pass clears, the next line does not cut again.
      const auto needed = [&](int line, int pos) {
        const std::size_t k = raster.id(line, pos);
        return need[k] && (!cleanup || footprint_now(material, grid, raster.i(line, pos), raster.j(line, pos), r) >
                                           z + options.min_cut_depth);
      };
      const int positions = raster.positions();
      for (int line = 0; line < raster.lines(); line += cleanup ? 1 : step_nodes) {
        int pos = 0;
        while (pos < positions) {
          if (!allowed[raster.id(line, pos)]) {
            ++pos;
            continue;
          }
          const int run_begin = pos;
          while (pos < positions && allowed[raster.id(line, pos)]) ++pos;
          const int run_end = pos;  // exclusive
          // Passes within the run: needed nodes, split at long stretches of air.
          int p = run_begin;
          while (p < run_end) {
            while (p < run_end && !needed(line, p)) ++p;
            if (p == run_end) break;
            const int first = p;
            int last = p, gap = 0;
            for (++p; p < run_end; ++p) {
              if (needed(line, p)) {
                last = p;
                gap = 0;
              } else if (++gap > (cleanup ? 1 : gap_nodes)) {
                break;
              }
            }
            // Lead-in: start where the cutter's disc is already free at this level.
            int entry = first;
            bool free_entry = false;
            for (int q = first - 1; q >= run_begin && first - q <= lead_nodes; --q)
              if (footprint_now(material, grid, raster.i(line, q), raster.j(line, q), r) <= z + 1e-9) {
                entry = q;
                free_entry = true;
                break;
              }
            const Vec3 start = raster.point(line, entry, z), end = raster.point(line, last, z);
            const Vec3 along = (end - start).normalized();
            const double length = (end - start).norm();
            if (free_entry) {
              writer.link(start, clear, grid, options.link_clearance, safe_z, cut.plunge_feed);
            } else {
              if (length < 2.0 * h) continue;  // a pocket too small to ramp into: left, measured by the finishing
              const double above =
                  footprint_now(material, grid, raster.i(line, entry), raster.j(line, entry), r) + 0.1;
              const double ramp = (above - z) / tan_ramp;
              writer.link(Vec3(start.x(), start.y(), above), clear, grid, options.link_clearance, safe_z, cut.plunge_feed);
              // Back and forth along the pass, an even number of legs so that the ramp ends at the start.
              int legs = std::max(1, static_cast<int>(std::ceil(ramp / length)));
              if (legs > 1 && legs % 2) ++legs;
              const double leg = legs == 1 ? ramp : length;
              for (int l = 1; l <= legs; ++l) {
                const double zl = above - (above - z) * l / legs;
                const Vec3 at = (legs == 1 || l % 2) ? start + leg * along : start;
                writer.feed(Vec3(at.x(), at.y(), zl), cut.plunge_feed);
              }
              if (legs % 2) writer.feed(start, cut.feed);  // back over the ramp's wedge at the level
              result.path.ramp_length += std::sqrt(ramp * ramp + (above - z) * (above - z));
            }
            // Full-width engagement: material above the level on both sides of the pass.
            for (int q = entry; q <= last; ++q) {
              std::size_t left = 0, right = 0;
              const bool has_left = raster.beside(line, q, -side_nodes, left), has_right = raster.beside(line, q, side_nodes, right);
              if (has_left && has_right && material[left] > z + options.min_cut_depth &&
                  material[right] > z + options.min_cut_depth)
                result.path.slot_length += h;
            }
            writer.feed(end, cut.feed);
            lower_under_segment(material, grid, start, end, r);
            ++result.path.passes;
          }
        }
      }
    }
  }
  writer.retract(safe_z);
  return result;
}

}  // namespace rotomill::toolpath_detail
