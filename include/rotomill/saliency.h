// RotoMill stage "saliency": per-vertex and per-face importance in [0,1] (paper Sec. 3.3.2), from
// Lee, Varshney and Jacobs 2005, "Mesh saliency", followed by the paper's max-propagation and
// Laplacian smoothing; plus reading a user-supplied saliency file and combining the two.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <filesystem>
#include <vector>

namespace rotomill {

struct SaliencyOptions {
  double scale_fraction = 0.003;  // epsilon, as a fraction of the bbox diagonal (Lee et al.: 0.3%)
  int num_scales = 5;             // scales sigma_i = (i+2)*epsilon, i = 0..num_scales-1 (2e..6e)
  int curvature_rings = 2;        // k of the k-ring to which the mean-curvature quadric is fitted
  double min_contrast = 0.05;     // S_i range floor, fraction of mean |H| (0: Lee's plain min-max)
  int propagation_steps = 5;      // synchronous max-over-1-ring steps (paper: 5)
  int smoothing_steps = 20;       // Laplacian steps v <- v/2 + mean(1-ring)/2 (paper: 20)
};

// Signed mean curvature H = (k1+k2)/2 of every vertex, #V values in 1/(mesh length unit),
// positive where the surface is convex (+1/r on a sphere of radius r with outward faces). From a
// least-squares quadric fit z = ax^2+bxy+cy^2+dx+ey+f over the `rings`-ring of the vertex in its
// area-weighted normal frame (grown until it holds at least 10 vertices); 0 where the fit is
// degenerate (isolated vertex, zero normal, collinear neighbourhood). `rings` >= 1.
[[nodiscard]] std::vector<double> vertex_mean_curvature(const Mesh& mesh, int rings = 2);

// Automatic saliency of every vertex, #V values in [0,1] (not renormalised after the diffusion;
// 0 everywhere for a mesh without faces or with a zero-size bounding box). The mesh should be the
// unsmoothed input; positions must be finite. Deterministic for any number of threads.
// Throws InputError when an option is out of range (scale_fraction in (0,1], num_scales in
// [1,32], curvature_rings in [1,10], min_contrast >= 0, steps >= 0).
[[nodiscard]] std::vector<double> vertex_saliency(const Mesh& mesh,
                                                  const SaliencyOptions& options = {});

// Per-face value: arithmetic mean of the face's three vertex values (paper Sec. 3.3.2).
// `vertex_values` has #V entries. Returns #F values.
[[nodiscard]] std::vector<double> face_saliency(const Mesh& mesh,
                                                const std::vector<double>& vertex_values);

// A saliency field read from a file: one value in [0,1] per face (per_face) or per vertex.
struct UserSaliency {
  std::vector<double> values;
  bool per_face = true;
};

// Reads a user saliency field for a mesh with `num_vertices` vertices and `num_faces` faces from
//  * a PLY file (ASCII or binary, either endianness) with a scalar property named `saliency` on
//    its `face` element (preferred when both have one) or on its `vertex` element, whose element
//    count must equal num_faces or num_vertices respectively; or
//  * a text file with one number per line. Blank lines and lines starting with '#' are ignored.
//    The count must equal num_faces (taken per face) or num_vertices (per vertex); when the two
//    counts are equal the values are taken per face, unless a comment line "# per-vertex" appears
//    before the first number ("# per-face" is also accepted and forces per-face).
// Values must be finite and in [0,1].
// Throws IoError when the file cannot be opened and InputError, naming the file, when it is
// unparsable, has a non-finite or out-of-range value, or its count matches neither.
[[nodiscard]] UserSaliency read_user_saliency(const std::filesystem::path& path, int num_vertices,
                                              int num_faces);

// The user field as #F per-face values: returned as is when per_face, else the mean of each
// face's three vertex values (as face_saliency). Asserts that the sizes match `mesh`.
[[nodiscard]] std::vector<double> user_saliency_per_face(const Mesh& mesh,
                                                         const UserSaliency& user);

// Per-face maximum of the automatic and the user per-face fields (both #F; asserted).
[[nodiscard]] std::vector<double> combine_saliency(const std::vector<double>& automatic_face,
                                                   const std::vector<double>& user_face);

}  // namespace rotomill
