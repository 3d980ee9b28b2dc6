// RotoMill stage "segmentation" (paper section 3.3.1): every face outside the two end regions gets
// one of N side milling directions orthogonal to the rotation axis, by minimising the multi-label
// energy of paper eqs. 4-5 with alpha expansion (Boykov, Veksler, Zabih 2001) on libmaxflow.
// Machine frame: rotation axis = X through the origin.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/axis.h"
#include "rotomill/progress.h"
#include "rotomill/types.h"
#include "rotomill/visibility.h"

#include <array>
#include <vector>

namespace rotomill {

// Labels: 0..N-1 are the side directions d_k = (0, sin theta_k, cos theta_k), theta_k = 360 k / N
// degrees (the rotation about +X by theta_k turns d_k into +Z); label N is the top (+X), label N+1
// the bottom (-X). N = side_count.
[[nodiscard]] inline int top_label(int side_count) { return side_count; }
[[nodiscard]] inline int bottom_label(int side_count) { return side_count + 1; }
[[nodiscard]] inline bool is_side_label(int label, int side_count) { return label >= 0 && label < side_count; }

// The N+2 unit label directions, indexed by label.
[[nodiscard]] std::vector<Vec3> label_directions(int side_count);
// The A angle of a side label in degrees, 360 k / N in [0, 360): the rotation about +X that turns
// d_k into +Z. NaN for the two axial labels (no rotation about X brings +-X to +Z).
[[nodiscard]] double label_angle_deg(int label, int side_count);

// The N side-direction visibility sets (occlusion included), computed with one batched call.
[[nodiscard]] std::vector<FaceBitset> side_visibility(const VisibilityScene& scene, int side_count,
                                                      const VisibilityOptions& options = {});

struct SegmentationOptions {
  int side_directions = 120;     // N, number of side labels, in [2, 3600] (--side-directions; paper: 120)
  double compactness = 30.0;     // c of eq. 5: boundary cost per mean edge length of chart boundary, >= 0 (--compactness)
  double saliency_factor = 25.0; // s (paper's d) of eq. 5: extra boundary cost per mean edge length at saliency 1, >= 0 (--saliency-factor)
  int max_cycles = 30;           // maximum expansion cycles (full passes over the labels), >= 1
  double cycle_tolerance = 2e-3; // no further cycle after one that lowered the energy by less than this fraction of it, >= 0 (0: until no move applies)
  bool paired_moves = true;      // solve two consecutive moves of the order at once (same labels as one at a time, faster)
  double revisit_radius = 0.15;  // fraction of the bounding-box diagonal, >= 0: from a label's second expansion on, only the faces within about this far (as many face rings as mean edges) of a face changed since are variables (0: every component they touch, exact)
  VisibilityOptions visibility;  // the visibility test of the side directions (data term)
};

// Value of the data term for a face not visible from a label (paper eq. 4 "infinity"). The
// optimiser never evaluates it: a face is only ever offered labels that see it, so it is a hard
// constraint and never enters a max-flow graph. It only shows up in segmentation_energy() of a
// labelling that breaks the constraint. Even 1e9 faces at this cost total 1e16, far below the
// range of double (1.8e308) and exactly representable.
inline constexpr double kInfeasibleCost = 1e7;

struct Segmentation {
  std::vector<int> labels;                  // #F, one label per face in [0, N+1]
  std::vector<Vec3> directions;             // N+2 unit vectors, label_directions(N)
  std::vector<FaceBitset> side_visibility;  // N sets: faces visible from d_k (occlusion included)
  std::vector<int> usable_labels;           // side labels some face outside the end regions sees, ascending
  double energy = 0.0;                      // data_energy + smoothness_energy of `labels`
  double data_energy = 0.0;                 // sum of eq. 4 over the faces outside the end regions
  double smoothness_energy = 0.0;           // sum of the length-scaled eq. 5 over all edges
  double initial_energy = 0.0;              // energy of the start labelling (best data label per face)
  std::vector<double> cycle_energy;         // energy after each cycle, one entry per cycle
  int cycles = 0;                           // cycles run (the last one brought no decrease, or less than cycle_tolerance, unless max_cycles hit)
  int expansions = 0;                       // max-flow problems solved
  int resolved_expansions = 0;              // of them, second moves of a pair solved again after the first changed their subproblem
  std::vector<int> unseen_faces;            // faces outside the end regions visible from no side direction, ascending
  double unseen_area = 0.0;                 // their total area, mesh units squared
  double total_area = 0.0;                  // surface area of the mesh, mesh units squared
};

// Energy of a labelling: data term (eq. 4) over the faces outside the end regions and smoothness
// term (eq. 5) over every edge, in the same units as Segmentation::energy.
struct SegmentationEnergy {
  double data = 0.0;
  double smoothness = 0.0;
  [[nodiscard]] double total() const { return data + smoothness; }
};

// Segments `working` (machine frame, closed and outward oriented) into side labels around X.
// The end-region faces are fixed to labels N (top) and N+1 (bottom); no other face takes them.
// Data term: D(f, k) = 1 - n_f . d_k when f is visible from d_k, kInfeasibleCost otherwise; a face
// visible from no side direction (counted in unseen_faces) gets 1 - n_f . d_k for every usable
// label instead, so it takes the best-aligned label subject to smoothness.
// Smoothness: for adjacent faces p, q with different labels,
//   (compactness + saliency_factor * (sal_p + sal_q) / 2) * |shared edge| / mean_edge_length(working),
// so the boundary cost is a length measured in mean edges, independent of local tessellation.
// `face_saliency`: #F values in [0,1], or empty for zeros. Deterministic.
// Throws InputError for an option out of range, Error when face_saliency (size or a value outside
// [0,1]), the scene or the end regions do not match the mesh.
[[nodiscard]] Segmentation segment(const Mesh& working, const VisibilityScene& scene, const EndRegions& ends,
                                   const std::vector<double>& face_saliency, const SegmentationOptions& options,
                                   Progress* progress = nullptr);

// The energy segment() minimises, for any labelling (#F labels in [0, N+1]); `side_visibility`
// as in Segmentation. End-region faces on their own label cost no data; any face on a label that
// does not see it (or an end face off its label, or a side face on an end label) costs
// kInfeasibleCost, except unseen faces on side labels, which cost 1 - n.d.
[[nodiscard]] SegmentationEnergy segmentation_energy(const Mesh& working, const EndRegions& ends,
                                                     const std::vector<double>& face_saliency,
                                                     const std::vector<FaceBitset>& side_visibility,
                                                     const std::vector<int>& labels,
                                                     const SegmentationOptions& options);

}  // namespace rotomill
