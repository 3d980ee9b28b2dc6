// SPDX-License-Identifier: GPL-3.0-or-later
// Small-chart clean-up, the merge choice (an extension of paper 3.3.3): instead of handing the
// faces of a small chart to neighbours that cannot see them, merge the whole chart into one
// neighbour and turn that neighbour to a direction that sees both.
#include "cleanup_detail.h"

#include "rotomill/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iterator>

namespace rotomill::cleanup_detail {

LabelScore label_score(const Context& context, const std::vector<int>& faces, int label) {
  const FaceBitset& visible = context.visibility[label];
  const Vec3& d = context.directions[label];
  LabelScore score;
  for (int f : faces) {
    if (context.seen[f] && !visible.test(f)) score.hidden += context.areas[f];
    score.fidelity += context.areas[f] * context.normals[f].dot(d);
  }
  return score;
}

std::vector<LabelScore> label_scores(const Context& context, const std::vector<int>& faces) {
  std::vector<LabelScore> scores(context.side_count);
  for (int l = 0; l < context.side_count; ++l) scores[l] = label_score(context, faces, l);
  return scores;
}

LabelScore current_score(const Context& context, const std::vector<int>& faces, const std::vector<int>& labels) {
  LabelScore score;
  for (int f : faces) {
    const int l = labels[f];
    if (context.seen[f] && !context.visibility[l].test(f)) score.hidden += context.areas[f];
    score.fidelity += context.areas[f] * context.normals[f].dot(context.directions[l]);
  }
  return score;
}

const std::vector<LabelScore>& ScoreCache::of(int chart) {
  if (scores_.empty()) scores_.resize(charts_.size());
  std::vector<LabelScore>& scores = scores_[chart];
  if (scores.empty()) scores = label_scores(context_, charts_[chart].faces);
  return scores;
}

const LabelScore& ScoreCache::on_own_label(int chart) {
  if (own_.empty()) {
    own_.resize(charts_.size());
    own_known_.assign(charts_.size(), 0);
  }
  if (!own_known_[chart]) {
    own_[chart] = label_score(context_, charts_[chart].faces, charts_[chart].label);
    own_known_[chart] = 1;
  }
  return own_[chart];
}

namespace {

// True when the faces of `faces` carrying `label` are edge-connected; their area goes to `area`.
bool connected_on(const Context& context, const std::vector<int>& faces, const std::vector<int>& labels, int label,
                  Marks& marks, double& area) {
  const int mark = marks.next++;
  int start = -1, count = 0;
  area = 0.0;
  for (int f : faces)
    if (labels[f] == label) {
      if (start < 0) start = f;
      ++count;
      area += context.areas[f];
    }
  if (start < 0) return false;
  std::vector<int> stack{start};
  marks.visited[start] = mark;
  int reached = 0;
  while (!stack.empty()) {
    const int f = stack.back();
    stack.pop_back();
    ++reached;
    // A face of `label` outside `faces` would belong to another chart that the merge joins; the
    // count below only covers `faces`, so such faces are not followed.
    for (int g : context.adjacency[f])
      if (g >= 0 && labels[g] == label && marks.visited[g] != mark &&
          std::binary_search(faces.begin(), faces.end(), g)) {
        marks.visited[g] = mark;
        stack.push_back(g);
      }
  }
  return reached == count;
}

}  // namespace

RedirectedMerge best_redirected_merge(const Context& context, const std::vector<Chart>& charts, const Chart& small,
                                      const LabelScore& flood, int max_turn, double min_area, ScoreCache& cache,
                                      std::vector<int>& labels, Marks& marks) {
  const int n = context.side_count;
  const int handed = n + 2;  // a label no face carries: marks the faces to hand over
  const std::vector<LabelScore>& own = cache.of(small.id);
  RedirectedMerge best;
  double best_hidden = 0.0, best_fidelity = 0.0;
  for (int c : small.neighbors) {
    const Chart& neighbor = charts[c];
    if (neighbor.kind != ChartKind::side) continue;
    // The flood keeps the neighbour's label: its own hidden area and fidelity are the baseline.
    const LabelScore& kept = cache.on_own_label(c);
    const double flood_hidden = flood.hidden + kept.hidden, flood_fidelity = flood.fidelity + kept.fidelity;
    const double tolerance = 1e-9 * (small.area + neighbor.area);
    std::vector<int> faces;
    faces.reserve(small.faces.size() + neighbor.faces.size());
    std::merge(small.faces.begin(), small.faces.end(), neighbor.faces.begin(), neighbor.faces.end(),
               std::back_inserter(faces));
    std::vector<int> saved(faces.size());
    for (std::size_t i = 0; i < faces.size(); ++i) saved[i] = labels[faces[i]];
    for (int l = 0; l < n; ++l) {
      const int turn = std::abs(l - neighbor.label);
      if (std::min(turn, n - turn) > max_turn) continue;
      if (own[l].hidden >= flood.hidden - tolerance) continue;  // sees no more of the small chart than the flood
      // Both charts on l; the faces l does not see (and some direction does) go to the labels
      // around them that see them, as in a dissolve.
      Chart rest;
      rest.label = handed;
      for (int f : faces) {
        const bool hand = context.seen[f] && !context.visibility[l].test(f);
        labels[f] = hand ? handed : l;
        if (hand) rest.faces.push_back(f);
      }
      if (!rest.faces.empty()) dissolve(context, rest, labels, marks);
      const LabelScore score = current_score(context, faces, labels);
      const double hidden = score.hidden - flood_hidden;  // change against the flood
      const double fidelity = score.fidelity - flood_fidelity;
      double area = 0.0;
      // Charts and labels are visited in ascending order, so keeping the first of equals breaks
      // ties by the lowest chart id, then the lowest label.
      if (hidden < -tolerance && (best.chart < 0 || hidden < best_hidden - tolerance ||
                                  (hidden <= best_hidden + tolerance && fidelity > best_fidelity)) &&
          connected_on(context, faces, labels, l, marks, area) && area >= std::min(min_area, neighbor.area)) {
        best.chart = c, best.label = l, best.hidden_gain = -hidden;
        best_hidden = hidden, best_fidelity = fidelity;
        best.relabel.clear();
        for (int f : faces) best.relabel.push_back({f, labels[f]});
      }
      for (std::size_t i = 0; i < faces.size(); ++i) labels[faces[i]] = saved[i];
    }
  }
  return best;
}

}  // namespace rotomill::cleanup_detail
