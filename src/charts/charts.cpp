// SPDX-License-Identifier: GPL-3.0-or-later
// Charts (paper 3.3.3): connected components of same-label faces, and their hidden area.
#include "rotomill/charts.h"

#include "cleanup_detail.h"
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace rotomill {

ChartKind chart_kind(int label, int side_count) {
  if (label == side_count) return ChartKind::top;
  if (label == side_count + 1) return ChartKind::bottom;
  return ChartKind::side;
}

std::vector<int> chart_ids(const Mesh& mesh, const std::vector<std::array<int, 3>>& adjacency,
                           const std::vector<int>& labels) {
  const int num = mesh.num_faces();
  if (static_cast<int>(labels.size()) != num || static_cast<int>(adjacency.size()) != num)
    throw Error("chart_ids: " + std::to_string(labels.size()) + " labels and " + std::to_string(adjacency.size()) +
                " adjacency rows for " + std::to_string(num) + " faces");
  std::vector<int> ids(num, -1);
  std::vector<int> stack;
  int next = 0;
  for (int start = 0; start < num; ++start) {
    if (ids[start] >= 0) continue;
    const int label = labels[start];
    ids[start] = next;
    stack.push_back(start);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int g : adjacency[f])
        if (g >= 0 && ids[g] < 0 && labels[g] == label) {
          ids[g] = next;
          stack.push_back(g);
        }
    }
    ++next;
  }
  return ids;
}

std::vector<Chart> charts_of(const Mesh& mesh, const std::vector<std::array<int, 3>>& adjacency,
                             const std::vector<int>& labels, int side_count) {
  const std::vector<int> ids = chart_ids(mesh, adjacency, labels);
  const std::vector<double> areas = face_areas(mesh);
  const int count = ids.empty() ? 0 : *std::max_element(ids.begin(), ids.end()) + 1;
  std::vector<Chart> charts(count);
  for (int c = 0; c < count; ++c) charts[c].id = c;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Chart& chart = charts[ids[f]];
    if (chart.faces.empty()) {
      chart.label = labels[f];
      chart.kind = chart_kind(labels[f], side_count);
    }
    chart.faces.push_back(f);
    chart.area += areas[f];
    for (int g : adjacency[f])
      if (g >= 0 && ids[g] != ids[f]) chart.neighbors.push_back(ids[g]);
  }
  for (Chart& chart : charts) {
    std::sort(chart.neighbors.begin(), chart.neighbors.end());
    chart.neighbors.erase(std::unique(chart.neighbors.begin(), chart.neighbors.end()), chart.neighbors.end());
  }
  return charts;
}

int keep_pieces_where_seen(const std::vector<int>& parent_face, const std::vector<int>& parent_labels,
                           const std::vector<FaceBitset>& visibility, std::vector<int>& labels, int side_count) {
  if (parent_face.size() != labels.size()) throw Error("keep_pieces_where_seen: one parent per face is required");
  if (static_cast<int>(visibility.size()) != side_count)
    throw Error("keep_pieces_where_seen: the visibility sets do not match the side count");
  int kept = 0;
  for (std::size_t f = 0; f < labels.size(); ++f) {
    const int parent = parent_face[f];
    const int own = parent_labels.at(static_cast<std::size_t>(parent)), now = labels[f];
    if (now == own || !is_side_label(own, side_count) || !is_side_label(now, side_count)) continue;
    if (visibility[own].test(parent) && !visibility[now].test(parent)) {
      labels[f] = own;
      ++kept;
    }
  }
  return kept;
}

int merge_fragments(const Mesh& mesh, std::vector<int>& labels, int side_count, double min_area,
                    const VisibilityScene* scene, const VisibilityOptions& visibility) {
  if (scene && scene->num_faces() != mesh.num_faces())
    throw Error("merge_fragments: the visibility scene does not match the mesh");
  const auto adjacency = face_adjacency(mesh);
  const std::vector<double> areas = scene ? face_areas(mesh) : std::vector<double>{};
  const std::vector<Vec3> directions = scene ? label_directions(side_count) : std::vector<Vec3>{};
  // The area of `faces` that the direction of `label` sees (0 without a scene).
  std::vector<std::uint8_t> free;
  const auto seen_area = [&](int label, const std::vector<int>& faces) {
    if (!scene) return 0.0;
    scene->visible_among(directions[label], faces, visibility, free);
    double area = 0.0;
    for (std::size_t i = 0; i < faces.size(); ++i)
      if (free[i]) area += areas[faces[i]];
    return area;
  };
  int merged = 0;
  // Each round merges at least one chart, so at most as many rounds as charts.
  for (std::size_t guard = 0; guard <= labels.size(); ++guard) {
    const std::vector<Chart> charts = charts_of(mesh, adjacency, labels, side_count);
    const std::vector<int> ids = chart_ids(mesh, adjacency, labels);
    std::vector<int> small;
    for (const Chart& c : charts)
      if (c.kind == ChartKind::side && c.area < min_area &&
          std::any_of(c.neighbors.begin(), c.neighbors.end(), [&](int n) { return charts[n].kind == ChartKind::side; }))
        small.push_back(c.id);
    if (small.empty()) break;
    std::stable_sort(small.begin(), small.end(), [&](int a, int b) { return charts[a].area < charts[b].area; });
    std::vector<std::uint8_t> touched(charts.size(), 0);
    for (const int c : small) {
      const Chart& chart = charts[c];
      if (touched[c]) continue;
      // boundary length shared with each side neighbour
      std::vector<std::pair<int, double>> shared;
      for (const int f : chart.faces)
        for (int k = 0; k < 3; ++k) {
          const int g = adjacency[f][k];
          if (g < 0 || ids[g] == c || charts[ids[g]].kind != ChartKind::side) continue;
          const double length = (mesh.vertices[mesh.faces[f][k]] - mesh.vertices[mesh.faces[f][(k + 1) % 3]]).norm();
          auto it = std::find_if(shared.begin(), shared.end(), [&](const auto& p) { return p.first == ids[g]; });
          if (it == shared.end())
            shared.emplace_back(ids[g], length);
          else
            it->second += length;
        }
      // The neighbour whose direction sees most of the piece, then the longest shared border,
      // then the lowest label.
      int best = -1;
      double best_seen = -1.0, best_length = -1.0;
      for (const auto& [n, length] : shared) {
        const double seen = seen_area(charts[n].label, chart.faces);
        if (seen > best_seen || (seen == best_seen && length > best_length) ||
            (seen == best_seen && length == best_length && charts[n].label < charts[best].label))
          best = n, best_seen = seen, best_length = length;
      }
      if (best < 0 || touched[best]) continue;
      for (const int f : chart.faces) labels[f] = charts[best].label;
      touched[c] = touched[best] = 1;
      ++merged;
    }
  }
  return merged;
}

std::vector<double> chart_hidden_areas(const Mesh& mesh, const VisibilityScene& scene,
                                       const std::vector<Chart>& charts, int side_count,
                                       const VisibilityOptions& options) {
  if (scene.num_faces() != mesh.num_faces())
    throw Error("chart_hidden_areas: the visibility scene does not match the mesh");
  const std::vector<Vec3> all_directions = label_directions(side_count);
  std::vector<int> labels;
  for (const Chart& chart : charts) {
    if (chart.label < 0 || chart.label > side_count + 1)
      throw Error("chart_hidden_areas: chart label " + std::to_string(chart.label) + " out of range");
    labels.push_back(chart.label);
  }
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  std::vector<Vec3> directions;
  for (int label : labels) directions.push_back(all_directions[label]);
  const std::vector<FaceBitset> visible = scene.visible_faces(directions, options);
  const std::vector<double> areas = face_areas(mesh);
  std::vector<double> hidden(charts.size(), 0.0);
  for (std::size_t c = 0; c < charts.size(); ++c) {
    const auto slot = std::lower_bound(labels.begin(), labels.end(), charts[c].label) - labels.begin();
    for (int f : charts[c].faces)
      if (!visible[slot].test(f)) hidden[c] += areas[f];
  }
  return hidden;
}

HiddenFloor hidden_floor(const Mesh& mesh, const VisibilityScene& scene, const std::vector<Chart>& charts, int side_count,
                         const VisibilityOptions& options) {
  if (scene.num_faces() != mesh.num_faces()) throw Error("hidden_floor: the visibility scene does not match the mesh");
  for (const Chart& chart : charts)
    if (chart.label < 0 || chart.label > side_count + 1)
      throw Error("hidden_floor: chart label " + std::to_string(chart.label) + " out of range");
  const std::vector<Vec3> directions = label_directions(side_count);
  // A face its own chart's direction sees is outside the floor: only the others are ray-tested
  // against the rest of the side directions (an end face has its own direction only).
  std::vector<std::vector<int>> by_label(static_cast<std::size_t>(side_count) + 2);
  for (const Chart& chart : charts) by_label[chart.label].insert(by_label[chart.label].end(), chart.faces.begin(), chart.faces.end());
  const std::vector<std::vector<int>> hidden_of = cleanup_detail::hidden_from_own_direction(scene, by_label, directions, options);
  std::vector<std::uint8_t> in_floor(mesh.faces.size(), 0);
  std::vector<int> side_hidden;
  for (std::size_t l = 0; l < hidden_of.size(); ++l)
    for (int f : hidden_of[l]) {
      in_floor[f] = 1;
      if (is_side_label(static_cast<int>(l), side_count)) side_hidden.push_back(f);
    }
  std::sort(side_hidden.begin(), side_hidden.end());
  for (const FaceBitset& seen : cleanup_detail::seen_among(scene, side_hidden, directions, side_count, options))
    for (int f : side_hidden)
      if (seen.test(f)) in_floor[f] = 0;
  const std::vector<double> areas = face_areas(mesh);
  HiddenFloor floor;
  floor.in_floor.assign(mesh.faces.size(), 0);
  floor.chart_hidden_in_floor.assign(charts.size(), 0.0);
  for (std::size_t c = 0; c < charts.size(); ++c)
    for (const int f : charts[c].faces) {
      if (!in_floor[f]) continue;
      floor.in_floor[f] = 1;
      floor.area += areas[f];
      floor.chart_hidden_in_floor[c] += areas[f];  // unseen from every allowed direction: from its own too
    }
  return floor;
}

}  // namespace rotomill
