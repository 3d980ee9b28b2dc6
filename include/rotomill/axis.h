// RotoMill stage "axis" (paper section 3.2): the rotation axis and the two end regions.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/progress.h"
#include "rotomill/types.h"
#include "rotomill/visibility.h"

#include <functional>
#include <vector>

namespace rotomill {

// The two end regions of an axis d (paper 3.2.1). Face ids, sorted ascending, disjoint.
struct EndRegions {
  std::vector<int> top;     // at the +d end, milled with the tool coming from +d
  std::vector<int> bottom;  // at the -d end, milled with the tool coming from -d
};

// Paper eqs. 2-3 for one axis, each term a sum of face areas (model units squared).
struct AxisScore {
  double top = 0.0;     // sum over top faces of a_i (n_i . d)
  double bottom = 0.0;  // sum over bottom faces of a_i (n_i . -d)
  double side = 0.0;    // sum over side faces of a_i (1 - |n_i . d|)
  [[nodiscard]] double total() const { return top + bottom + side; }
};

struct AxisCandidate {
  Vec3 direction = Vec3::UnitX();  // unit, on the upper hemisphere (z >= 0)
  AxisScore score;
  int top_faces = 0;
  int bottom_faces = 0;
};

struct AxisOptions {
  int candidates = 2000;           // Fibonacci samples on the hemisphere (--axis-candidates)
  int report_count = 5;            // best candidates kept in the result
  // Coarse to fine: every coarse_stride-th candidate is scored first, then every candidate within
  // refine_radius coarse spacings of the refine_seeds best ones. coarse_stride = 1 scores them all.
  int coarse_stride = 4;           // --axis-exhaustive sets 1
  int refine_seeds = 8;            // best coarse candidates whose neighbourhoods are refined
  double refine_radius = 2.0;      // neighbourhood radius, in coarse candidate spacings
  VisibilityOptions visibility;    // visibility test used to grow the end regions
  // End-region faces must satisfy n.d >= end_min_cos (plus visibility). 0.5 is where eq. 2 and
  // eq. 3 break even: a face with n.d > 0.5 scores more as an end face than as a side face, so
  // growth past that point would only lower the score and drag the region down steep walls.
  double end_min_cos = 0.5;        // --end-min-cos
};

struct AxisResult {
  AxisCandidate best;
  std::vector<AxisCandidate> ranking;  // best first, options.report_count entries at most
  EndRegions regions;                  // end regions of the best axis
  int evaluated = 0;                   // candidates scored
  int rejected_by_fit = 0;             // candidates for which the model does not fit the stock
};

// `count` unit directions spread uniformly over the hemisphere z >= 0 (golden-angle spiral,
// Swinbank & Purser 2006): z_i = 1 - (i + 0.5) / count, azimuth i * pi (3 - sqrt 5).
[[nodiscard]] std::vector<Vec3> fibonacci_hemisphere(int count);

// Topology precomputed once per mesh for repeated region growth.
struct RegionGrowthContext {
  std::vector<std::array<int, 3>> adjacency;     // face_adjacency(mesh)
  std::vector<int> hull_vertices;                // vertex ids on the convex hull
  std::vector<Vec3> hull_positions;              // their positions
  std::vector<std::vector<int>> hull_vertex_faces;  // faces around each hull vertex
};
[[nodiscard]] RegionGrowthContext make_region_growth_context(const Mesh& mesh);

// Grows the top and bottom regions for axis d (paper 3.2.1). Each starts at the extreme face along
// +d (-d) that is visible from there (a face around the hull vertices furthest along d) and grows
// across edges, always taking the highest face on its border, while that face is visible from +d
// (-d), occlusion included; it stops at the first border face that is not. So each region is a
// connected height field hugging its extremity. Only the faces reached are ray-tested.
// Returns sorted face lists.
// `min_cos` is the end-face alignment threshold (AxisOptions::end_min_cos); faces must also face d
// by more than the visibility options ask.
[[nodiscard]] EndRegions grow_end_regions(const RegionGrowthContext& context, const VisibilityScene& scene,
                                          const Vec3& d, double min_cos, const VisibilityOptions& options = {});
// The same in growth order (cheaper; what the search scores).
[[nodiscard]] EndRegions grow_end_regions_unsorted(const RegionGrowthContext& context, const VisibilityScene& scene,
                                                   const Vec3& d, double min_cos,
                                                   const VisibilityOptions& options = {});

// Same regions, in growth order, from precomputed full visibility bitsets of +d and -d (the
// brute-force path).
[[nodiscard]] EndRegions grow_end_regions_unsorted(const RegionGrowthContext& context, const VisibilityScene& scene,
                                                   const Vec3& d, const FaceBitset& visible_plus,
                                                   const FaceBitset& visible_minus, double min_cos,
                                                   const VisibilityOptions& options = {});

// Paper eqs. 2-3 for axis d with the given regions; each face weighs its own area.
[[nodiscard]] AxisScore score_axis(const std::vector<Vec3>& normals, const std::vector<double>& areas,
                                   const Vec3& d, const EndRegions& regions);

// Predicate telling whether the model fits the stock along axis d (empty = always).
using AxisFitTest = std::function<bool(const Vec3& d)>;

// Scores the candidates whose fit test passes (coarse to fine, see AxisOptions), growing the
// regions lazily, and returns the best (ties go to the lower candidate index). Parallel over
// candidates, deterministic.
// Throws InfeasibleError when no candidate fits.
[[nodiscard]] AxisResult search_rotation_axis(const Mesh& mesh, const VisibilityScene& scene,
                                              const AxisOptions& options, const AxisFitTest& fits = {},
                                              Progress* progress = nullptr);

// Exhaustive search computing full visibility of every face for +d and -d of every candidate:
// the baseline that the fast search must agree with (used by the benchmark and tests).
[[nodiscard]] AxisResult search_rotation_axis_brute_force(const Mesh& mesh, const VisibilityScene& scene,
                                                          const AxisOptions& options,
                                                          const AxisFitTest& fits = {},
                                                          Progress* progress = nullptr);

}  // namespace rotomill
