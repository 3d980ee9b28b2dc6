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
  std::vector<int> input_vertex;  // for each of its vertices, the input's vertex it is
  double error = 0.0;             // how far the input's vertices lie from the copy's surface at most, mesh units (measured)
  bool simplified = false;
};
[[nodiscard]] SimplifiedMesh simplify_for_planning(const Mesh& mesh, int max_faces, double max_error);

// The prefilter: optional remeshing (when options.remesh_edge > 0), then Taubin smoothing.
[[nodiscard]] Mesh prefilter(const Mesh& mesh, const PrefilterOptions& options);

}  // namespace rotomill
