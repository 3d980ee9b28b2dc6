// SPDX-License-Identifier: GPL-3.0-or-later
// Finishing: a raster of passes along X over the surface the step exposes, zigzag, with the
// step-over from the scallop height. The tip follows the drop-cutter envelope of the cutter over
// the target, raised wherever a section of the assembly would meet material or a held zone:
//   * sections wider than the cutter (taper, shank, holder) stay out of the material the
//     roughing left (the finishing only lowers it);
//   * sections no wider than the cutter (the neck) follow in the cutter's own cut through the
//     allowance; they stay out of any material thicker than that (what the roughing could not
//     reach).
// Every pass is drawn as lines that stay at or above the tip heights of every node they span.
#include "toolpath/toolpath_detail.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

namespace rotomill::toolpath_detail {

namespace {

// Greedy line simplification of one pass: from each kept node, the longest run of nodes whose tip
// heights all lie on or below the chord, and within `tolerance` of it. A step steeper than
// `steep` between two nodes ends a run, so both its nodes are kept (the pass turns it into a
// staircase); so does a node flagged in `anchor` (the pass comes down onto it from above).
std::vector<int> simplify_pass(const std::vector<double>& z, const std::vector<char>& anchor, double tolerance,
                               double steep) {
  const int n = static_cast<int>(z.size());
  std::vector<int> keep{0};
  int a = 0;
  while (a < n - 1) {
    int best = a + 1;
    for (int b = a + 2; b < n && b - a <= 400; ++b) {
      if (std::abs(z[b] - z[b - 1]) > steep || anchor[b - 1]) break;
      bool ok = true;
      for (int c = a + 1; c < b && ok; ++c) {
        const double line = z[a] + (z[b] - z[a]) * (c - a) / (b - a);
        ok = line >= z[c] - 1e-9 && line <= z[c] + tolerance;
      }
      if (!ok) break;
      best = b;
    }
    keep.push_back(best);
    a = best;
  }
  return keep;
}

}  // namespace

FinishingMaps finishing_maps(const Mesh& target, const std::vector<double>& target_top, const std::vector<char>& removed,
                             const StepGrid& grid, const ToolAssembly& tool, const ToolpathOptions& options) {
  const double r = tool.radius(), h = grid.shape.spacing;
  const std::size_t n = grid.size();
  FinishingMaps maps;
  std::vector<double> flag(n);
  for (std::size_t k = 0; k < n; ++k) flag[k] = removed[k] ? 1.0 : 0.0;
  const std::vector<double> grown = disc_max(flag, grid, r + options.finish_margin);
  maps.in_reach.resize(n);
  for (std::size_t k = 0; k < n; ++k) maps.in_reach[k] = grown[k] > 0.5;
  // The drop-cutter where the passes may go: the raster's region, and the nodes between its rows
  // that a step-over along the surface feeds through (within a step-over of the region).
  const double step_over = scallop_step_over(r, options.scallop);
  const std::vector<double> wider = disc_max(flag, grid, r + options.finish_margin + step_over + h);
  std::vector<char> near_region(n);
  for (std::size_t k = 0; k < n; ++k) near_region[k] = wider[k] > 0.5;
  maps.drop = cutter_floor(target, tool, 0.0, grid, &near_region);
  // What the neck may pass through: the allowance the roughing left on the target (within the
  // allowance and a node of the target's top, sideways and above).
  maps.target_near = disc_max(target_top, grid, options.stock_allowance + h);
  return maps;
}

namespace {

// From the tip at one node to the tip at a neighbouring node: a step steeper than `steep` is taken
// as a staircase, at the higher node's height over the lower one, since a straight line across it
// would cut the corner of the envelope between them (the drop-cutter is exact at the nodes only).
void feed_to_neighbour(PathWriter& writer, const Vec3& from, const Vec3& to, double steep, double feed) {
  if (std::abs(to.z() - from.z()) > steep) {
    const Vec3& lower = to.z() < from.z() ? to : from;
    writer.feed(Vec3(lower.x(), lower.y(), std::max(from.z(), to.z())), feed);
  }
  writer.feed(to, feed);
}

// What one raster of passes needs besides the region it covers and the tip heights.
struct RasterContext {
  const StepGrid& grid;
  const ToolAssembly& tool;
  const std::vector<double>& material;    // the material's top as the raster finds it
  const std::vector<double>& neck_clear;  // tip height at which the neck clears `material` (sections from the flutes' top)
  const std::vector<double>& clear;       // links' heights
  const std::vector<double>& zone_floor;
  const std::vector<char>& walkable;      // nodes a link may go through at the tip heights, over the surface
  double safe_z;
  const ToolpathOptions& options;
};

// One raster of passes along X over `region`, zigzag, at the tip heights `tip`: appended to
// `writer`; the nodes the passes go through are flagged in `visited` (2: the tool came down onto
// the node from above, its flutes cutting the whole column).
void raster_passes(const RasterContext& c, const std::vector<char>& region, const std::vector<double>& tip,
                   PathWriter& writer, FinishingResult& result, std::vector<char>& visited) {
  const StepGrid& grid = c.grid;
  const ToolpathOptions& options = c.options;
  const CuttingData& cut = c.tool.cutting;
  const double r = c.tool.radius(), h = grid.shape.spacing;
  const std::vector<double>& neck_clear = c.neck_clear;
  const auto from_above = [&](std::size_t k) { return neck_clear[k] > tip[k] + 1e-9; };
  const int row_nodes = std::max(1, static_cast<int>(std::floor(scallop_step_over(r, options.scallop) / h + 1e-9)));
  const int nx = grid.shape.nx, ny = grid.shape.ny;
  int previous_row = -1, previous_i = -1;
  // From the end of the last run to the start of the next over the surface, when that is short:
  // along the last run's row, then across the rows, node by node at the tip heights (a steep
  // step as a staircase, as on a pass), over nodes of `walkable` only (every node there has a
  // safe tip) that the neck may come to sideways.
  const int max_walk = static_cast<int>(std::ceil(options.finishing_walk / h));
  const auto walk_to = [&](int to_i, int to_j, int from_i, int from_j) {
    if (from_j < 0 || to_j < from_j || to_j - from_j > row_nodes || std::abs(to_i - from_i) + to_j - from_j > max_walk)
      return false;
    std::vector<std::pair<int, int>> path;
    for (int i = from_i; i != to_i;) path.emplace_back(i += to_i > from_i ? 1 : -1, from_j);
    for (int jj = from_j + 1; jj <= to_j; ++jj) path.emplace_back(to_i, jj);
    for (const auto& [i, jj] : path) {
      const std::size_t k = grid.id(i, jj);
      if (!c.walkable[k] || from_above(k)) return false;
    }
    int pi = from_i, pj = from_j;
    for (const auto& [i, jj] : path) {
      const double za = tip[grid.id(pi, pj)], zb = tip[grid.id(i, jj)];
      feed_to_neighbour(writer, Vec3(grid.x(pi), grid.y(pj), za), Vec3(grid.x(i), grid.y(jj), zb), h, cut.feed);
      visited[grid.id(i, jj)] = 1;
      pi = i;
      pj = jj;
    }
    return true;
  };
  bool forward = true;
  for (int j = 0; j < ny; j += row_nodes) {
    // Runs of the region along the row, walked in the row's direction.
    std::vector<std::pair<int, int>> runs;
    for (int i = 0; i < nx;) {
      if (!region[grid.id(i, j)]) {
        ++i;
        continue;
      }
      const int begin = i;
      while (i < nx && region[grid.id(i, j)]) ++i;
      runs.emplace_back(begin, i - 1);
    }
    if (runs.empty()) continue;
    if (!forward) {
      std::reverse(runs.begin(), runs.end());
      for (auto& run : runs) std::swap(run.first, run.second);
    }
    for (const auto& [from, to] : runs) {
      const int step = from <= to ? 1 : -1;
      std::vector<int> nodes;
      for (int i = from; i != to + step; i += step) {
        nodes.push_back(i);
        visited[grid.id(i, j)] = 1;
      }
      std::vector<double> z(nodes.size());
      for (std::size_t q = 0; q < nodes.size(); ++q) z[q] = tip[grid.id(nodes[q], j)];
      const Vec3 start(grid.x(nodes.front()), grid.y(j), z.front());
      // Step over along the surface to the next row when it starts where the last one ended.
      bool adjacent = previous_row >= 0 && j - previous_row == row_nodes && std::abs(nodes.front() - previous_i) <= 1;
      // (only over nodes of the region the neck may come to sideways; else the link comes down from above)
      for (int jj = previous_row + 1; adjacent && jj < j; ++jj)
        adjacent = region[grid.id(previous_i, jj)] && !from_above(grid.id(previous_i, jj));
      adjacent = adjacent && !from_above(grid.id(nodes.front(), j));
      if (adjacent) {
        for (int jj = previous_row + 1; jj < j; ++jj) {
          writer.feed(Vec3(grid.x(previous_i), grid.y(jj), tip[grid.id(previous_i, jj)]), cut.feed);
          visited[grid.id(previous_i, jj)] = 1;
        }
        writer.feed(start, cut.feed);
      } else if (!walk_to(nodes.front(), j, previous_i, previous_row)) {
        writer.link(start, c.clear, grid, options.link_clearance, c.safe_z, cut.plunge_feed,
                    std::max(clear_at(c.material, grid, c.tool, start.x(), start.y()),
                             c.zone_floor[grid.id(nodes.front(), j)]));
      }
      // A steep step between two nodes is taken as a staircase, at the higher node's height over
      // the lower one: a straight line across it would cut the corner of the envelope between
      // them (the drop-cutter is exact at the nodes only).
      std::vector<char> anchor(nodes.size());
      for (std::size_t q = 0; q < nodes.size(); ++q) anchor[q] = from_above(grid.id(nodes[q], j));
      int last = 0;
      double column_top = anchor[0] ? neck_clear[grid.id(nodes[0], j)] : z[0];  // the flutes' column at the current node is cut up to here
      for (const int q : simplify_pass(z, anchor, options.simplify_tolerance, h)) {
        if (anchor[q]) {
          // From above: up where the tool stands (in its own column, then above it, where the
          // neck clears everything), across at a height no node between is above, and down.
          double over = neck_clear[grid.id(nodes[q], j)];
          for (int b = last; b <= q; ++b) over = std::max(over, z[b]);
          const double x_last = grid.x(nodes[last]), x_q = grid.x(nodes[q]);
          writer.rapid(Vec3(x_last, grid.y(j), std::min(over, std::max(column_top, z[last]))));
          writer.feed(Vec3(x_last, grid.y(j), over), cut.feed);
          writer.feed(Vec3(x_q, grid.y(j), over), cut.feed);
          // the side of the column at the feed, the last of the allowance under the cutter at the plunge feed
          const double bottom_band = z[q] + options.stock_allowance + r;
          if (over > bottom_band) writer.feed(Vec3(x_q, grid.y(j), bottom_band), cut.feed);
          writer.feed(Vec3(x_q, grid.y(j), z[q]), cut.plunge_feed);
          visited[grid.id(nodes[q], j)] = 2;
          ++result.path.plunges;
          column_top = over;
          last = q;
          continue;
        }
        column_top = -std::numeric_limits<double>::infinity();
        const Vec3 to(grid.x(nodes[q]), grid.y(j), z[q]);
        if (q == last + 1)
          feed_to_neighbour(writer, Vec3(grid.x(nodes[last]), grid.y(j), z[last]), to, h, cut.feed);
        else
          writer.feed(to, cut.feed);
        last = q;
      }
      ++result.path.passes;
      previous_row = j;
      previous_i = nodes.back();
    }
    forward = !forward;
  }
}

// Lowers `material` under the flutes of a raster that went through the nodes `visited` at the
// tip heights `tip` (at most `lift` above them: the passes' lines): at a node within the
// cutter's radius of a visited one, down to the ball's surface there, where the material's top
// lies within the flutes' length above the tip (the whole column is then in the cut; above the
// flutes the height map cannot say what is left), or anywhere where the tool came down onto the
// node from above. Returns the rows it lowered a node of (1) or not (0).
std::vector<char> lower_under_flutes(std::vector<double>& material, const std::vector<char>& visited,
                                     const std::vector<double>& tip, const StepGrid& grid, const ToolAssembly& tool,
                                     double lift) {
  const double r = tool.radius(), h = grid.shape.spacing;
  const bool ball = tool.kind == CutterKind::ball;
  const int w = static_cast<int>(std::floor(r / h + 1e-9));
  std::vector<double> below(static_cast<std::size_t>((2 * w + 1) * (2 * w + 1)), -1.0);  // the cutter's bottom above the tip, per offset (-1: outside)
  // A node stands for the material within half a cell diagonal of it (the sections' checks take
  // it so): it is lowered only where the cutter covers all of that, to the cutter's highest
  // bottom over it.
  const double half_diagonal = 0.5 * std::sqrt(2.0) * h;
  for (int dj = -w; dj <= w; ++dj)
    for (int di = -w; di <= w; ++di) {
      const double d = std::sqrt(static_cast<double>(di * di + dj * dj)) * h + half_diagonal;
      if (d > r) continue;
      below[static_cast<std::size_t>((dj + w) * (2 * w + 1) + di + w)] = ball ? r - std::sqrt(std::max(0.0, r * r - d * d)) : 0.0;
    }
  const int nx = grid.shape.nx, ny = grid.shape.ny;
  std::vector<char> changed(static_cast<std::size_t>(ny), 0);
  // Whether a node is lowered depends on how low the visits before left it, so every node takes
  // the visits in the same order (rows, then columns) whatever the bands: bands of rows in
  // parallel, each taking the visits within the cutter's reach of its rows.
  const int band = std::max(16, (ny + 31) / 32);
  tbb::parallel_for(0, (ny + band - 1) / band, [&](int bk) {
    const int b0 = bk * band, b1 = std::min(ny, b0 + band);
    for (int j = std::max(0, b0 - w); j < std::min(ny, b1 + w); ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t p = grid.id(i, j);
        if (!visited[p]) continue;
        const double t = tip[p] + lift;
        for (int jj = std::max(b0, j - w); jj <= std::min(b1 - 1, j + w); ++jj) {
          const int dj = jj - j;
          double* row = &material[grid.id(0, jj)];
          for (int di = std::max(-w, -i); di <= std::min(w, nx - 1 - i); ++di) {
            const double b = below[static_cast<std::size_t>((dj + w) * (2 * w + 1) + di + w)];
            if (b < 0.0) continue;
            double& m = row[i + di];
            if (m > t + b && (m <= t + tool.flute_length || visited[p] == 2)) {
              m = t + b;
              changed[jj] = 1;
            }
          }
        }
      }
  });
  return changed;
}

// The rows within `reach` rows of a flagged one, as windows [begin, end) of whole rows.
std::vector<std::pair<int, int>> row_windows(const std::vector<char>& rows, int reach) {
  std::vector<std::pair<int, int>> windows;
  const int ny = static_cast<int>(rows.size());
  for (int j = 0; j < ny; ++j) {
    if (!rows[j]) continue;
    const int begin = std::max(0, j - reach), end = std::min(ny, j + reach + 1);
    if (!windows.empty() && begin <= windows.back().second)
      windows.back().second = std::max(windows.back().second, end);
    else
      windows.emplace_back(begin, end);
  }
  return windows;
}

}  // namespace

FinishingResult plan_finishing(const FinishingMaps& maps, const std::vector<double>& material,
                               const std::vector<char>& removed, const StepGrid& grid, const ToolAssembly& tool,
                               const std::vector<double>& zone_floor, double safe_z, const ToolpathOptions& options) {
  FinishingResult result;
  result.path.operation = "finishing";
  result.path.tool = tool.number;
  const double r = tool.radius(), h = grid.shape.spacing;
  const std::vector<double>& drop = maps.drop;
  const std::size_t n = grid.size();
  // The sections wider than the cutter, and the links' heights (on blocks of four nodes: links
  // only need to pass above), side by side.
  std::vector<double> wide, clear_sections;
  tbb::parallel_invoke([&] { wide = sections_floor(material, grid, tool, tool.flute_length, r + 1e-9); },
                       [&] { clear_sections = sections_floor(material, grid, tool, 0.0, -1.0, 1e9, false, 4.0 * h); });
  std::vector<double> clear(n);
  for (std::size_t k = 0; k < n; ++k) clear[k] = std::max(clear_sections[k], zone_floor[k]);
  // Anything thicker than the allowance, such as stock the roughing could not reach or the
  // terraces its levels leave on a steep wall, the neck must stay out of. Where the neck would
  // meet material the flutes have not cut from above (a wall's allowance higher than the flutes
  // are long, beside or ahead of the tip: the neck is barely thinner than the cutter, so it never
  // follows the flutes sideways or upwards into it), the node is reached from above, the flutes
  // first: up to the height at which the neck clears everything there, across, and down onto the
  // node, the neck then following in the flutes' own column.
  const std::vector<double>& target_near = maps.target_near;
  // On `on` (the grid or a window of its rows; `top` and target_near's rows there).
  const auto neck_maps_on = [&](const std::vector<double>& top, const StepGrid& on, std::vector<double>& narrow,
                                std::vector<double>& neck_clear) {
    const std::size_t first = static_cast<std::size_t>(std::lround((on.shape.y0 - grid.shape.y0) / h)) * grid.shape.nx;
    std::vector<double> beyond_allowance(top.size());
    for (std::size_t k = 0; k < top.size(); ++k)
      beyond_allowance[k] = top[k] > target_near[first + k] + options.stock_allowance + h ? top[k] : HeightMap::empty;
    tbb::parallel_invoke(
        [&] { narrow = sections_floor(beyond_allowance, on, tool, tool.flute_length, -1.0, r + 1e-9, false); },
        [&] { neck_clear = sections_floor(top, on, tool, tool.flute_length, -1.0, r + 1e-9, false); });
  };
  const auto neck_maps = [&](const std::vector<double>& top, std::vector<double>& narrow, std::vector<double>& neck_clear) {
    neck_maps_on(top, grid, narrow, neck_clear);
  };
  std::vector<double> narrow, neck_clear;
  neck_maps(material, narrow, neck_clear);
  // The neck's maps reach `reach` rows (the neck's radius and half a cell diagonal, and a row to
  // spare): where the flutes lowered nothing within that, they stand as they were, so only the
  // windows of rows about the lowered ones are made again (the maps there are the same as made
  // whole: each value depends on the rows within its reach only).
  const int reach = static_cast<int>(std::ceil((r + 0.5 * std::sqrt(2.0) * h) / h)) + 2;
  const auto update_neck_maps = [&](const std::vector<double>& top, const std::vector<char>& lowered_rows) {
    const std::size_t nx = static_cast<std::size_t>(grid.shape.nx);
    for (const auto& [begin, end] : row_windows(lowered_rows, reach)) {
      // the window with `reach` more rows each side, of which its own rows are kept
      const int from = std::max(0, begin - reach), to = std::min(grid.shape.ny, end + reach);
      StepGrid window = grid;
      window.shape.y0 = grid.y(from);
      window.shape.ny = to - from;
      const std::vector<double> part(top.begin() + static_cast<std::ptrdiff_t>(nx * from),
                                     top.begin() + static_cast<std::ptrdiff_t>(nx * to));
      std::vector<double> part_narrow, part_neck;
      neck_maps_on(part, window, part_narrow, part_neck);
      const std::ptrdiff_t skip = static_cast<std::ptrdiff_t>(nx * (begin - from)), count = static_cast<std::ptrdiff_t>(nx * (end - begin));
      std::copy(part_narrow.begin() + skip, part_narrow.begin() + skip + count, narrow.begin() + static_cast<std::ptrdiff_t>(nx * begin));
      std::copy(part_neck.begin() + skip, part_neck.begin() + skip + count, neck_clear.begin() + static_cast<std::ptrdiff_t>(nx * begin));
    }
  };
  std::vector<double> tip(n);
  for (std::size_t k = 0; k < n; ++k) tip[k] = std::max({drop[k], wide[k], narrow[k], zone_floor[k]});
  // The raster covers the exposed surface grown by the cutter's radius and the margin. Nodes
  // where a held zone keeps the tool above the safe height are out of it: the links at the safe
  // height could not reach them.
  std::vector<char> region(n);
  for (std::size_t k = 0; k < n; ++k)
    region[k] = maps.in_reach[k] && drop[k] > HeightMap::empty && zone_floor[k] <= safe_z - options.link_clearance;

  result.visited.assign(n, 0);
  PathWriter writer(result.path);
  std::vector<double> cut_material = material;
  std::vector<char> visited(n);
  raster_passes({grid, tool, material, neck_clear, clear, zone_floor, region, safe_z, options}, region, tip, writer, result,
                visited);
  // Rest rasters: the flutes of each raster cut the terraces and corners that kept the neck of
  // the next nodes above the surface; another raster then goes over the nodes whose tip may now
  // come lower (by more than the scallop), until none may.
  for (int pass = 0; pass < options.finishing_rest_rasters; ++pass) {
    const std::vector<char> lowered_rows = lower_under_flutes(cut_material, visited, tip, grid, tool, options.simplify_tolerance);
    for (std::size_t k = 0; k < n; ++k) result.visited[k] |= visited[k] ? 1 : 0;
    update_neck_maps(cut_material, lowered_rows);
    std::vector<char> rest(n, 0);
    std::size_t count = 0;
    std::vector<double> lower = tip;
    for (std::size_t k = 0; k < n; ++k) {
      if (!region[k]) continue;
      const double z = std::max({drop[k], wide[k], narrow[k], zone_floor[k]});
      if (z < tip[k] - options.scallop) {
        lower[k] = z;
        rest[k] = 1;
        ++count;
      }
    }
    if (count == 0) break;
    std::fill(visited.begin(), visited.end(), 0);
    raster_passes({grid, tool, cut_material, neck_clear, clear, zone_floor, region, safe_z, options}, rest, lower, writer,
                  result, visited);
    tip = std::move(lower);
  }
  for (std::size_t k = 0; k < n; ++k) result.visited[k] |= visited[k] ? 1 : 0;
  writer.retract(safe_z);

  // What the assembly cannot reach: where it stays above the cutter's envelope.
  for (std::size_t k = 0; k < n; ++k) {
    if (!removed[k] || drop[k] <= HeightMap::empty) continue;
    const double excess = tip[k] - drop[k];
    if (excess > options.scallop) {
      result.unreached.area += h * h;
      result.unreached.volume += excess * h * h;
      result.unreached.max_depth = std::max(result.unreached.max_depth, excess);
    } else if (material[k] > HeightMap::empty) {
      result.thickest_cut = std::max(result.thickest_cut, material[k] - tip[k]);
    }
  }
  // The stick-out that would let the holder reach everything (the other sections permitting).
  const std::vector<ProfileSection> profile = tool_profile(tool);
  const std::vector<double> holder_reach = disc_max(material, grid, profile.back().max_radius());
  for (std::size_t k = 0; k < n; ++k)
    if (removed[k] && drop[k] > HeightMap::empty && holder_reach[k] > HeightMap::empty)
      result.unreached.stick_out_needed = std::max(result.unreached.stick_out_needed, holder_reach[k] - drop[k]);

  result.tip = std::move(tip);
  return result;
}

}  // namespace rotomill::toolpath_detail
