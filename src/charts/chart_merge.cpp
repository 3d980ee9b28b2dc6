// SPDX-License-Identifier: GPL-3.0-or-later
// Small-chart clean-up, the merge choice (an extension of paper 3.3.3): instead of handing the
// faces of a small chart to neighbours that cannot see them, merge the whole chart into one
// neighbour and turn that neighbour to a direction that sees both.
#include "cleanup_detail.h"

#include "rotomill/segmentation.h"

#include <cmath>
#include <cstdlib>

namespace rotomill::cleanup_detail {

std::vector<LabelScore> label_scores(const Context& context, const std::vector<int>& faces) {
  std::vector<LabelScore> scores(context.side_count);
  for (int l = 0; l < context.side_count; ++l) {
    const FaceBitset& visible = context.visibility[l];
    const Vec3& d = context.directions[l];
    LabelScore& score = scores[l];
    for (int f : faces) {
      if (context.seen[f] && !visible.test(f)) score.hidden += context.areas[f];
      score.fidelity += context.areas[f] * context.normals[f].dot(d);
    }
  }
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

RedirectedMerge best_redirected_merge(const Context& context, const std::vector<Chart>& charts, const Chart& small,
                                      const LabelScore& flood, int max_turn, ScoreCache& cache) {
  const int n = context.side_count;
  const std::vector<LabelScore>& own = cache.of(small.id);
  RedirectedMerge best;
  double best_hidden = 0.0, best_fidelity = 0.0;
  for (int c : small.neighbors) {
    const Chart& neighbor = charts[c];
    if (neighbor.kind != ChartKind::side) continue;
    const std::vector<LabelScore>& theirs = cache.of(c);
    // The flood keeps the neighbour's label: its own hidden area and fidelity are the baseline.
    const LabelScore& kept = theirs[neighbor.label];
    const double flood_hidden = flood.hidden + kept.hidden, flood_fidelity = flood.fidelity + kept.fidelity;
    const double tolerance = 1e-9 * (small.area + neighbor.area);
    for (int l = 0; l < n; ++l) {
      const int turn = std::abs(l - neighbor.label);
      if (std::min(turn, n - turn) > max_turn) continue;
      const double hidden = own[l].hidden + theirs[l].hidden - flood_hidden;  // change against the flood
      const double fidelity = own[l].fidelity + theirs[l].fidelity - flood_fidelity;
      if (hidden > -tolerance) continue;  // no visibility gained: the flood (the paper's merge) stays
      // Charts and labels are visited in ascending order, so keeping the first of equals breaks
      // ties by the lowest chart id, then the lowest label.
      if (best.chart < 0 || hidden < best_hidden - tolerance ||
          (hidden <= best_hidden + tolerance && fidelity > best_fidelity)) {
        best.chart = c, best.label = l, best.hidden_gain = -hidden;
        best_hidden = hidden, best_fidelity = fidelity;
      }
    }
  }
  return best;
}

}  // namespace rotomill::cleanup_detail
