// RotoMill stage "charts", step "boundary smoothing" (paper section 3.3.3): smooths every chart
// boundary and splits the triangles along the smoothed curves, so that each face again lies in
// exactly one chart. Method, guarantees and quality bound: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <vector>

namespace rotomill {

struct BoundarySmoothingOptions {
  int iterations = 10;              // diffusion steps of the per-vertex chart scores; smoothing radius ~ sqrt(iterations * step / 2) edge lengths; 0 = return the input unchanged
  double step = 0.5;                // Laplacian step weight lambda in (0, 1]: s <- (1 - lambda) s + lambda * mean(neighbours' s)
  double snap_threshold = 0.1;      // edge parameter in [0, 0.5): a crossing closer than this fraction of its edge to an end vertex is moved onto that vertex
  double min_angle_deg = 10.0;      // quality bound in degrees, [0, 60): every split face's angles are >= min(this, smallest angle of its parent face)
  double min_area_fraction = 0.005; // quality bound in [0, 0.25]: every split face's area is >= this fraction of its parent face's area
  double crease_angle_deg = 30.0;   // degrees in (0, 180]: chart-boundary edges whose dihedral angle (between face normals) exceeds this stay exactly where they are; 180 = no crease detection
  std::vector<int> fixed_charts;    // chart ids kept exactly as they are, faces and boundaries (the pipeline passes the end regions)
  int max_repair_rounds = 30;       // rounds of local freezing that restore the chart topology; if exceeded, the input is returned unchanged (stats.fell_back)
};

// A point on the input surface: a face of the input mesh and barycentric coordinates in it
// (weights of the face's vertices 0, 1, 2; non-negative, summing to 1).
struct SurfacePoint {
  int face = -1;
  Vec3 barycentric = Vec3::Zero();
};

struct BoundarySmoothingStats {
  double boundary_length_before = 0.0;  // total length of edges between different charts, input (mesh units)
  double boundary_length_after = 0.0;   // the same on the output
  int faces_split = 0;         // input faces cut into two or three output faces
  int faces_relabelled = 0;    // input faces kept whole but moved to another chart
  int vertices_added = 0;      // new vertices (curve crossings of input edges)
  int crossings_snapped = 0;   // curve crossings moved onto an input vertex (threshold or quality bound)
  int junction_vertices = 0;   // input vertices where >= 3 boundary edges meet (junctions, touching points); fixed
  int crease_vertices = 0;     // input boundary vertices on crease edges (dihedral > crease_angle_deg); fixed
  int frozen_vertices = 0;     // vertices the topology repair froze to their input state
  int repair_rounds = 0;       // repair rounds needed (0 = the first result was valid)
  bool fell_back = false;      // true when the repair gave up and the input was returned unchanged
  double min_angle_new_deg = 0.0;  // smallest angle over the output faces that differ from their parent (0 when none)
  std::vector<int> chart_ids;               // the distinct chart ids, ascending
  std::vector<double> chart_area_before;    // area of each chart in chart_ids order, input
  std::vector<double> chart_area_after;     // the same on the output
  double seconds = 0.0;        // wall-clock time of the call
};

struct SmoothedCharts {
  // Closed, edge-manifold, outward-oriented like the input. Vertices [0, #V_in) are the input
  // vertices (same ids, same positions); new vertices are appended. The faces of input face f
  // are contiguous and in increasing f order; an input face that is not split keeps its vertex
  // order.
  Mesh mesh;
  std::vector<int> face_chart;     // chart id of each output face (the input's ids)
  std::vector<int> parent_face;    // input face each output face lies in
  std::vector<SurfacePoint> vertex_origin;  // for each output vertex, where it lies on the input
  BoundarySmoothingStats stats;
};

// Smooths the boundaries between the charts of `mesh` (one chart id >= 0 per face; a chart is
// normally an edge-connected face set) and re-triangulates along them.
// Guarantees, relative to the input: the same charts, each with the same number of
// edge-connected components and the same Euler characteristic; every vertex where three or more
// boundary edges meet (junction) stays, with the same charts around it, and no new one appears;
// boundaries never cross; crease boundaries stay; every new face satisfies the quality bound.
// Deterministic (serial). Throws InputError when the mesh is not closed, edge-manifold and
// consistently oriented, when face_chart does not have one id >= 0 per face, or for an option
// outside its documented range.
[[nodiscard]] SmoothedCharts smooth_chart_boundaries(const Mesh& mesh, const std::vector<int>& face_chart,
                                                     const BoundarySmoothingOptions& options = {});

}  // namespace rotomill
