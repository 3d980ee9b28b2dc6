// Boundary smoothing: the diffused per-vertex chart scores and their argmax labels.
// Method: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "boundary_detail.h"

#include <algorithm>

namespace rotomill::boundary_detail {

double ScoreField::get(int v, int c) const {
  for (int k = offset[v]; k < offset[v + 1]; ++k)
    if (chart[k] == c) return value[k];
  return 0.0;
}

ScoreField diffuse_scores(const InputModel& in, const std::vector<char>& pinned, int iterations, double step) {
  const Mesh& mesh = *in.mesh;
  const int nv = mesh.num_vertices();
  const Csr& ring = in.vertex_neighbors;

  // Initial supports: the charts of the faces around each vertex.
  std::vector<int> offset(nv + 1, 0), charts;
  std::vector<int> scratch;
  for (int v = 0; v < nv; ++v) {
    scratch.clear();
    for (int k = in.vertex_faces.begin(v); k < in.vertex_faces.end(v); ++k) scratch.push_back(in.chart[in.vertex_faces.items[k]]);
    std::sort(scratch.begin(), scratch.end());
    scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
    charts.insert(charts.end(), scratch.begin(), scratch.end());
    offset[v + 1] = static_cast<int>(charts.size());
  }

  // A chart reaches a free vertex after at most `iterations` steps when it is in the support of
  // a vertex at most that many rings away: dilate the supports once per step.
  // True when v and its whole one-ring carry exactly one and the same chart (nothing to merge,
  // and the score stays exactly 1).
  auto same_single_chart = [&](int v) {
    if (offset[v + 1] - offset[v] != 1) return false;
    const int c = charts[offset[v]];
    for (int k = ring.begin(v); k < ring.end(v); ++k) {
      const int u = ring.items[k];
      if (offset[u + 1] - offset[u] != 1 || charts[offset[u]] != c) return false;
    }
    return true;
  };
  for (int it = 0; it < iterations; ++it) {
    std::vector<int> next_offset(nv + 1, 0), next_charts;
    next_charts.reserve(charts.size() + charts.size() / 4);
    bool grew = false;
    for (int v = 0; v < nv; ++v) {
      scratch.assign(charts.begin() + offset[v], charts.begin() + offset[v + 1]);
      if (!pinned[v] && !same_single_chart(v)) {
        const std::size_t own = scratch.size();
        for (int k = ring.begin(v); k < ring.end(v); ++k) {
          const int u = ring.items[k];
          scratch.insert(scratch.end(), charts.begin() + offset[u], charts.begin() + offset[u + 1]);
        }
        std::sort(scratch.begin(), scratch.end());
        scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
        grew = grew || scratch.size() != own;
      }
      next_charts.insert(next_charts.end(), scratch.begin(), scratch.end());
      next_offset[v + 1] = static_cast<int>(next_charts.size());
    }
    offset.swap(next_offset);
    charts.swap(next_charts);
    if (!grew) break;
  }

  ScoreField field;
  field.offset = offset;
  field.chart = charts;
  field.value.assign(charts.size(), 0.0);
  // Initial scores: corner-angle fractions.
  for (int v = 0; v < nv; ++v) {
    double total = 0.0;
    for (int k = in.vertex_faces.begin(v); k < in.vertex_faces.end(v); ++k) {
      const int f = in.vertex_faces.items[k];
      const Face& t = mesh.faces[f];
      const int slot = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
      const double angle = in.corner_angle[f][slot];
      total += angle;
      const int c = in.chart[f];
      for (int j = offset[v]; j < offset[v + 1]; ++j)
        if (charts[j] == c) field.value[j] += angle;
    }
    const int n = in.vertex_faces.size(v);
    for (int j = offset[v]; j < offset[v + 1]; ++j) {
      if (total > 0.0) {
        field.value[j] /= total;
      } else {
        // Degenerate fan (all corner angles zero): count faces instead.
        double count = 0.0;
        for (int k = in.vertex_faces.begin(v); k < in.vertex_faces.end(v); ++k)
          if (in.chart[in.vertex_faces.items[k]] == charts[j]) count += 1.0;
        field.value[j] = n > 0 ? count / n : 0.0;
      }
    }
  }

  // Jacobi iterations of s <- (1 - step) s + step * mean(one-ring s); pinned vertices fixed, and
  // so are vertices whose one-ring has only their own single chart (their score stays 1: a
  // neighbour's score of chart c can only become non-zero after c is in its final support).
  std::vector<int> active;
  for (int v = 0; v < nv; ++v)
    if (!pinned[v] && ring.size(v) > 0 && !same_single_chart(v)) active.push_back(v);
  std::vector<double> next = field.value;
  for (int it = 0; it < iterations; ++it) {
    for (int v : active) {
      const int n = ring.size(v);
      for (int j = offset[v]; j < offset[v + 1]; ++j) {
        const int c = charts[j];
        double sum = 0.0;
        for (int k = ring.begin(v); k < ring.end(v); ++k) sum += field.get(ring.items[k], c);
        next[j] = (1.0 - step) * field.value[j] + step * sum / n;
      }
    }
    field.value.swap(next);
  }
  return field;
}

std::vector<int> vertex_labels(const ScoreField& scores, int num_vertices) {
  std::vector<int> label(num_vertices, 0);
  for (int v = 0; v < num_vertices; ++v) {
    double best = -1.0;
    for (int j = scores.offset[v]; j < scores.offset[v + 1]; ++j)
      if (scores.value[j] > best) {  // strict: ties keep the lowest chart index
        best = scores.value[j];
        label[v] = scores.chart[j];
      }
  }
  return label;
}

}  // namespace rotomill::boundary_detail
