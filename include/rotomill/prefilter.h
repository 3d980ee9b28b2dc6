// RotoMill stage "prefilter" (paper section 3.1): a regularised working copy of the model on which
// the axis search and the segmentation take their decisions.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <vector>

namespace rotomill {

struct PrefilterOptions {
  int smooth_iterations = 500;  // Taubin lambda|mu iteration pairs; 0 disables smoothing (--smooth-iterations)
  // Taubin (1995) weights with uniform Laplacian: per iteration a mode of Laplacian eigenvalue k
  // is scaled by f(k) = (1 - lambda k)(1 - mu k). lambda = 0.5, mu = -0.505 give the pass-band
  // frequency k_PB = 1/lambda + 1/mu = 0.02: the overall shape (k ~ 0) does not shrink, and the
  // largest gain in the pass band, 1 + (lambda + mu)^2 / (4 |lambda mu|) = 1 + 2.5e-5, stays below
  // 1.013 after 500 iterations (mu = -0.53 would inflate low modes by 50%). Modes with k >= 0.1
  // are damped at least 3x. The residual volume drift is removed by preserve_volume.
  double lambda = 0.5;         // positive (shrinking) step weight
  double mu = -0.505;          // negative (inflating) step weight, |mu| > lambda
  bool preserve_volume = true; // rescale about the centroid so the enclosed volume is unchanged
  double remesh_edge = 0.0;    // target edge length of CGAL isotropic remeshing in mesh units; 0 = off (--remesh-edge)
  int max_faces = 80000;       // faces of the mesh the plan's decisions are taken on at most: a finer input is simplified to it (count; 0 = never; --max-working-faces)
  double max_error = 0.002;    // largest distance the simplification may move the surface, as a fraction of the bounding-box diagonal (-)
  double regular_edge = 0.008;      // fraction of the bounding-box diagonal: an input with slivers or long edges is planned on an isotropic remesh at this edge length (0 = never; --regular-edge)
  double max_sliver_aspect = 10.0;  // an input needs that remesh when 1% of its faces are thinner than this (longest edge squared over the equilateral's, for its area; 1 = equilateral)
  double max_edge = 0.06;           // or when 5% of its edges are longer than this fraction of the diagonal
};

// Taubin lambda|mu smoothing of the vertex positions; connectivity unchanged.
[[nodiscard]] Mesh taubin_smooth(const Mesh& mesh, const PrefilterOptions& options);

// CGAL isotropic remeshing to `target_edge` (mesh units), 3 iterations, surface features kept.
// Requires a closed, manifold mesh; returns a new closed mesh.
[[nodiscard]] Mesh isotropic_remesh(const Mesh& mesh, double target_edge);

// A coarser copy of a closed, manifold mesh with about `max_faces` faces, for the decisions
// (paper 3.1 only needs the shape, and a finer tessellation changes neither the axis nor the
// charts, only their cost): edge collapses onto the input's own vertices, each keeping the
// surface a closed manifold and turning no face by more than a few degrees, so that the input's
// vertices stay within `max_error` x the bounding-box diagonal of the copy (measured). Curved or
// sharp parts keep more faces than the budget asks where the error needs them. The copy is again
// one closed, manifold, outward shell free of self-crossings, or the input itself is returned.
struct SimplifiedMesh {
  Mesh mesh;                      // the copy (the input itself when it has no more than max_faces)
  std::vector<int> input_vertex;  // for each of its vertices, the input's vertex it is (not remeshed)
  double error = 0.0;             // how far the input's vertices lie from the copy's surface at most, mesh units (measured)
  bool simplified = false;         // a copy: its vertices are the input's (simplified) or near its surface (remeshed)
  bool remeshed = false;           // the copy is an isotropic remesh (regularize_for_planning): input_vertex is then empty, input_face set
  std::vector<int> input_face;     // remeshed: for each of its faces, the input face nearest to its centroid
};
[[nodiscard]] SimplifiedMesh simplify_for_planning(const Mesh& mesh, int max_faces, double max_error);

// How regular a tessellation is, for regularize_for_planning.
struct TessellationStats {
  double diagonal = 0.0;      // bounding-box diagonal, mesh units
  double edge_p95 = 0.0;      // 95th percentile of the edge lengths, fraction of the diagonal
  double sliver_p99 = 0.0;    // 99th percentile of the faces' aspect (longest edge squared over the equilateral's for its area; 1 = equilateral)
};
[[nodiscard]] TessellationStats tessellation_stats(const Mesh& mesh);

// The decisions must not follow the tessellation: uniform Taubin smoothing (paper 3.1) spreads
// along the mesh's edges, so slivers (CAD exports, Boolean seams) drag the smoothed surface
// sideways and long edges let it reach millimetres. An input with 1% of its faces thinner than
// options.max_sliver_aspect, or 5% of its edges longer than options.max_edge of the diagonal, is
// planned on an isotropic remesh (CGAL, sharp creases kept) at options.regular_edge of the
// diagonal; the error is measured as simplify_for_planning does. Otherwise, or when
// options.regular_edge is 0 or the remesh is not again one closed, outward shell free of
// self-crossings, the input itself (remeshed = simplified = false).
[[nodiscard]] SimplifiedMesh regularize_for_planning(const Mesh& mesh, const PrefilterOptions& options);

// The prefilter: optional remeshing (when options.remesh_edge > 0), then Taubin smoothing.
[[nodiscard]] Mesh prefilter(const Mesh& mesh, const PrefilterOptions& options);

}  // namespace rotomill
