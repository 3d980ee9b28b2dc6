// Internal pieces of the boundary smoothing step (include/rotomill/boundary_smoothing.h); not a
// public header. Method: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/boundary_smoothing.h"
#include "rotomill/types.h"

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace rotomill::boundary_detail {

// Compressed adjacency lists: the items of row r are items[offset[r] .. offset[r + 1]).
struct Csr {
  std::vector<int> offset;
  std::vector<int> items;
  [[nodiscard]] int begin(int r) const { return offset[r]; }
  [[nodiscard]] int end(int r) const { return offset[r + 1]; }
  [[nodiscard]] int size(int r) const { return offset[r + 1] - offset[r]; }
};

// Undirected edges of a closed, edge-manifold, consistently oriented triangle mesh, in
// increasing (a, b) order.
struct EdgeTable {
  std::vector<std::array<int, 2>> ends;       // (a, b) with a < b
  std::vector<std::array<int, 2>> sides;      // [0]: the face traversing a -> b, [1]: b -> a
  std::vector<std::array<int, 3>> face_edge;  // edge of slot i (v_i -> v_{i+1}) of each face
  [[nodiscard]] int num_edges() const { return static_cast<int>(ends.size()); }
};
// Builds the table; false when some undirected edge is not used exactly once in each direction.
[[nodiscard]] bool build_edge_table(const std::vector<Face>& faces, int num_vertices, EdgeTable& table);

// Topology of a chart labelling (dense chart indices 0..num_charts-1), for the invariants.
struct ChartTopology {
  std::vector<int> faces;          // faces per chart
  std::vector<int> components;     // edge-connected components per chart
  std::vector<long long> euler;    // V - E + F of each chart's faces
  std::vector<int> degree;         // per vertex: incident edges between different charts
  std::vector<std::pair<int, std::vector<int>>> junctions;  // (vertex, sorted charts) for degree >= 3
  std::vector<int> face_component; // per face: component index, unique over all charts
  std::vector<int> component_chart;     // per component: its chart
  std::vector<double> component_area;   // per component: its area
};
[[nodiscard]] ChartTopology chart_topology(const Mesh& mesh, const EdgeTable& edges, const std::vector<int>& chart,
                                           int num_charts);

// Everything about the input that does not change between repair rounds.
struct InputModel {
  const Mesh* mesh = nullptr;
  int num_charts = 0;
  std::vector<int> chart;            // dense chart index per face
  std::vector<int> chart_ids;        // dense index -> caller's id
  EdgeTable edges;
  Csr vertex_faces;                  // faces around each vertex, ascending
  Csr vertex_neighbors;              // one-ring of each vertex, ascending
  std::vector<std::array<double, 3>> corner_angle;  // per face, radians
  std::vector<double> face_area;
  std::vector<double> face_min_angle;  // per face, degrees
  std::vector<char> boundary_edge;     // per edge: its two faces are in different charts
  std::vector<char> junction;          // per vertex: >= 3 boundary edges
  std::vector<char> crease;            // per vertex: on a boundary edge sharper than the crease angle
  ChartTopology topology;              // of the input labelling
};
[[nodiscard]] InputModel build_input_model(const Mesh& mesh, const std::vector<int>& face_chart, double crease_angle_deg);

// Sparse per-vertex chart scores: the charts of vertex v are chart[offset[v] .. offset[v+1]),
// ascending, with their scores in value[].
struct ScoreField {
  std::vector<int> offset;
  std::vector<int> chart;
  std::vector<double> value;
  [[nodiscard]] double get(int v, int c) const;
};
// Initial score of chart c at v: the fraction of v's total corner angle in faces of chart c.
// Then `iterations` Jacobi steps s <- (1 - step) s + step * mean(one-ring s) on the vertices
// that are not pinned (pinned vertices keep their initial scores).
[[nodiscard]] ScoreField diffuse_scores(const InputModel& in, const std::vector<char>& pinned, int iterations,
                                        double step);
// argmax chart of each vertex (ties: the lowest chart index).
[[nodiscard]] std::vector<int> vertex_labels(const ScoreField& scores, int num_vertices);

// Result of cutting the mesh along the level sets of the scores.
struct CutResult {
  SmoothedCharts out;               // mesh, face_chart (dense indices), parent_face, vertex_origin
  std::vector<int> three_label_faces;  // faces whose corners carry three different charts (not cut)
  std::vector<int> new_vertex_edge;    // per new vertex (output id - #V_in): the input edge it lies on
  int crossings_snapped = 0;
  int faces_split = 0;
};
// Corner labels: the vertex label for free vertices, the face's own chart for pinned ones.
// Returns with three_label_faces non-empty (and no mesh) when such faces exist.
[[nodiscard]] CutResult cut_along_labels(const InputModel& in, const std::vector<char>& pinned,
                                         const std::vector<int>& label, const ScoreField& scores,
                                         const BoundarySmoothingOptions& options);

// Smallest angle of triangle (a, b, c) in degrees (0 for a degenerate one).
[[nodiscard]] double min_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace rotomill::boundary_detail
