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
  // Side-visibility re-ranking (AxisOptions::visibility_rerank), -1 when not computed:
  double unseen_area = -1.0;       // side faces visible from none of the sampled side directions (units^2)
  double adjusted_score = -1.0;    // score.total() minus those faces' side term: what re-ranking maximises
};

struct AxisOptions {
  int candidates = 2000;           // Fibonacci samples on the hemisphere (--axis-candidates)
  int report_count = 5;            // best candidates kept in the result
  // Coarse to fine: every coarse_stride-th candidate is scored first, then every candidate within
  // refine_radius coarse spacings of the refine_seeds best ones. coarse_stride = 1 scores them all.
  int coarse_stride = 4;           // --axis-exhaustive sets 1
  int refine_seeds = 4;            // best coarse candidates whose neighbourhoods are refined
  double refine_radius = 1.5;      // neighbourhood radius, in coarse candidate spacings
  // Side visibility (the paper's suggested extra term, 3.2.2): the `visibility_rerank` best
  // candidates at least `rerank_separation_deg` apart are re-scored without the side term of the
  // faces that none of `rerank_side_directions` directions around the axis can see, minus
  // `unseen_penalty` times their area (an axis through a part's holes leaves their walls
  // unmillable). 0 keeps the paper's score alone.
  int visibility_rerank = 12;         // --axis-rerank
  int rerank_side_directions = 16;    // side directions sampled per re-ranked axis
  double rerank_separation_deg = 15.0;  // minimum angle between re-ranked candidates, degrees
  double unseen_penalty = 40.0;       // extra cost per unit area of unseen side faces, in score units (--axis-unseen-penalty; issue 18: the reachable surface first)
  bool polish = false;             // pattern-search the best candidate off the sample grid (--axis-polish)
  double polish_min_step_deg = 0.1;   // pattern search stops below this step, degrees
  int polish_max_steps = 16;       // pattern search gives up after this many rounds of 8 evaluations
  VisibilityOptions visibility;    // visibility test used to grow the end regions
  // End-region faces must lean at least this angle away from parallel to the axis: n.d >
  // sin(end_min_angle_deg), besides being visible. 0 is the bare height-field condition, but then
  // a long wall tilted by less than the candidate spacing (a cylinder's side 1 degree off its
  // axis) floods into the end region and wrecks the score of near-exact axes; walls that steep are
  // side work anyway.
  double end_min_angle_deg = 3.0;  // --end-min-angle, degrees
};

struct AxisResult {
  AxisCandidate best;                  // the chosen axis (after polishing, when enabled)
  AxisCandidate best_candidate;        // the best sampled candidate by the paper's score (eqs. 2-3)
  std::vector<AxisCandidate> ranking;  // best first (by adjusted score when re-ranked), report_count at most
  EndRegions regions;                  // end regions of the best axis
  int evaluated = 0;                   // candidates scored
  int rejected_by_fit = 0;             // candidates for which the model does not fit the stock
};

// sin(options.end_min_angle_deg): the n.d threshold of end-region faces.
[[nodiscard]] double end_min_cos(const AxisOptions& options);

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
// `min_cos` is the end-face alignment threshold, sin(AxisOptions::end_min_angle_deg); faces must also face d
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
