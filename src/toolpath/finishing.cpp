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

FinishingResult plan_finishing(const FinishingMaps& maps, const std::vector<double>& material,
                               const std::vector<char>& removed, const StepGrid& grid, const ToolAssembly& tool,
                               const std::vector<double>& zone_floor, double safe_z, const ToolpathOptions& options) {
  FinishingResult result;
  result.path.operation = "finishing";
  result.path.tool = tool.number;
  const double r = tool.radius(), h = grid.shape.spacing;
  const CuttingData& cut = tool.cutting;
  const std::vector<double>& drop = maps.drop;
  const std::vector<double> wide = sections_floor(material, grid, tool, tool.flute_length, r + 1e-9);
  const std::size_t n = grid.size();
  // Anything thicker than the allowance, such as stock the roughing could not reach, the neck
  // must stay out of.
  const std::vector<double>& target_near = maps.target_near;
  std::vector<double> beyond_allowance(n);
  for (std::size_t k = 0; k < n; ++k)
    beyond_allowance[k] = material[k] > target_near[k] + options.stock_allowance + h ? material[k] : HeightMap::empty;
  const std::vector<double> narrow =
      sections_floor(beyond_allowance, grid, tool, tool.flute_length, -1.0, r + 1e-9, false);
  // The links' heights: on blocks of four nodes (links only need to pass above).
  const std::vector<double> clear_sections = sections_floor(material, grid, tool, 0.0, -1.0, 1e9, false, 4.0 * h);
  // Where the neck would meet material the flutes have not cut from above: a wall's allowance
  // higher than the flutes are long, beside or ahead of the tip (the neck is barely thinner than
  // the cutter, so it never follows the flutes sideways or upwards into it). Such nodes are
  // reached from above, the flutes first: up to the height at which the neck clears everything
  // there, across, and down onto the node, the neck then following in the flutes' own column.
  const std::vector<double> neck_clear = sections_floor(material, grid, tool, tool.flute_length, -1.0, r + 1e-9, false);
  std::vector<double> tip(n), clear(n);
  const auto from_above = [&](std::size_t k) { return neck_clear[k] > tip[k] + 1e-9; };
  for (std::size_t k = 0; k < n; ++k) {
    tip[k] = std::max({drop[k], wide[k], narrow[k], zone_floor[k]});
    clear[k] = std::max(clear_sections[k], zone_floor[k]);
  }
  // The raster covers the exposed surface grown by the cutter's radius and the margin.
  std::vector<char> region(n);
  // Nodes where a held zone keeps the tool above the safe height are out of the raster: the
  // links at the safe height could not reach them.
  for (std::size_t k = 0; k < n; ++k)
    region[k] = maps.in_reach[k] && drop[k] > HeightMap::empty && zone_floor[k] <= safe_z - options.link_clearance;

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

  result.visited.assign(n, 0);
  PathWriter writer(result.path);
  const int row_nodes = std::max(1, static_cast<int>(std::floor(scallop_step_over(r, options.scallop) / h + 1e-9)));
  const int nx = grid.shape.nx, ny = grid.shape.ny;
  int previous_row = -1, previous_i = -1;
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
        result.visited[grid.id(i, j)] = 1;
      }
      std::vector<double> z(nodes.size());
      for (std::size_t q = 0; q < nodes.size(); ++q) z[q] = tip[grid.id(nodes[q], j)];
      const Vec3 start(grid.x(nodes.front()), grid.y(j), z.front());
      // Step over along the surface to the next row when it starts where the last one ended.
      bool adjacent = previous_row >= 0 && j - previous_row == row_nodes && std::abs(nodes.front() - previous_i) <= 1;
      // (only over nodes the neck may come to sideways; else the link comes down from above)
      for (int jj = previous_row + 1; adjacent && jj < j; ++jj) adjacent = !from_above(grid.id(previous_i, jj));
      adjacent = adjacent && !from_above(grid.id(nodes.front(), j));
      if (adjacent) {
        for (int jj = previous_row + 1; jj < j; ++jj)
          writer.feed(Vec3(grid.x(previous_i), grid.y(jj), tip[grid.id(previous_i, jj)]), cut.feed);
        writer.feed(start, cut.feed);
      } else {
        writer.link(start, clear, grid, options.link_clearance, safe_z, cut.plunge_feed,
                    std::max(clear_at(material, grid, tool, start.x(), start.y()), zone_floor[grid.id(nodes.front(), j)]));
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
          for (int c = last; c <= q; ++c) over = std::max(over, z[c]);
          const double x_last = grid.x(nodes[last]), x_q = grid.x(nodes[q]);
          writer.rapid(Vec3(x_last, grid.y(j), std::min(over, std::max(column_top, z[last]))));
          writer.feed(Vec3(x_last, grid.y(j), over), cut.feed);
          writer.feed(Vec3(x_q, grid.y(j), over), cut.feed);
          // the side of the column at the feed, the last of the allowance under the cutter at the plunge feed
          const double bottom_band = z[q] + options.stock_allowance + r;
          if (over > bottom_band) writer.feed(Vec3(x_q, grid.y(j), bottom_band), cut.feed);
          writer.feed(Vec3(x_q, grid.y(j), z[q]), cut.plunge_feed);
          ++result.path.plunges;
          column_top = over;
          last = q;
          continue;
        }
        column_top = -std::numeric_limits<double>::infinity();
        if (q == last + 1 && std::abs(z[q] - z[last]) > h) {
          const bool down = z[q] < z[last];
          const int at = down ? q : last;
          writer.feed(Vec3(grid.x(nodes[at]), grid.y(j), std::max(z[q], z[last])), cut.feed);
        }
        writer.feed(Vec3(grid.x(nodes[q]), grid.y(j), z[q]), cut.feed);
        last = q;
      }
      ++result.path.passes;
      previous_row = j;
      previous_i = nodes.back();
    }
    forward = !forward;
  }
  writer.retract(safe_z);
  result.tip = std::move(tip);
  return result;
}

}  // namespace rotomill::toolpath_detail
