// SPDX-License-Identifier: GPL-3.0-or-later
// Small-chart clean-up, the flood dissolve (paper 3.3.3): a small chart's faces go to the adjacent
// charts from its border inwards, preferring labels that see them.
#include "cleanup_detail.h"
#include "rotomill/mesh.h"

#include "rotomill/segmentation.h"

namespace rotomill::cleanup_detail {

FaceData::FaceData(const Mesh& mesh, const std::vector<FaceBitset>& visibility, int side_count)
    : adjacency(face_adjacency(mesh)),
      normals(face_normals(mesh)),
      centroids(face_centroids(mesh)),
      areas(face_areas(mesh)),
      directions(label_directions(side_count)),
      visibility(visibility),
      seen(mesh.num_faces(), 0),
      side_count(side_count) {
  for (const FaceBitset& set : visibility)
    for (int f = 0; f < mesh.num_faces(); ++f) seen[f] |= static_cast<std::uint8_t>(set.test(f));
  for (const double a : areas) total_area += a;
}

// Relabels every face of `chart` (all carrying chart.label in `labels`) from its border with other
// side charts inwards; a face only ever takes the label of an adjacent face that already carries
// a side label other than the chart's (a neighbouring chart or an already relabelled face).
// Phase 1 floods breadth-first with labels that see the face: a face is taken as soon as one of
// its neighbours offers a label that sees it (the largest n . d among those, then the lowest
// label). Phase 2 sweeps the faces left (no adjacent label sees them) breadth-first with the
// largest n . d, then the lowest label.
void dissolve(const Context& context, const Chart& chart, std::vector<int>& labels, Marks& marks) {
  const int old = chart.label;
  std::vector<int>& stamp = marks.queued;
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
    const int mark = marks.next++;
    std::vector<int> queue;
    // Seeds in face order: chart faces with an offering neighbour (stamp marks queued faces).
    for (int f : chart.faces)
      if (labels[f] == old && best_label(f, visible_only) >= 0) {
        queue.push_back(f);
        stamp[f] = mark;
      }
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int f = queue[head];
      if (labels[f] != old) continue;  // queued twice
      const int label = best_label(f, visible_only);
      if (label < 0) continue;  // phase 1: nothing that sees it yet; a later neighbour may queue it again
      labels[f] = label;
      for (int g : context.adjacency[f]) {
        if (g < 0 || labels[g] != old) continue;
        if (visible_only ? context.visibility[label].test(g) : stamp[g] != mark) {
          stamp[g] = mark;
          queue.push_back(g);
        }
      }
    }
  }
}

}  // namespace rotomill::cleanup_detail
