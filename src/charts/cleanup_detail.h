// Internal pieces of the small-chart clean-up (include/rotomill/charts.h, remove_small_charts);
// not a public header. Method: docs/charts.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/charts.h"
#include "rotomill/mesh.h"
#include "rotomill/types.h"
#include "rotomill/visibility.h"

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace rotomill::cleanup_detail {

// Per-face data of the mesh being cleaned, shared by the dissolve flood and the merge choice.
struct Context {
  const std::vector<std::array<int, 3>>& adjacency;
  const std::vector<Vec3>& normals;
  const std::vector<Vec3>& centroids;
  const std::vector<double>& areas;
  const std::vector<Vec3>& directions;       // N + 2 label directions
  const std::vector<FaceBitset>& visibility;  // N side visibility sets
  const std::vector<std::uint8_t>& seen;      // 1 when some side direction sees the face
  int side_count;
};

// The per-face data a Context refers to, made once from the mesh and the N side visibility sets.
struct FaceData {
  FaceData(const Mesh& mesh, const std::vector<FaceBitset>& visibility, int side_count);
  [[nodiscard]] Context context() const {
    return {adjacency, normals, centroids, areas, directions, visibility, seen, side_count};
  }

  std::vector<std::array<int, 3>> adjacency;
  std::vector<Vec3> normals;
  std::vector<Vec3> centroids;
  std::vector<double> areas;
  std::vector<Vec3> directions;
  const std::vector<FaceBitset>& visibility;
  std::vector<std::uint8_t> seen;
  int side_count;
  double total_area = 0.0;  // mesh units squared
};

// How well one side label serves a set of faces: `hidden` = area of the faces that some side
// direction sees but this one does not (faces no side direction sees are hidden under every
// label and left out), `fidelity` = sum of a_f n_f . d (the complement of eq. 4's data term).
struct LabelScore {
  double hidden = 0.0;
  double fidelity = 0.0;
};

// The score of side label `label` for `faces`.
[[nodiscard]] LabelScore label_score(const Context& context, const std::vector<int>& faces, int label);
// The score of every side label (N entries) for `faces`: label_score of each.
[[nodiscard]] std::vector<LabelScore> label_scores(const Context& context, const std::vector<int>& faces);

// The score of `faces` under the labels they carry in `labels`.
[[nodiscard]] LabelScore current_score(const Context& context, const std::vector<int>& faces,
                                       const std::vector<int>& labels);

// Per-face marks for the floods, so that no flood has to clear an array: a flood takes a fresh
// value from `next` and a face is marked when its entry equals that value.
struct Marks {
  explicit Marks(int num_faces) : queued(num_faces, -1), visited(num_faces, -1) {}
  std::vector<int> queued;   // dissolve(): faces queued in the current phase
  std::vector<int> visited;  // connectivity checks
  int next = 0;
};

// Flood dissolve of one chart into its side neighbours (the paper's border-inwards reassignment,
// seeing labels first). Changes only the faces of `chart`.
void dissolve(const Context& context, const Chart& chart, std::vector<int>& labels, Marks& marks);

// A merge of a whole small chart into one side neighbour that is turned to `label` at the same
// time; the faces of the two that `label` does not see are handed over to the charts around them
// that see them (the flood of dissolve()) (-1 chart: none better than the flood dissolve).
struct RedirectedMerge {
  int chart = -1;            // the neighbour that absorbs the small chart
  int label = -1;            // the side label it then carries
  double hidden_gain = 0.0;  // hidden area saved against the flood dissolve, mesh units squared
  std::vector<std::array<int, 2>> relabel;  // (face, new label) for every face of the two charts
};

// Scores of a chart, computed once per chart and pass: under every side label (label_scores of its
// faces), or under its own label only (label_score), which is all a neighbour of a small chart
// needs: a 120th of the work with 120 directions, and the neighbours are the large charts.
class ScoreCache {
 public:
  ScoreCache(const Context& context, const std::vector<Chart>& charts) : context_(context), charts_(charts) {}
  const std::vector<LabelScore>& of(int chart);
  const LabelScore& on_own_label(int chart);

 private:
  const Context& context_;
  const std::vector<Chart>& charts_;
  std::vector<std::vector<LabelScore>> scores_;
  std::vector<LabelScore> own_;
  std::vector<char> own_known_;
};

// The best redirected merge of `small` (a side chart, already flood-dissolved in `labels`) into
// one of its side neighbours, turned to a side label within max_turn labels of its own that sees
// more of the small chart than the flood does: the least hidden area over the two charts, then the
// largest fidelity, then the lowest chart id and label. The absorbing chart must stay connected
// and keep at least min(min_area, its area). It is returned only when it hides less area than
// `flood` (the score of the small chart's faces after the flood, the neighbours keeping their
// labels). `labels` is used as scratch and given back unchanged.
[[nodiscard]] RedirectedMerge best_redirected_merge(const Context& context, const std::vector<Chart>& charts,
                                                    const Chart& small, const LabelScore& flood, int max_turn,
                                                    double min_area, ScoreCache& cache, std::vector<int>& labels,
                                                    Marks& marks);

// The faces that their segmented side label (`segmented`) sees and their current side label
// (`labels`) does not: the surface the clean-up hid (1 per such face).
[[nodiscard]] std::vector<std::uint8_t> lost_faces(const Context& context, const std::vector<int>& segmented,
                                                   const std::vector<int>& labels);

// How far a rescue may go (rescue_lost_faces).
struct RescueSettings {
  double min_area = 0.0;          // mesh units squared: the least area of a chart the rescue makes of its own
  double max_corridor = 0.0;      // mesh units: the longest corridor, along face centroids (0: no corridors)
  double interior_weight = 1.0;   // a corridor's length counts this many times where it runs inside a chart rather than along a border (>= 1)
  bool join_small_pieces = false; // a new direction counts only the pieces it can keep, and small pieces join up through corridors (the final geometry)
  std::function<void(int)> complete_visibility;  // fills in a label's bits of every face before the joining tries it (none: the sets are complete)
};

// Gives the `lost` faces (each seen by some side direction, not by its label's) a label that
// sees them: first the side charts around them whose direction sees them, grown in from their
// borders; then, per connected piece of what is left, the direction of a chart still standing:
// through a corridor of faces that direction sees to the nearest face carrying it, when one lies
// within settings.max_corridor, else as a chart of its own, again for the rest; what none of those
// sees, new directions chosen greedily (the one seeing most of it, while that is at least
// settings.min_area). A piece that so becomes a chart of its own below min_area keeps its labels.
// With join_small_pieces, a new direction counts only the pieces it can keep, and what is still
// lost at the end joins up: pieces one direction sees, each too small alone, become one chart
// through corridors once together they hold min_area, or join a chart of that direction. Only the
// lost faces' bits of context.visibility are read, the standing labels' bits of every face when
// max_corridor > 0, and with join_small_pieces those of the directions it tries, after
// complete_visibility(label) (when given) has filled them in. `labels` is updated in place.
// Deterministic.
void rescue_lost_faces(const Context& context, std::vector<std::uint8_t> lost, std::vector<int>& labels,
                       const RescueSettings& settings);

// What a rescue changed from `before` to `after` on `mesh` (`data` made from it): the faces and
// their area, the side labels no side face carried before, and the side charts of `after` below
// min_chart_area (a fraction of the surface) that hold changed faces.
[[nodiscard]] RescueResult rescue_summary(const Mesh& mesh, const FaceData& data, const std::vector<int>& before,
                                          const std::vector<int>& after, double min_chart_area);

// On the final geometry (the rescue there and the hidden floor): per label l, the faces of
// faces_by_label[l] that directions[l] does not see, labels side by side.
[[nodiscard]] std::vector<std::vector<int>> hidden_from_own_direction(const VisibilityScene& scene,
                                                                      const std::vector<std::vector<int>>& faces_by_label,
                                                                      const std::vector<Vec3>& directions,
                                                                      const VisibilityOptions& options);
// Per direction k < side_count, which of `faces` directions[k] sees (bits of the other faces stay
// clear), directions side by side.
[[nodiscard]] std::vector<FaceBitset> seen_among(const VisibilityScene& scene, const std::vector<int>& faces,
                                                 const std::vector<Vec3>& directions, int side_count,
                                                 const VisibilityOptions& options);

}  // namespace rotomill::cleanup_detail
