// SPDX-License-Identifier: GPL-3.0-or-later
// Roughing: z-level clearing of stock minus target with a flat end mill, leaving the allowance.
// Levels go down by the tool's step-down, with extra levels at the flat floors; at each level the
// passes run along +Y in columns that advance along +X by the step-over, then, on every line,
// along +X in rows that advance along -Y and along +Y again over what the first passes' ends left
// beside the walls, so the uncut material is always on the cutter's right: climb milling with a
// clockwise (M3) spindle. Only material the level can remove (under the cutter's disc at some
// allowed node) calls for passes. A pass enters from open air where the cutter's disc is free at
// the level within a short lead-in, else from a line already cut beside it, else by a ramp along
// the pass; between passes of a level the tool stays down where the way through what the level
// cleared is free. The non-cutting sections (shank, holder) and the held zones are kept out of
// the material as it stands at the start of each level (the passes only lower it), so nothing
// but the flutes ever meets material.
#include "toolpath/toolpath_detail.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace rotomill::toolpath_detail {

namespace {

// Highest material under the cutter's disc at node (i, j), as it stands now (the lattice disc
// rounded up). With `only`, the exact lattice disc the cutter clears, and only the nodes of `only`.
double footprint_now(const std::vector<double>& material, const StepGrid& grid, int i, int j, double radius,
                     const NodeMask* only = nullptr) {
  const double h = grid.shape.spacing, rn = radius / h;
  const int w = static_cast<int>(only ? std::floor(rn + 1e-9) : std::ceil(rn));
  double best = HeightMap::empty;
  for (int dj = -w; dj <= w; ++dj) {
    const int jj = j + dj;
    if (jj < 0 || jj >= grid.shape.ny) continue;
    const double span = std::sqrt(std::max(0.0, rn * rn - static_cast<double>(dj) * dj));
    const int half = static_cast<int>(only ? std::floor(span + 1e-9) : std::ceil(span));
    for (int ii = std::max(0, i - half); ii <= std::min(grid.shape.nx - 1, i + half); ++ii)
      if (!only || only->test(ii, jj)) best = std::max(best, material[grid.id(ii, jj)]);
  }
  return best;
}

NodeMask mask_of(const std::vector<char>& flags, const StepGrid& grid) {
  NodeMask mask = above(std::vector<double>(flags.size(), 0.0), grid, 1.0);
  for (int j = 0; j < grid.shape.ny; ++j)
    for (int i = 0; i < grid.shape.nx; ++i)
      if (flags[grid.id(i, j)]) mask.bits[static_cast<std::size_t>(mask.words) * j + (i >> 6)] |= std::uint64_t{1} << (i & 63);
  return mask;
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

// Heights of the flat parts of the cutter's floor under material: z levels at a fixed step
// leave them too high otherwise. A flat part is a connected region of nodes (4-neighbours) whose
// floor heights differ by at most 2 micrometres from node to node, spanning at most 0.01 mm, of
// at least `min_area` mm2 (a flat end mill resting on a single peak makes a flat disc of its own
// radius: the caller asks for more than that).
std::vector<double> flat_levels(const std::vector<double>& floor, const std::vector<double>& material, const StepGrid& grid,
                                double bottom, double top, double min_cut, double min_area) {
  const int nx = grid.shape.nx, ny = grid.shape.ny;
  const double cell = grid.shape.spacing * grid.shape.spacing;
  const auto candidate = [&](std::size_t k) {
    return floor[k] > bottom && floor[k] < top && material[k] > floor[k] + min_cut;
  };
  std::vector<char> seen(floor.size(), 0);
  std::vector<double> flats;
  std::vector<std::size_t> stack;
  for (std::size_t start = 0; start < floor.size(); ++start) {
    if (seen[start] || !candidate(start)) continue;
    seen[start] = 1;
    stack.assign(1, start);
    double lo = floor[start], hi = floor[start];
    std::size_t count = 0;
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      ++count;
      const int i = static_cast<int>(k % nx), j = static_cast<int>(k / nx);
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int d = 0; d < 4; ++d) {
        const int a = i + di[d], b = j + dj[d];
        if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
        const std::size_t m = grid.id(a, b);
        if (seen[m] || !candidate(m) || std::abs(floor[m] - floor[k]) > 0.002) continue;
        seen[m] = 1;
        lo = std::min(lo, floor[m]);
        hi = std::max(hi, floor[m]);
        stack.push_back(m);
      }
    }
    if (static_cast<double>(count) * cell >= min_area && hi - lo <= 0.01) flats.push_back(hi + 0.005);
  }
  std::sort(flats.begin(), flats.end());
  return flats;
}

}  // namespace

RoughingResult plan_roughing(const Mesh& target, const std::vector<double>& floor, const std::vector<double>& stock_top, const StepGrid& grid,
                             const ToolAssembly& tool, const std::vector<double>& zone_floor, double safe_z,
                             const ToolpathOptions& options) {
  RoughingResult result;
  result.path.operation = "roughing";
  result.path.tool = tool.number;
  result.material = stock_top;
  std::vector<double>& material = result.material;
  const double r = tool.radius(), h = grid.shape.spacing;
  // Two maps of the material as the passes leave it. `material` lowers every node a pass sweeps:
  // it says where there is still something to cut. `standing` lowers only the nodes whose whole
  // neighbourhood (half a cell diagonal) a pass swept, so that a sliver between a pass's edge and
  // a node beyond it still counts as material for what must not meet any: descents, entries,
  // links, the moves that stay down, the shank and the holder.
  const double r_cleared = r - 0.5 * std::sqrt(2.0) * h;
  std::vector<double> standing = material;
  const CuttingData& cut = tool.cutting;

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
  // Flat floors (a square millimetre more than the disc a flat end mill resting on a peak makes)
  // get a level of their own (5 micrometres above), cleared over the flat only.
  std::vector<char> is_flat(levels.size(), 0);
  const double peak_disc = M_PI * (r + options.stock_allowance) * (r + options.stock_allowance);
  for (const double flat : flat_levels(floor, material, grid, bottom, top, options.min_cut_depth, peak_disc + 1.0)) {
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
    // The shank is as wide as the cutter, but the material it could meet above the flutes is not
    // only what the cutter's passes of the levels above cleared on the lattice: a wall's allowance
    // stands right at the cutter's reach, between the nodes. So every section takes its radius
    // plus half a cell diagonal here (verify --gcode found the shank rubbing such walls otherwise).
    const NodeMask blocked = sections_hit(standing, grid, tool, tool.flute_length, z, false);
    // The links' heights: every section over the material, on blocks of four nodes (links only
    // need to pass above: a section reaching 1.1 mm further costs a little height on some links,
    // and this map is remade on every level).
    const std::vector<double> sections = sections_floor(standing, grid, tool, 0.0, -1.0, 1e9, false, 4.0 * h);
    std::vector<double> clear(grid.size());
    std::vector<char> allowed(grid.size()), cuts(grid.size());
    // The nodes a pass of this level went through: the cutter's disc there was swept at the
    // level (its flutes, shank and holder allowed), so the tool may come down onto them from
    // above whatever the conservative map says of the slivers beside the pass.
    std::vector<char> on_pass(grid.size(), 0);
    for (int j = 0; j < grid.shape.ny; ++j)
      for (int i = 0; i < grid.shape.nx; ++i) {
        const std::size_t k = grid.id(i, j);
        clear[k] = std::max(sections[k], zone_floor[k]);
        allowed[k] = floor[k] <= z && zone_floor[k] <= z && !blocked.test(i, j);
      }
    // What the level can remove: material above it that the cutter's disc covers from some
    // allowed node. A wall's allowance beside the region is not, and must not call for passes.
    const NodeMask reachable = dilate(mask_of(allowed, grid), grid, r, true);
    const auto removable = [&] {
      NodeMask m = above(material, grid, z + options.min_cut_depth);
      for (std::size_t w = 0; w < m.bits.size(); ++w) m.bits[w] &= reachable.bits[w];
      return m;
    };
    const NodeMask to_cut = dilate(removable(), grid, r, true);
    for (int j = 0; j < grid.shape.ny; ++j)
      for (int i = 0; i < grid.shape.nx; ++i) cuts[grid.id(i, j)] = to_cut.test(i, j);
    // Between the passes of the level, through what it has cleared: a feed at the level where the
    // cutter's disc is free all the way (every node within its radius of the way) and the shank
    // and holder are allowed, instead of a link up over the material and down again.
    // The way is straight, or else along the line just cut and then across (an L).
    // Off the nodes, the sections no wider than the cutter are not in the cutter's cut of the
    // levels above (those passes ran on the lattice's lines): at such a point they must clear the
    // material itself, half a cell diagonal wider, all along the way (the holder is wide enough to
    // be safe at the nearest allowed node).
    const auto shank_clear = [&](const Vec3& from, const Vec3& to) {
      return clear_along(standing, grid, tool, from, to, tool.flute_length, r + 1e-9) <= z;
    };
    const auto free_way = [&](const Vec3& from, const Vec3& to) {
      // the nearest node of every point of the way (sampled every half node) allowed
      const double length = std::hypot(to.x() - from.x(), to.y() - from.y());
      const int samples = std::max(1, static_cast<int>(std::ceil(length / (0.5 * h))));
      for (int t = 0; t <= samples; ++t) {
        const Vec3 p = from + (to - from) * (static_cast<double>(t) / samples);
        const int i = static_cast<int>(std::lround((p.x() - grid.shape.x0) / h)), j = static_cast<int>(std::lround((p.y() - grid.shape.y0) / h));
        if (i < 0 || j < 0 || i >= grid.shape.nx || j >= grid.shape.ny || !allowed[grid.id(i, j)]) return false;
      }
      // every node within the cutter's radius of the way cleared (a sliver between a pass's edge
      // and the node beyond, which only the conservative map keeps, the flutes cut on the way:
      // it is thinner than a node and no taller than the flutes, or the shank would meet it), and
      // the shank clear
      return max_in_stadium(material, grid, from, to, r) <= z + options.min_cut_depth && shank_clear(from, to);
    };
    const auto stay_down = [&](const Vec3& to) {
      if (!writer.started() || std::abs(writer.position().z() - z) > 1e-9) return false;
      const Vec3 from = writer.position();
      if (std::abs(to.x() - from.x()) + std::abs(to.y() - from.y()) > options.stay_down_length) return false;
      if (free_way(from, to)) {
        writer.feed(to, cut.feed);
        return true;
      }
      for (const Vec3& corner : {Vec3(from.x(), to.y(), z), Vec3(to.x(), from.y(), z)})
        if (free_way(from, corner) && free_way(corner, to)) {
          writer.feed(corner, cut.feed);
          writer.feed(to, cut.feed);
          return true;
        }
      return false;
    };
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
        const NodeMask now = dilate(removable(), grid, r, true);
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
        return need[k] && (!cleanup || footprint_now(material, grid, raster.i(line, pos), raster.j(line, pos), r,
                                                     &reachable) > z + options.min_cut_depth);
      };
      const int positions = raster.positions();
      // One pass on `line` over [first, last] (within the allowed run from run_begin): its entry,
      // the cut and the material it removes.
      const auto cut_pass = [&](int line, int run_begin, int first, int last) {
            // Lead-in: start where the cutter's disc is already free at this level.
            int entry = first;
            bool free_entry = false;
            for (int q = first - 1; q >= run_begin && first - q <= lead_nodes; --q)
              if (on_pass[raster.id(line, q)] ||
                  footprint_now(standing, grid, raster.i(line, q), raster.j(line, q), r) <= z + options.min_cut_depth) {
                entry = q;
                free_entry = true;
                break;
              }
            // Else from the side the lines before have cleared: down where the disc is free on one
            // of them, at most a lead-in ahead, then straight across (over allowed nodes only) into
            // the pass's start, an engagement of about the step-over.
            int side = 0, ahead = 0;
            if (!free_entry)
              for (int d = 1; d <= (cleanup ? 2 : step_nodes) && !side; ++d)
                for (int e = 0; e <= lead_nodes && !side; ++e) {
                  std::size_t k = 0;
                  if (!raster.beside(line, first + e < positions ? first + e : first, -d, k) || first + e >= positions) break;
                  if (!allowed[k] ||
                      (!on_pass[k] && footprint_now(standing, grid, raster.i(line - d, first + e), raster.j(line - d, first + e), r) >
                                          z + options.min_cut_depth))
                    continue;
                  // the way across, sampled every half node, each sample's nearest node allowed, and the
                  // shank clear of the material itself all along it (it is off the lines cut before)
                  const int steps = 2 * std::max(d, e);
                  const Vec3 from_point = raster.point(line - d, first + e, z), to_point = raster.point(line, first, z);
                  bool clear_way = true;
                  for (int t = 0; t <= steps && clear_way; ++t) {
                    const double f = static_cast<double>(t) / steps;
                    const int l = static_cast<int>(std::lround(line - d * (1.0 - f))), q = static_cast<int>(std::lround(first + e * (1.0 - f)));
                    clear_way = allowed[raster.id(l, q)];
                  }
                  clear_way = clear_way && shank_clear(from_point, to_point);
                  if (clear_way) {
                    side = d;
                    ahead = e;
                  }
                }
            const Vec3 start = raster.point(line, entry, z), end = raster.point(line, last, z);
            const Vec3 along = (end - start).normalized();
            const double length = (end - start).norm();
            // how low a link may come down fast over a node: the level on a pass's node
            const auto free_over = [&](int l, int q) {
              return on_pass[raster.id(l, q)] ? z : footprint_now(standing, grid, raster.i(l, q), raster.j(l, q), r);
            };
            if (free_entry) {
              if (!stay_down(start))
                writer.link(start, clear, grid, options.link_clearance, safe_z, cut.plunge_feed, free_over(line, entry));
            } else if (side) {
              const Vec3 aside = raster.point(line - side, first + ahead, z);
              if (!stay_down(aside))
                writer.link(aside, clear, grid, options.link_clearance, safe_z, cut.plunge_feed,
                            free_over(line - side, first + ahead));
              writer.feed(start, cut.feed);
              lower_under_segment(material, grid, aside, start, r);
              lower_under_segment(standing, grid, aside, start, r_cleared);
            } else {
              if (length < 2.0 * h) return;  // a pocket too small to ramp into: left, measured by the finishing
              const double above =
                  footprint_now(standing, grid, raster.i(line, entry), raster.j(line, entry), r) + 0.1;
              const double ramp = (above - z) / tan_ramp;
              writer.link(Vec3(start.x(), start.y(), above), clear, grid, options.link_clearance, safe_z, cut.plunge_feed,
                          above - 0.1);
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
            for (int q = std::min(entry, last); q <= std::max(entry, last); ++q) on_pass[raster.id(line, q)] = 1;
            lower_under_segment(material, grid, start, end, r);
            lower_under_segment(standing, grid, start, end, r_cleared);
            ++result.path.passes;
      };
      struct Pass {
        int line, run_begin, first, last;
      };
      std::vector<Pass> sweep_passes;  // the sweep's passes, as the material stands before it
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
            sweep_passes.push_back({line, run_begin, first, last});
          }
        }
      }
      // The passes in cells (a boustrophedon decomposition): a cell is a chain of passes on lines
      // a step-over apart (a line apart in the clean-up), each overlapping the one before and no
      // other pass of either line, so that the tool goes from one to the next along the line it
      // has just cut (stay-down and side entries) instead of over the islands between. The cells
      // are cut one after the other, the nearest first.
      const int line_step = cleanup ? 1 : step_nodes;
      std::vector<std::vector<std::size_t>> cells;
      std::vector<std::size_t> cell_of(sweep_passes.size(), 0);
      const auto overlap = [](const Pass& a, const Pass& b) { return a.first <= b.last && b.first <= a.last; };
      std::size_t previous_begin = 0, previous_end = 0;  // the passes of the line before
      for (std::size_t a = 0; a < sweep_passes.size();) {
        std::size_t b = a;
        while (b < sweep_passes.size() && sweep_passes[b].line == sweep_passes[a].line) ++b;
        const bool next_line =
            previous_end > previous_begin && sweep_passes[a].line - sweep_passes[previous_begin].line == line_step;
        for (std::size_t q = a; q < b; ++q) {
          std::size_t match = 0;
          int matches = 0;
          for (std::size_t o = previous_begin; next_line && o < previous_end; ++o)
            if (overlap(sweep_passes[o], sweep_passes[q])) {
              match = o;
              ++matches;
            }
          int others = 0;
          for (std::size_t o = a; matches == 1 && o < b; ++o) others += overlap(sweep_passes[match], sweep_passes[o]);
          if (matches == 1 && others == 1 && cells[cell_of[match]].back() == match) {
            cell_of[q] = cell_of[match];
            cells[cell_of[q]].push_back(q);
          } else {
            cell_of[q] = cells.size();
            cells.push_back({q});
          }
        }
        previous_begin = a;
        previous_end = b;
        a = b;
      }
      std::vector<char> done(cells.size(), 0);
      for (std::size_t n = 0; n < cells.size(); ++n) {
        std::size_t next = 0;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t c = 0; c < cells.size(); ++c) {
          if (done[c]) continue;
          const Pass& head = sweep_passes[cells[c].front()];
          const Vec3 at = raster.point(head.line, head.first, z);
          const double d = writer.started() ? std::hypot(at.x() - writer.position().x(), at.y() - writer.position().y()) : 0.0;
          if (d < best) {
            best = d;
            next = c;
          }
        }
        done[next] = 1;
        for (const std::size_t q : cells[next]) {
          Pass pass = sweep_passes[q];
          if (cleanup) {
            // what the passes before left of it, as the material stands now
            while (pass.first <= pass.last && !needed(pass.line, pass.first)) ++pass.first;
            while (pass.last >= pass.first && !needed(pass.line, pass.last)) --pass.last;
            if (pass.first > pass.last) continue;
          }
          cut_pass(pass.line, pass.run_begin, pass.first, pass.last);
        }
      }
    }
  }
  writer.retract(safe_z);
  return result;
}

}  // namespace rotomill::toolpath_detail
