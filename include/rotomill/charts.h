// RotoMill stage "charts" (paper section 3.3.3): charts are the connected components of faces
// sharing one label; charts below a minimum area are merged into their neighbours.
// Labels follow segmentation.h: 0..N-1 side directions, N top (+X), N+1 bottom (-X).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"
#include "rotomill/visibility.h"

#include <array>
#include <vector>

namespace rotomill {

enum class ChartKind : int { top = 0, bottom = 1, side = 2 };

// Kind of the charts carrying `label` (N = side_count is top, N+1 bottom, anything else side).
[[nodiscard]] ChartKind chart_kind(int label, int side_count);

struct Chart {
  int id = 0;                    // index in the chart list
  int label = 0;                 // the label of all its faces
  ChartKind kind = ChartKind::side;
  std::vector<int> faces;        // ascending face ids, edge-connected
  double area = 0.0;             // mesh units squared
  std::vector<int> neighbors;    // ids of the charts sharing an edge with it, ascending
};

struct ChartOptions {
  double min_chart_area = 0.01;  // side charts below this fraction of the total surface area are merged away (--min-chart-area)
  double max_orphan_fraction = 1.0;  // a small chart is kept when more than this fraction of its area is seen by none of its side neighbours' directions (1 = always merge)
  bool redirect_merges = true;       // when the flood dissolve leaves faces unseen, merge the small chart whole into a neighbour turned to a direction that sees more (--no-redirected-merge)
  double merge_max_turn_deg = 180.0; // largest turn of that neighbour's direction, degrees in [0, 180] (180: any side direction; --merge-max-turn)
  double min_rescue_area = 1e-4;     // fraction of the surface: surface the merges hid goes back to a direction that sees it, as a chart of its own when at least this large (0: no rescue; --min-rescue-area)
  double rescue_corridor = 0.10;     // fraction of the bounding-box diagonal: a rescued piece joins a standing chart of a direction that sees it through a corridor of faces that direction sees, up to this long (0: no corridors)
  double final_rescue_corridor = 0.60;  // fraction of the bounding-box diagonal: the same on the final geometry, where small pieces one direction sees also join each other (0: no corridors)
  double final_corridor_interior_weight = 3.0;  // >= 1: there a corridor's length counts this many times inside a chart, once along a chart's border (corridors follow the seams already there)
};

// Connected components of same-label faces over shared edges: one chart id per face, ids in
// [0, count) ordered by the lowest face of each chart. `adjacency` = face_adjacency(mesh);
// `labels` has #F entries.
[[nodiscard]] std::vector<int> chart_ids(const Mesh& mesh, const std::vector<std::array<int, 3>>& adjacency,
                                         const std::vector<int>& labels);

// The charts of a labelling, indexed by the ids of chart_ids().
[[nodiscard]] std::vector<Chart> charts_of(const Mesh& mesh, const std::vector<std::array<int, 3>>& adjacency,
                                           const std::vector<int>& labels, int side_count);

// After boundary smoothing (`parent_face`: the input face each output face lies in): an output
// face whose side label differs from its parent's (`parent_labels`) and whose parent that label's
// direction does not see takes its parent's label back when that one sees the parent (a piece
// lies in its parent's plane, so the parent's visibility is its own). `visibility`: the N side
// sets of the parent mesh. Returns the number of faces so relabelled; `labels` in place.
int keep_pieces_where_seen(const std::vector<int>& parent_face, const std::vector<int>& parent_labels,
                           const std::vector<FaceBitset>& visibility, std::vector<int>& labels, int side_count);

// Side charts smaller than `min_area` (mesh units squared) that have a side neighbour take the
// label of a side neighbour, smallest first, until none is left: the pieces that boundary
// smoothing or the final rescue cuts off a thin chart. With a `scene` (built over `mesh`), the
// neighbour whose direction sees the most of the piece (ray test from the centroids with
// `visibility`) wins; then the one sharing the most boundary length; ties: lowest label.
// Returns the number of charts so merged. `labels` is updated in place. Deterministic.
int merge_fragments(const Mesh& mesh, std::vector<int>& labels, int side_count, double min_area,
                    const VisibilityScene* scene = nullptr, const VisibilityOptions& visibility = {});

struct CleanupResult {
  int charts_before = 0;                // charts of the input labelling
  int charts_after = 0;                 // charts of the output labelling
  int removed_charts = 0;               // small side charts dissolved
  int reassigned_faces = 0;             // faces whose label changed
  int lost_visibility_faces = 0;        // of those, faces their old label saw and their new label does not
  double lost_visibility_area = 0.0;    // their area, mesh units squared
  double threshold_area = 0.0;          // min_chart_area * total area, mesh units squared
  std::vector<int> kept_small_charts;   // ids (in charts_of the output) of side charts still below the
                                        // threshold: they touch no other side chart
  int passes = 0;                       // merge passes run
  int redirected_merges = 0;            // of removed_charts, those merged whole into a neighbour turned to a new direction
  double redirected_hidden_gain = 0.0;  // hidden area those merges saved against the flood dissolve, mesh units squared
};

// Removes the side charts smaller than options.min_chart_area of the total area (paper 3.3.3).
// Each is dissolved from its border inwards: a face takes the label of an adjacent, already
// reassigned face or neighbouring side chart, preferring a label whose direction sees it
// (`side_visibility`, N sets as in Segmentation): first a flood with seeing labels only, then a
// sweep of the faces left with the largest n . d (ties: lowest label).
// When that flood leaves faces that some side direction sees on a label that does not see them
// (and options.redirect_merges), the small chart is instead merged whole into the side neighbour
// and the side label (within merge_max_turn_deg of the neighbour's) that hide the least area of
// the two charts together, if that is less than the flood hides; ties: largest sum a n.d, then
// lowest chart id and label. The neighbour's faces all take that label.
// End-region charts (labels N, N+1) are never removed and never receive faces. Smallest charts
// first (ties by lowest id), repeated until no side chart below the threshold has a side
// neighbour. `labels`: #F labels in [0, N+1], updated in place. Deterministic.
// Throws InputError when min_chart_area is outside [0, 1] or merge_max_turn_deg outside [0, 180],
// Error on size mismatches.
CleanupResult remove_small_charts(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                                  std::vector<int>& labels, const ChartOptions& options, int side_count);

struct RescueResult {
  int faces = 0;                // faces given back to a direction that sees them
  double area = 0.0;            // their area, mesh units squared
  std::vector<int> new_labels;  // side labels no chart carried before (new steps)
  std::vector<int> charts;      // ids (in charts_of the output) of the side charts below min_chart_area holding rescued faces
};

// The rescue after the small-chart removal and the re-aiming (issue 18: the surface the tools
// reach comes first, then few charts): every face that its segmented side label (`segmented`)
// sees and its current side label does not goes back to a side label that sees it: first the
// bordering side charts whose direction sees it, grown in from their borders; then per connected
// piece of what is left, the label of a chart still standing (joined to that chart through a
// corridor of faces its direction sees, up to options.rescue_corridor of the diagonal long, or
// else as a chart of its own) that sees most of the piece (the same
// A index: no new step), again for the rest; what none of those sees, new labels chosen greedily
// (the one seeing most of it, while that is at least min_rescue_area of the surface). A piece that
// so becomes a chart of its own smaller than min_rescue_area keeps its labels. Nothing happens
// when options.min_rescue_area is 0. `labels` is updated in place. Deterministic.
RescueResult rescue_hidden_faces(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                                 const std::vector<int>& segmented, std::vector<int>& labels, const ChartOptions& options,
                                 int side_count);

// The same rescue on the final geometry (after boundary smoothing and detail recovery, which
// move faces and so what each direction sees): every side face that its own label's direction
// does not see (ray test from its centroid with `visibility`, on `scene` built over `mesh`) and
// some side direction does goes back to a side label that sees it, as rescue_hidden_faces does:
// the bordering charts first, then a standing chart's direction (corridors up to
// options.final_rescue_corridor of the diagonal), then new ones, each new chart at least
// min_rescue_area of the surface. Here, where the hidden area is final, a new direction takes only
// pieces it can keep, and small pieces that one direction sees join each other (or a chart of
// that direction) through corridors of faces it sees until together they hold min_rescue_area.
// Nothing happens when options.min_rescue_area is 0. `labels` is updated in place.
// Deterministic, whatever the thread count.
RescueResult rescue_hidden_on_final(const Mesh& mesh, const VisibilityScene& scene, std::vector<int>& labels,
                                    const ChartOptions& options, int side_count, const VisibilityOptions& visibility = {});

struct ReaimResult {
  int reaimed_charts = 0;      // side charts whose direction changed
  double hidden_before = 0.0;  // side-chart area not seen by its chart's direction, before (mesh units squared)
  double hidden_after = 0.0;   // the same after re-aiming
};

// Turns each side chart whose direction does not see all its faces to the direction within
// +-max_turn_deg that sees the most of its area (ties: the better aligned, sum of a n.d), using
// `side_visibility` (N sets as in Segmentation). Faces keep their chart; only its label changes,
// so two neighbours that end on one label become one chart. Deterministic.
ReaimResult reaim_side_charts(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                              std::vector<int>& labels, int side_count, double max_turn_deg = 30.0);

// Per chart, the area of its faces not visible from its own label direction (ray test from the
// face centroids with `options`), mesh units squared. One visibility query per distinct label.
[[nodiscard]] std::vector<double> chart_hidden_areas(const Mesh& mesh, const VisibilityScene& scene,
                                                     const std::vector<Chart>& charts, int side_count,
                                                     const VisibilityOptions& options = {});

// The floor of the hidden area (issue 18): the surface that no direction its chart may take sees
// at all, so that no segmentation could do better there. A face of a side chart is in it when
// none of the `side_count` side directions sees it; a face of an end chart when its own axial
// direction does not. Ray tests from the face centroids with `options`, as chart_hidden_areas.
struct HiddenFloor {
  std::vector<char> in_floor;                 // per face of `mesh`
  double area = 0.0;                          // mesh units squared
  std::vector<double> chart_hidden_in_floor;  // per chart: the part of its hidden area in the floor
};
[[nodiscard]] HiddenFloor hidden_floor(const Mesh& mesh, const VisibilityScene& scene, const std::vector<Chart>& charts,
                                       int side_count, const VisibilityOptions& options = {});

}  // namespace rotomill
