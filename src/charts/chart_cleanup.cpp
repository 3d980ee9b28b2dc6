// SPDX-License-Identifier: GPL-3.0-or-later
// Small-chart removal (paper 3.3.3): dissolve side charts below the area threshold into their
// neighbours, from the border inwards, preferring directions that see the face.
#include "rotomill/charts.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace rotomill {
namespace {

struct Context {
  const std::vector<std::array<int, 3>>& adjacency;
  const std::vector<Vec3>& normals;
  const std::vector<double>& areas;
  const std::vector<Vec3>& directions;
  const std::vector<FaceBitset>& visibility;
  int side_count;
};

// Relabels every face of `chart` (all carrying chart.label in `labels`) from its border with other
// side charts inwards; a face only ever takes the label of an adjacent face that already carries
// a side label other than the chart's (a neighbouring chart or an already relabelled face).
// Phase 1 floods breadth-first with labels that see the face: a face is taken as soon as one of
// its neighbours offers a label that sees it (the largest n . d among those, then the lowest
// label). Phase 2 sweeps the faces left (no adjacent label sees them) breadth-first with the
// largest n . d, then the lowest label.
void dissolve(const Context& context, const Chart& chart, std::vector<int>& labels, std::vector<int>& stamp,
              int pass_stamp) {
  const int old = chart.label;
  auto offers = [&](int g) { return g >= 0 && labels[g] != old && is_side_label(labels[g], context.side_count); };
  // Best label offered to f by its neighbours; `visible_only` skips labels that do not see f.
  auto best_label = [&](int f, bool visible_only) {
    int best = -1;
    double best_dot = 0.0;
    for (int g : context.adjacency[f]) {
      if (!offers(g)) continue;
      const int l = labels[g];
      if (visible_only && !context.visibility[l].test(f)) continue;
      const double dot = context.normals[f].dot(context.directions[l]);
      if (best < 0 || dot > best_dot || (dot == best_dot && l < best)) best = l, best_dot = dot;
    }
    return best;
  };
  for (int phase = 0; phase < 2; ++phase) {
    const bool visible_only = phase == 0;
    std::vector<int> queue;
    // Seeds in face order: chart faces with an offering neighbour (stamp marks queued faces).
    for (int f : chart.faces)
      if (labels[f] == old && best_label(f, visible_only) >= 0) {
        queue.push_back(f);
        stamp[f] = pass_stamp * 2 + phase;
      }
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int f = queue[head];
      if (labels[f] != old) continue;  // queued twice
      const int label = best_label(f, visible_only);
      if (label < 0) continue;  // phase 1: nothing that sees it yet; a later neighbour may queue it again
      labels[f] = label;
      for (int g : context.adjacency[f]) {
        if (g < 0 || labels[g] != old) continue;
        if (visible_only ? context.visibility[label].test(g) : stamp[g] != pass_stamp * 2 + phase) {
          stamp[g] = pass_stamp * 2 + phase;
          queue.push_back(g);
        }
      }
    }
  }
}

}  // namespace

CleanupResult remove_small_charts(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                                  std::vector<int>& labels, const ChartOptions& options, int side_count) {
  const int num = working.num_faces();
  if (!(options.min_chart_area >= 0.0 && options.min_chart_area <= 1.0))
    throw InputError("--min-chart-area must be in [0, 1], got " + std::to_string(options.min_chart_area));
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

  const std::vector<std::array<int, 3>> adjacency = face_adjacency(working);
  const std::vector<Vec3> normals = face_normals(working);
  const std::vector<double> areas = face_areas(working);
  const std::vector<Vec3> directions = label_directions(side_count);
  double total = 0.0;
  for (double a : areas) total += a;
  const Context context{adjacency, normals, areas, directions, side_visibility, side_count};

  const std::vector<int> input_labels = labels;
  CleanupResult result;
  result.threshold_area = options.min_chart_area * total;
  std::vector<Chart> charts = charts_of(working, adjacency, labels, side_count);
  result.charts_before = static_cast<int>(charts.size());
  std::vector<int> stamp(num, -1);
  int face_stamp = 0;

  auto has_side_neighbor = [&](const Chart& chart) {
    return std::any_of(chart.neighbors.begin(), chart.neighbors.end(),
                       [&](int n) { return charts[n].kind == ChartKind::side; });
  };
  // Each pass dissolves at least its first candidate, so the chart count drops every pass (the
  // faces join existing neighbours; no chart is created): at most charts_before passes.
  for (int guard = 0; guard <= result.charts_before; ++guard) {
    std::vector<int> small;
    // Area of a chart that none of its side neighbours' directions sees: merging would orphan it.
    auto orphan_fraction = [&](const Chart& chart) {
      double orphan = 0.0;
      for (int f : chart.faces) {
        bool seen = false;
        for (int n : chart.neighbors)
          if (charts[n].kind == ChartKind::side && side_visibility[charts[n].label].test(f)) {
            seen = true;
            break;
          }
        if (!seen) orphan += areas[f];
      }
      return chart.area > 0.0 ? orphan / chart.area : 0.0;
    };
    for (const Chart& chart : charts)
      if (chart.kind == ChartKind::side && chart.area < result.threshold_area && has_side_neighbor(chart) &&
          (options.max_orphan_fraction >= 1.0 || orphan_fraction(chart) <= options.max_orphan_fraction))
        small.push_back(chart.id);
    if (small.empty()) break;
    std::sort(small.begin(), small.end(), [&](int a, int b) {
      return charts[a].area < charts[b].area || (charts[a].area == charts[b].area && a < b);
    });
    // Several charts per pass, smallest first; a chart next to one already changed in this pass
    // waits for the next pass, where its area and neighbours are up to date.
    std::vector<std::uint8_t> touched(charts.size(), 0);
    for (int c : small) {
      if (touched[c]) continue;
      dissolve(context, charts[c], labels, stamp, face_stamp++);
      ++result.removed_charts;
      touched[c] = 1;
      for (int n : charts[c].neighbors) touched[n] = 1;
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
