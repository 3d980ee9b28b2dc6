// SPDX-License-Identifier: GPL-3.0-or-later
// Re-aiming side charts after the small-chart clean-up (an extension of paper 3.3.3): merging
// hands some faces to a chart whose direction cannot see them; a neighbouring direction often sees
// the whole enlarged chart.
#include "rotomill/charts.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"

#include <cmath>

namespace rotomill {

ReaimResult reaim_side_charts(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                              std::vector<int>& labels, int side_count, double max_turn_deg) {
  if (static_cast<int>(side_visibility.size()) != side_count)
    throw Error("reaim_side_charts: visibility sets do not match the side count");
  const auto adjacency = face_adjacency(working);
  const std::vector<Chart> charts = charts_of(working, adjacency, labels, side_count);
  const std::vector<Vec3> normals = face_normals(working);
  const std::vector<double> areas = face_areas(working);
  const std::vector<Vec3> directions = label_directions(side_count);
  const int max_turn = static_cast<int>(std::floor(max_turn_deg * side_count / 360.0 + 1e-9));
  ReaimResult result;
  for (const Chart& chart : charts) {
    if (chart.kind != ChartKind::side) continue;
    // Hidden area and fidelity (sum of a n.d, eq. 4's complement) of the chart for label l.
    auto measure = [&](int l) {
      double hidden = 0.0, fidelity = 0.0;
      for (int f : chart.faces) {
        if (!side_visibility[l].test(f)) hidden += areas[f];
        fidelity += areas[f] * normals[f].dot(directions[l]);
      }
      return std::pair{hidden, fidelity};
    };
    const auto [hidden0, fidelity0] = measure(chart.label);
    result.hidden_before += hidden0;
    if (hidden0 <= 0.0) continue;
    int best = chart.label;
    double best_hidden = hidden0, best_fidelity = fidelity0;
    for (int turn = 1; turn <= max_turn; ++turn)
      for (int sign : {-1, 1}) {
        const int l = ((chart.label + sign * turn) % side_count + side_count) % side_count;
        const auto [hidden, fidelity] = measure(l);
        // Less hidden area wins; at equal hidden area the better-aligned direction.
        if (hidden < best_hidden - 1e-12 * chart.area ||
            (std::abs(hidden - best_hidden) <= 1e-12 * chart.area && fidelity > best_fidelity)) {
          best = l, best_hidden = hidden, best_fidelity = fidelity;
        }
      }
    result.hidden_after += best_hidden - hidden0;  // corrected below to a total
    if (best != chart.label) {
      ++result.reaimed_charts;
      for (int f : chart.faces) labels[f] = best;
    }
  }
  result.hidden_after += result.hidden_before;
  return result;
}

}  // namespace rotomill
