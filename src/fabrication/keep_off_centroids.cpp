// SPDX-License-Identifier: GPL-3.0-or-later
// Keeping a side step's H off the centroids of the neighbouring charts' faces along chart borders
// (fabrication.h, keep_off_protected_centroids): faces larger than the grid's cells, steep in the
// step's frame, whose centroid the interpolated H would leave in the removal region.
#include "rotomill/fabrication.h"

#include <algorithm>
#include <array>
#include <limits>
#include <utility>
#include <vector>

namespace rotomill {

namespace {

// The grid triangle holding (x, y), split as HeightGrid::height splits the cells (along the
// (i, j)-(i+1, j+1) diagonal): its corner indices and barycentric weights. False outside the grid.
bool grid_triangle(const HeightGrid& g, double x, double y, std::array<std::size_t, 3>& corner, std::array<double, 3>& weight) {
  const double u = (x - g.x0) / g.spacing, v = (y - g.y0) / g.spacing;
  if (!(u >= 0.0 && v >= 0.0 && u <= g.nx - 1 && v <= g.ny - 1)) return false;
  const int i = std::min(static_cast<int>(u), g.nx - 2);
  const int j = std::min(static_cast<int>(v), g.ny - 2);
  const double fu = u - i, fv = v - j;
  auto at = [&](int di, int dj) { return static_cast<std::size_t>(i + di) + static_cast<std::size_t>(g.nx) * (j + dj); };
  // the two triangles of a cell share the (i, j)-(i+1, j+1) diagonal
  if (fu >= fv) {
    corner = {at(0, 0), at(1, 0), at(1, 1)};
    weight = {1.0 - fu, fu - fv, fv};
  } else {
    corner = {at(0, 0), at(0, 1), at(1, 1)};
    weight = {1.0 - fv, fv - fu, fu};
  }
  return true;
}

}  // namespace

int keep_off_protected_centroids(HeightGrid& heights, const Mesh& part, const std::vector<Vec3>& centroids,
                                 const std::vector<int>& protect, const std::vector<int>& keep,
                                 const RemovalDomain& domain, const FabricationOptions& options) {
  const std::size_t count = heights.z.size();
  std::array<std::size_t, 3> corner{};
  std::array<double, 3> weight{};
  // The faces to keep reaching, by the grid points their centroid hangs on (holds): the tops of
  // the bands at a centroid may rise only as long as the face still counts as reached there
  // (within conflict_tolerance of the removal region, wherever the solid passes in its bands).
  struct Hold {
    std::array<std::size_t, 3> corner;
    std::array<double, 3> weight;
    double slack;  // how much higher H at the centroid may go, mm
  };
  std::vector<Hold> holds;
  holds.reserve(keep.size());
  std::vector<std::vector<int>> holds_at;  // per touched grid point, the holds that hang on it
  std::vector<int> slot(count, -1);
  auto slot_of = [&](std::size_t p) {
    if (slot[p] < 0) {
      slot[p] = static_cast<int>(holds_at.size());
      holds_at.emplace_back();
    }
    return slot[p];
  };
  const bool bands = !heights.z_low.empty();
  std::vector<std::pair<int, double>> slack_log;  // (hold, slack before) of the face being raised
  for (int f : keep) {
    const Vec3& c = centroids[f];
    if (!grid_triangle(heights, c.x(), c.y(), corner, weight)) continue;
    // A face the solid may reach (its surface can pass as low as the bands' bottoms) is held.
    double low = 0.0, high = 0.0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t p = corner[k];
      low += weight[k] * (bands ? heights.z_low[p] : heights.z[p]);
      high += weight[k] * (bands ? std::max(heights.z_high[p], heights.z[p] + options.surface_tolerance) : heights.z[p]);
    }
    if (c.z() < low - options.conflict_tolerance) continue;
    // Its slack: how much higher the bands' tops may go at its centroid with the face still
    // counting as reached (a raise by u lifts a raised point's top by at most u).
    const double slack = c.z() + options.conflict_tolerance - high;
    holds.push_back({corner, weight, std::max(0.0, slack)});
    for (int k = 0; k < 3; ++k)
      if (weight[k] > 0.0) holds_at[slot_of(corner[k])].push_back(static_cast<int>(holds.size()) - 1);
  }
  // How far grid point p may rise before some hold runs out of slack.
  auto headroom = [&](std::size_t p) {
    double room = std::numeric_limits<double>::infinity();
    if (slot[p] < 0) return room;
    for (int h : holds_at[slot[p]]) {
      const Hold& hold = holds[h];
      for (int k = 0; k < 3; ++k)
        if (hold.corner[k] == p) room = std::min(room, hold.slack / hold.weight[k]);
    }
    return room;
  };
  // The protected faces in the given order (face order: the same whatever the threads).
  // The lowest the solid's surface may pass at grid point p.
  auto bottom = [&](std::size_t p) { return bands ? heights.z_low[p] : heights.z[p]; };
  int kept_off = 0;
  for (int f : protect) {
    const Vec3& c = centroids[f];
    if (!grid_triangle(heights, c.x(), c.y(), corner, weight)) continue;
    double low = 0.0;
    for (int k = 0; k < 3; ++k) low += weight[k] * bottom(corner[k]);
    if (c.z() < low - options.conflict_tolerance) continue;  // out of reach already
    const Face& t = part.faces[f];
    const double cap = std::min(domain.z_top, std::max({part.vertices[t[0]].z(), part.vertices[t[1]].z(), part.vertices[t[2]].z()}) +
                                                  options.protect_offset);
    // The freest corners first (most headroom, then most weight, then the lowest index), each
    // raised as far as the rest asks (the bottom of the bands at the centroid protect_offset
    // above it), its headroom (taken again after the corner before: a hold on two of them shares
    // its slack) and the cap allow. Undone if the centroid is not safely out of reach then, so
    // that no spike is left for nothing.
    const double wanted = c.z() + options.conflict_tolerance + options.surface_tolerance;
    std::array<int, 3> order{0, 1, 2};
    std::array<double, 3> room{};
    for (int k = 0; k < 3; ++k) room[k] = headroom(corner[k]);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      if (room[a] != room[b]) return room[a] > room[b];
      if (weight[a] != weight[b]) return weight[a] > weight[b];
      return corner[a] < corner[b];
    });
    struct Undo {
      std::size_t p;
      double z, low, high;
    };
    std::array<Undo, 3> undo{};
    int raised = 0;
    slack_log.clear();
    for (int k : order) {
      const std::size_t p = corner[k];
      const double rest = c.z() + options.protect_offset - low;
      if (!(rest > 0.0) || !(weight[k] > 1e-3)) continue;
      // the raise that lifts this corner's bottom by rest / weight, within its limits
      const double z_new = std::min({std::max(heights.z[p], bottom(p) + rest / weight[k] + options.surface_tolerance),
                                     heights.z[p] + headroom(p), std::max(heights.z[p], cap)});
      const double up = z_new - heights.z[p];
      if (!(up > 0.0)) continue;
      undo[raised++] = {p, heights.z[p], bands ? heights.z_low[p] : 0.0, bands ? heights.z_high[p] : 0.0};
      const double bottom_before = bottom(p);
      heights.z[p] = z_new;
      if (bands) {
        heights.z_low[p] = std::max(heights.z_low[p], z_new - options.surface_tolerance);
        heights.z_high[p] = std::max(heights.z_high[p], std::min(domain.z_top, z_new + options.surface_tolerance));
      }
      low += weight[k] * (bottom(p) - bottom_before);
      if (slot[p] >= 0)
        for (int hh : holds_at[slot[p]]) {
          Hold& hold = holds[hh];
          slack_log.emplace_back(hh, hold.slack);
          for (int j = 0; j < 3; ++j)
            if (hold.corner[j] == p) hold.slack = std::max(0.0, hold.slack - hold.weight[j] * up);
        }
    }
    if (low >= wanted) {
      ++kept_off;
      continue;
    }
    for (int u = raised - 1; u >= 0; --u) {
      heights.z[undo[u].p] = undo[u].z;
      if (bands) heights.z_low[undo[u].p] = undo[u].low, heights.z_high[undo[u].p] = undo[u].high;
    }
    for (auto it = slack_log.rbegin(); it != slack_log.rend(); ++it) holds[it->first].slack = it->second;
  }
  return kept_off;
}

}  // namespace rotomill
