// SPDX-License-Identifier: GPL-3.0-or-later
// Small-chart removal (paper 3.3.3): dissolve side charts below the area threshold into their
// neighbours, from the border inwards, preferring directions that see the face; when that leaves
// faces unseen, merge the chart whole into a neighbour turned to a direction that sees more.
#include "rotomill/charts.h"

#include "cleanup_detail.h"
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace rotomill {
namespace {

using cleanup_detail::Context;

void check_input(const Mesh& working, const std::vector<FaceBitset>& side_visibility, const std::vector<int>& labels,
                 const ChartOptions& options, int side_count) {
  const int num = working.num_faces();
  if (!(options.min_chart_area >= 0.0 && options.min_chart_area <= 1.0))
    throw InputError("--min-chart-area must be in [0, 1], got " + std::to_string(options.min_chart_area));
  if (!(options.merge_max_turn_deg >= 0.0 && options.merge_max_turn_deg <= 180.0))
    throw InputError("--merge-max-turn must be in [0, 180] degrees, got " + std::to_string(options.merge_max_turn_deg));
  if (static_cast<int>(labels.size()) != num)
    throw Error("remove_small_charts: " + std::to_string(labels.size()) + " labels for " + std::to_string(num) +
                " faces");
  if (static_cast<int>(side_visibility.size()) != side_count)
    throw Error("remove_small_charts: " + std::to_string(side_visibility.size()) + " visibility sets for " +
                std::to_string(side_count) + " side directions");
  for (const FaceBitset& set : side_visibility)
    if (set.size() != num) throw Error("remove_small_charts: visibility set size does not match the mesh");
  for (int l : labels)
    if (l < 0 || l > side_count + 1) throw Error("remove_small_charts: label " + std::to_string(l) + " out of range");
}

// Area of a chart that none of its side neighbours' directions sees: merging would orphan it.
double orphan_fraction(const Chart& chart, const std::vector<Chart>& charts, const std::vector<FaceBitset>& visibility,
                       const std::vector<double>& areas) {
  double orphan = 0.0;
  for (int f : chart.faces) {
    bool seen = false;
    for (int n : chart.neighbors)
      if (charts[n].kind == ChartKind::side && visibility[charts[n].label].test(f)) {
        seen = true;
        break;
      }
    if (!seen) orphan += areas[f];
  }
  return chart.area > 0.0 ? orphan / chart.area : 0.0;
}

}  // namespace

CleanupResult remove_small_charts(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                                  std::vector<int>& labels, const ChartOptions& options, int side_count) {
  check_input(working, side_visibility, labels, options, side_count);
  const int num = working.num_faces();
  const cleanup_detail::FaceData data(working, side_visibility, side_count);
  const Context context = data.context();
  const std::vector<std::array<int, 3>>& adjacency = data.adjacency;
  const std::vector<double>& areas = data.areas;
  const double total = data.total_area;
  // Largest turn of a neighbour's direction in a redirected merge, in labels.
  const int max_turn = options.redirect_merges
                           ? static_cast<int>(std::floor(options.merge_max_turn_deg * side_count / 360.0 + 1e-9))
                           : -1;

  const std::vector<int> input_labels = labels;
  CleanupResult result;
  result.threshold_area = options.min_chart_area * total;
  std::vector<Chart> charts = charts_of(working, adjacency, labels, side_count);
  result.charts_before = static_cast<int>(charts.size());
  cleanup_detail::Marks marks(num);

  auto side_neighbor = [&](int n) { return charts[n].kind == ChartKind::side; };
  // Each pass dissolves at least its first candidate, so the chart count drops every pass (the
  // faces join existing neighbours; no chart is created): at most charts_before passes.
  for (int guard = 0; guard <= result.charts_before; ++guard) {
    std::vector<int> small;
    for (const Chart& chart : charts)
      if (chart.kind == ChartKind::side && chart.area < result.threshold_area &&
          std::any_of(chart.neighbors.begin(), chart.neighbors.end(), side_neighbor) &&
          (options.max_orphan_fraction >= 1.0 ||
           orphan_fraction(chart, charts, side_visibility, areas) <= options.max_orphan_fraction))
        small.push_back(chart.id);
    if (small.empty()) break;
    std::sort(small.begin(), small.end(), [&](int a, int b) {
      return charts[a].area < charts[b].area || (charts[a].area == charts[b].area && a < b);
    });
    // Several charts per pass, smallest first. A chart waits for the next pass, where its area and
    // neighbours are up to date, when it or one of its neighbours has changed in this pass.
    std::vector<std::uint8_t> touched(charts.size(), 0);
    cleanup_detail::ScoreCache cache(context, charts);
    for (int c : small) {
      const Chart& chart = charts[c];
      // A redirected merge rewrites a whole neighbour, so it needs the neighbours' faces up to date.
      if (touched[c] || (max_turn >= 0 && std::any_of(chart.neighbors.begin(), chart.neighbors.end(),
                                                      [&](int n) { return touched[n]; })))
        continue;
      cleanup_detail::dissolve(context, chart, labels, marks);
      ++result.removed_charts;
      touched[c] = 1;
      for (int n : chart.neighbors) touched[n] = 1;
      const cleanup_detail::LabelScore flood = cleanup_detail::current_score(context, chart.faces, labels);
      if (max_turn < 0 || flood.hidden <= 0.0) continue;
      const cleanup_detail::RedirectedMerge merge =
          cleanup_detail::best_redirected_merge(context, charts, chart, flood, max_turn, result.threshold_area, cache,
                                                labels, marks);
      if (merge.chart < 0) continue;
      // The small chart joins the neighbour, both turned to the new label, and hand the faces it
      // does not see to the charts around them: the neighbour's own neighbours change too.
      for (const auto& [f, label] : merge.relabel) labels[f] = label;
      for (int n : charts[merge.chart].neighbors) touched[n] = 1;
      ++result.redirected_merges;
      result.redirected_hidden_gain += merge.hidden_gain;
    }
    ++result.passes;
    charts = charts_of(working, adjacency, labels, side_count);
  }

  for (int f = 0; f < num; ++f) {
    if (labels[f] == input_labels[f]) continue;
    ++result.reassigned_faces;
    if (side_visibility[input_labels[f]].test(f) && !side_visibility[labels[f]].test(f)) {
      ++result.lost_visibility_faces;
      result.lost_visibility_area += areas[f];
    }
  }
  result.charts_after = static_cast<int>(charts.size());
  for (const Chart& chart : charts)
    if (chart.kind == ChartKind::side && chart.area < result.threshold_area) result.kept_small_charts.push_back(chart.id);
  return result;
}


}  // namespace rotomill
