// RotoMill stage "details" (paper section 3.4): brings back the high frequencies the prefilter
// removed, by Laplacian surface reconstruction (Sorkine 2006) on the refined chart connectivity,
// constrained so that every face stays a height field for its chart's milling direction
// (Muntoni et al. 2018). Method and limits: docs/details.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/boundary_smoothing.h"
#include "rotomill/types.h"

#include <vector>

namespace rotomill {

struct DetailOptions {
  double min_draft_angle_deg = 0.0;  // degrees in [0, 90): a face is millable when n.d >= sin(this) (--min-draft-angle)
  double margin_deg = 0.5;           // degrees >= 0: the solver aims at n.d >= sin(min_draft + margin) so round-off stays feasible
  double anchor_weight = 0.1;        // w_a > 0, dimensionless: weight of || x - target || against the uniform Laplacian term (weak: low frequencies follow too)
  double penalty_weight = 100.0;     // mu > 0, dimensionless: initial weight of a violated linearised constraint (scaled by mean edge length^2)
  double penalty_growth = 4.0;       // >= 1: mu is multiplied by this for faces still violating after an iteration
  int support_rings = 6;             // >= 1: vertices within this many rings of a constrained face move in the solve; the rest stay on their targets
  int max_iterations = 12;           // >= 0: linearise-and-solve rounds before the local fallback
  int fallback_rounds = 8;           // >= 0: rounds of blending violating faces' vertices back toward the smoothed positions
};

struct DetailResult {
  Mesh restored;                     // connectivity of `refined`, restored positions
  int violating_faces_before = 0;    // faces of the targets (unconstrained solution) with n.d < sin(min_draft)
  int violating_faces = 0;           // faces of `restored` with n.d < sin(min_draft) (or degenerate)
  double violating_area = 0.0;       // their total area in `restored`, mesh units squared
  std::vector<int> unfixable_faces;  // ascending: the faces counted in violating_faces (reported, not accepted)
  int constrained_faces = 0;         // faces that entered the active set at some iteration
  int fallback_vertices = 0;         // vertices moved by the fallback blend toward the smoothed positions
  int iterations = 0;                // linearise-and-solve rounds run
  int untangled_vertices = 0;        // vertices moved back toward the smoothed surface to remove self-intersections
  double seconds = 0.0;              // wall-clock time of the call
};

// For each vertex of a refined mesh, the position of its vertex_origin on `model` (the
// barycentric interpolation of the model vertices of that face). `model` has the connectivity
// the origins refer to (the working mesh's faces, unsmoothed positions). Throws Error for an
// origin face out of range.
[[nodiscard]] std::vector<Vec3> detail_targets(const Mesh& model, const std::vector<SurfacePoint>& vertex_origin);

// Minimises || L x - L t ||^2 + w_a^2 || x - t ||^2 (t = detail_targets, L = uniform Laplacian of
// `refined`) subject to n_f(x) . d_{face_label[f]} >= sin(min_draft) for every face, with the
// constraints linearised and enforced by an active-set penalty. A face that violates on `refined`
// (smoothed) too and that the penalty cannot fix without moving a vertex farther from its target
// than the smoothing did is given up: the solve is redone around it and it keeps the detail
// geometry. Then a local blend toward the smoothed positions for the other faces still violating;
// what still violates is reported.
// With targets that already satisfy every constraint the result is exactly the targets.
// `label_dirs`: unit directions indexed by label. Throws InputError for sizes that do not match,
// a label out of range or an option out of range.
[[nodiscard]] DetailResult recover_details(const Mesh& refined, const std::vector<Vec3>& detail_targets,
                                           const std::vector<int>& face_label, const std::vector<Vec3>& label_dirs,
                                           const DetailOptions& options = {});

// Moves the vertices of self-intersecting faces of `restored` back toward `smoothed` (same
// connectivity): halfway per round, fully in the last of `max_rounds`. The reconstruction may fold
// thin features through each other; the smoothed mesh is taken to be free of self-intersections.
// Returns the number of vertices moved. Throws Error when the connectivities differ.
int untangle_self_intersections(Mesh& restored, const Mesh& smoothed, int max_rounds = 4);

// The faces of `mesh` with unit normal . label_dirs[face_label[f]] < sin(min_draft_angle_deg), or
// degenerate, ascending.
[[nodiscard]] std::vector<int> height_field_violations(const Mesh& mesh, const std::vector<int>& face_label,
                                                       const std::vector<Vec3>& label_dirs,
                                                       double min_draft_angle_deg = 0.0);

// Symmetric surface distance between two meshes (mesh units): each mesh is sampled (its vertices
// plus `samples` area-weighted points, fixed seed) and every sample's nearest point on the other
// mesh is found with an AABB tree. hausdorff = max over both directions; mean = average of the
// two directional means.
struct SurfaceDistance {
  double hausdorff = 0.0;
  double mean = 0.0;
};
[[nodiscard]] SurfaceDistance surface_distance(const Mesh& a, const Mesh& b, int samples = 100000);

}  // namespace rotomill
