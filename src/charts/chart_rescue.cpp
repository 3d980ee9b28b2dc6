// SPDX-License-Identifier: GPL-3.0-or-later
// The rescue (issue 18: the surface the tools reach comes before few charts): faces that a
// direction sees but their chart's direction does not, after the small-chart removal (on the
// working mesh) and again on the final geometry, go back to a direction that sees them: a
// bordering chart's, a standing chart's through a corridor or as a chart of its own (the same A
// index, no new step), else as few new directions as cover the rest. What the rescue keeps as a
// chart of its own must hold at least min_rescue_area of the surface; smaller pieces stay as they
// were, their surface hidden.
#include "cleanup_detail.h"
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

namespace rotomill::cleanup_detail {

namespace {

// The side label among `candidates` that sees the most area of `faces` (then the largest sum
// a n.d, then the lowest label); -1 when none sees any of them.
int best_seeing_label(const Context& context, const std::vector<int>& faces, const std::vector<int>& candidates) {
  int best = -1;
  double best_seen = 0.0, best_fidelity = -std::numeric_limits<double>::infinity();
  for (const int label : candidates) {
    double seen = 0.0, fidelity = 0.0;
    for (const int f : faces)
      if (context.visibility[label].test(f)) {
        seen += context.areas[f];
        fidelity += context.areas[f] * context.normals[f].dot(context.directions[label]);
      }
    if (seen > best_seen || (seen == best_seen && seen > 0.0 && fidelity > best_fidelity)) {
      best = label;
      best_seen = seen;
      best_fidelity = fidelity;
    }
  }
  return best;
}

// The labels a rescue is building: `lost` marks the faces still without a seeing label,
// `rescued` holds every face's label so far.
struct RescueState {
  const Context& context;
  std::vector<std::uint8_t>& lost;
  std::vector<int>& rescued;
};

// A lost face next to a side chart whose direction sees it joins that chart (no new chart, no new
// step), breadth-first in rounds, each round decided on the labels of the round before (the
// largest n . d among the seeing labels offered, then the lowest).
void grow_from_bordering_charts(RescueState& state) {
  const Context& context = state.context;
  const int num = static_cast<int>(state.rescued.size());
  std::vector<std::array<int, 2>> taken;
  for (;;) {
    taken.clear();
    for (int f = 0; f < num; ++f) {
      if (!state.lost[f]) continue;
      int best = -1;
      double best_dot = -std::numeric_limits<double>::infinity();
      for (const int g : context.adjacency[f]) {
        if (g < 0 || state.lost[g]) continue;
        const int l = state.rescued[g];
        if (!is_side_label(l, context.side_count) || !context.visibility[l].test(f)) continue;
        const double dot = context.normals[f].dot(context.directions[l]);
        if (dot > best_dot || (dot == best_dot && l < best)) {
          best = l;
          best_dot = dot;
        }
      }
      if (best >= 0) taken.push_back({f, best});
    }
    if (taken.empty()) return;
    for (const auto& [f, l] : taken) {
      state.rescued[f] = l;
      state.lost[f] = 0;
    }
  }
}

// Corridors to standing charts, with the scratch memory the searches share.
class Corridors {
 public:
  Corridors(RescueState& state, double max_length, double interior_weight)
      : state_(state),
        max_length_(max_length),
        interior_weight_(interior_weight),
        distance_(state.rescued.size(), std::numeric_limits<double>::infinity()),
        parent_(state.rescued.size(), -1),
        crossing_(state.rescued.size(), 0),
        visited_(state.rescued.size(), 0) {}

  // For a lost piece (`faces`) that directions of `standing` see, best-seeing first: the shortest
  // corridor (along face centroids, through faces that direction sees, at most max_length long)
  // from the piece's faces it sees to a face carrying it, unless the corridor would cut a chart
  // it crosses in two. The corridor and those faces take the label; `faces` keeps the rest.
  void join(std::vector<int>& faces, std::vector<int> standing) {
    const Context& context = state_.context;
    while (!faces.empty() && !standing.empty()) {
      const int label = best_seeing_label(context, faces, standing);
      if (label < 0) return;
      standing.erase(std::find(standing.begin(), standing.end(), label));
      const std::vector<int> corridor = shortest_corridor(faces, label);
      if (corridor.empty() || splits_a_chart(corridor)) continue;
      for (const int f : corridor) state_.rescued[f] = label, state_.lost[f] = 0;
      std::vector<int> still;
      for (const int f : faces) {
        if (context.visibility[label].test(f)) {
          state_.rescued[f] = label;
          state_.lost[f] = 0;
        } else {
          still.push_back(f);
        }
      }
      faces.swap(still);
    }
  }

  // Pieces of surface still lost (`left`) that `label` sees, each below the size of a chart of
  // its own, joined into one chart by corridors of faces `label` sees: from the largest such piece
  // (ties: its lowest face), a Dijkstra reaches out up to max_length from what is joined so far
  // and takes in the nearest piece, or a chart already carrying `label`, with the corridor to it,
  // until the pieces hold `min_area` or the chart is reached. A corridor that would cut a chart in
  // two ends the search. Returns true and relabels when it succeeds; changes nothing otherwise.
  bool join_pieces(const std::vector<std::uint8_t>& left, int label, double min_area) {
    const Context& context = state_.context;
    const FaceBitset& sees = context.visibility[label];
    const int num = static_cast<int>(left.size());
    // The pieces: connected lost faces `label` sees.
    std::vector<int> piece_of(num, -1);
    std::vector<double> piece_area;
    std::vector<std::vector<int>> pieces;
    for (int start = 0; start < num; ++start) {
      if (!left[start] || piece_of[start] >= 0 || !sees.test(start)) continue;
      const int id = static_cast<int>(pieces.size());
      std::vector<int> faces{start};
      piece_of[start] = id;
      double area = 0.0;
      for (std::size_t head = 0; head < faces.size(); ++head) {
        area += context.areas[faces[head]];
        for (const int g : context.adjacency[faces[head]])
          if (g >= 0 && left[g] && piece_of[g] < 0 && sees.test(g)) piece_of[g] = id, faces.push_back(g);
      }
      pieces.push_back(std::move(faces));
      piece_area.push_back(area);
    }
    if (pieces.empty()) return false;
    int first = 0;
    for (int k = 1; k < static_cast<int>(pieces.size()); ++k)
      if (piece_area[k] > piece_area[first]) first = k;
    std::vector<std::uint8_t> joined(num, 0);
    std::vector<int> members;
    Queue queue;
    const auto take = [&](const std::vector<int>& faces) {
      for (const int f : faces) {
        joined[f] = 1;
        members.push_back(f);
        if (distance_[f] == std::numeric_limits<double>::infinity()) reached_.push_back(f);
        distance_[f] = 0.0;
        parent_[f] = -1;
        queue.emplace(0.0, f);
      }
    };
    take(pieces[first]);
    double area = piece_area[first];
    bool done = false;
    while (!queue.empty() && !done) {
      const auto [d, f] = queue.top();
      queue.pop();
      if (d > distance_[f]) continue;
      if (!joined[f]) {
        const bool reaches_chart = !left[f] && state_.rescued[f] == label;
        if (piece_of[f] >= 0 || reaches_chart) {
          std::vector<int> path;
          for (int g = reaches_chart ? parent_[f] : f; g >= 0 && !joined[g]; g = parent_[g]) path.push_back(g);
          std::vector<int> corridor;
          for (const int g : path)
            if (piece_of[g] < 0) corridor.push_back(g);
          if (splits_a_chart(corridor)) break;
          take(path);
          if (reaches_chart) {
            done = true;
          } else {
            take(pieces[piece_of[f]]);
            area += piece_area[piece_of[f]];
            done = area >= min_area;
          }
          continue;
        }
      }
      relax_neighbours(f, d, sees, queue);  // joined faces sit at distance 0: never relaxed again
    }
    reset_search();
    if (!done) return false;
    for (const int f : members) state_.rescued[f] = label, state_.lost[f] = 0;
    return true;
  }

 private:
  using Entry = std::pair<double, int>;  // (corridor length so far, face)
  using Queue = std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>>;

  // One Dijkstra step of a corridor search: the side faces next to f that `sees` holds, reached
  // from f at length d, up to max_length_.
  void relax_neighbours(int f, double d, const FaceBitset& sees, Queue& queue) {
    for (const int g : state_.context.adjacency[f]) {
      if (g < 0 || !is_side_label(state_.rescued[g], state_.context.side_count) || !sees.test(g)) continue;
      const double e = d + step_length(f, g);
      if (e > max_length_ || e >= distance_[g]) continue;
      if (distance_[g] == std::numeric_limits<double>::infinity()) reached_.push_back(g);
      distance_[g] = e;
      parent_[g] = f;
      queue.emplace(e, g);
    }
  }
  // Forgets the distances and parents of the last search.
  void reset_search() {
    for (const int f : reached_) distance_[f] = std::numeric_limits<double>::infinity(), parent_[f] = -1;
    reached_.clear();
  }

  // A corridor's length from face f to its neighbour g: between their centroids, interior_weight_
  // times that where g lies inside a chart (every neighbour on its label), so that corridors
  // follow the borders already there rather than cut a new seam across a chart.
  [[nodiscard]] double step_length(int f, int g) const {
    const double length = (state_.context.centroids[g] - state_.context.centroids[f]).norm();
    if (interior_weight_ == 1.0) return length;
    for (const int h : state_.context.adjacency[g])
      if (h >= 0 && state_.rescued[h] != state_.rescued[g]) return length;
    return interior_weight_ * length;
  }

  // Dijkstra from the faces of `faces` that `label` sees, ordered by (distance, face), to the
  // first face already carrying `label`: the faces of the path before it (the piece's own start
  // face last), or nothing when none lies within max_length.
  std::vector<int> shortest_corridor(const std::vector<int>& faces, int label) {
    const Context& context = state_.context;
    Queue queue;
    for (const int f : faces)
      if (context.visibility[label].test(f)) {
        distance_[f] = 0.0;
        parent_[f] = -1;
        reached_.push_back(f);
        queue.emplace(0.0, f);
      }
    int found = -1;
    while (!queue.empty()) {
      const auto [d, f] = queue.top();
      queue.pop();
      if (d > distance_[f]) continue;
      if (!state_.lost[f] && state_.rescued[f] == label) {
        found = f;
        break;
      }
      relax_neighbours(f, d, context.visibility[label], queue);
    }
    std::vector<int> corridor;
    if (found >= 0)
      for (int f = parent_[found]; f >= 0; f = parent_[f]) corridor.push_back(f);
    reset_search();
    return corridor;
  }

  // Would relabelling `corridor` cut a chart it crosses in two? Per label it takes faces from,
  // the faces of that label around the corridor must stay connected without it.
  bool splits_a_chart(const std::vector<int>& corridor) {
    const Context& context = state_.context;
    const std::vector<int>& rescued = state_.rescued;
    ++crossing_stamp_;
    for (const int f : corridor) crossing_[f] = crossing_stamp_;
    std::vector<int> labels_crossed;
    for (const int f : corridor)
      if (!state_.lost[f] && std::find(labels_crossed.begin(), labels_crossed.end(), rescued[f]) == labels_crossed.end())
        labels_crossed.push_back(rescued[f]);
    for (const int old : labels_crossed) {
      std::vector<int> around;
      for (const int f : corridor)
        for (const int g : context.adjacency[f])
          if (g >= 0 && crossing_[g] != crossing_stamp_ && rescued[g] == old) around.push_back(g);
      if (around.empty()) continue;
      ++visited_stamp_;
      std::vector<int> queue{around.front()};
      visited_[around.front()] = visited_stamp_;
      for (std::size_t head = 0; head < queue.size(); ++head)
        for (const int g : context.adjacency[queue[head]])
          if (g >= 0 && visited_[g] != visited_stamp_ && crossing_[g] != crossing_stamp_ && rescued[g] == old) {
            visited_[g] = visited_stamp_;
            queue.push_back(g);
          }
      for (const int g : around)
        if (visited_[g] != visited_stamp_) return true;
    }
    return false;
  }

  RescueState& state_;
  double max_length_;
  double interior_weight_;
  std::vector<double> distance_;
  std::vector<int> parent_, reached_;
  std::vector<int> crossing_, visited_;  // stamps
  int crossing_stamp_ = 0, visited_stamp_ = 0;
};

// The faces of `faces` (all marked in `open`) that `label` sees, in connected pieces (through
// open faces `label` sees); a piece counts when it holds at least min_area or borders a face
// outside `open` that already carries `label`. Returns the counted area; `taken` gets the
// counted pieces' faces, in order. `component_of` is scratch (all -1 on entry and on return).
double keepable_pieces(const Context& context, const std::vector<int>& faces, const std::vector<std::uint8_t>& open,
                       const std::vector<int>& rescued, int label, double min_area, std::vector<int>& component_of,
                       std::vector<int>& taken) {
  taken.clear();
  const FaceBitset& sees = context.visibility[label];
  double counted = 0.0;
  std::vector<int> piece;
  for (const int start : faces) {
    if (component_of[start] >= 0 || !sees.test(start)) continue;
    piece.assign(1, start);
    component_of[start] = start;
    double area = 0.0;
    bool borders = false;
    for (std::size_t head = 0; head < piece.size(); ++head) {
      const int f = piece[head];
      area += context.areas[f];
      for (const int g : context.adjacency[f]) {
        if (g < 0) continue;
        if (!open[g]) {
          borders = borders || rescued[g] == label;
        } else if (component_of[g] < 0 && sees.test(g)) {
          component_of[g] = start;
          piece.push_back(g);
        }
      }
    }
    if (area >= min_area || borders) {
      counted += area;
      taken.insert(taken.end(), piece.begin(), piece.end());
    }
  }
  for (const int f : faces) component_of[f] = -1;
  std::sort(taken.begin(), taken.end());
  return counted;
}

}  // namespace

std::vector<std::uint8_t> lost_faces(const Context& context, const std::vector<int>& segmented,
                                     const std::vector<int>& labels) {
  const int num = static_cast<int>(labels.size());
  const int n = context.side_count;
  std::vector<std::uint8_t> lost(num, 0);
  for (int f = 0; f < num; ++f)
    lost[f] = is_side_label(segmented[f], n) && is_side_label(labels[f], n) &&
              context.visibility[segmented[f]].test(f) && !context.visibility[labels[f]].test(f);
  return lost;
}

void rescue_lost_faces(const Context& context, std::vector<std::uint8_t> lost, std::vector<int>& labels,
                       const RescueSettings& settings) {
  const double min_area = settings.min_area, max_corridor = settings.max_corridor;
  const bool join_small_pieces = settings.join_small_pieces;
  const int num = static_cast<int>(labels.size());
  const int n = context.side_count;
  if (std::find(lost.begin(), lost.end(), 1) == lost.end()) return;
  const std::vector<std::uint8_t> lost_at_start = lost;
  std::vector<int> rescued = labels;
  RescueState state{context, lost, rescued};
  grow_from_bordering_charts(state);
  std::vector<std::uint8_t> kept_label(n, 0);
  for (int f = 0; f < num; ++f)
    if (is_side_label(labels[f], n)) kept_label[labels[f]] = 1;
  std::vector<int> kept;
  for (int l = 0; l < n; ++l)
    if (kept_label[l]) kept.push_back(l);

  // Each connected piece of lost faces, in order of its lowest face: a corridor to a kept chart
  // that sees it, else the kept direction that sees most of it takes what it sees, again for
  // what is left.
  std::vector<std::uint8_t> done(num, 0);
  std::vector<int> piece, stack, unseen_by_kept;
  const auto assign_from = [&](const std::vector<int>& faces, const std::vector<int>& candidates, std::vector<int>& rest) {
    std::vector<int> left = faces;
    for (int round = 0; round < n && !left.empty(); ++round) {
      const int label = best_seeing_label(context, left, candidates);
      if (label < 0) break;
      std::vector<int> still;
      for (const int f : left) {
        if (context.visibility[label].test(f))
          rescued[f] = label;
        else
          still.push_back(f);
      }
      left.swap(still);
    }
    rest.insert(rest.end(), left.begin(), left.end());
  };
  Corridors corridors(state, max_corridor, settings.interior_weight);
  for (int start = 0; start < num; ++start) {
    if (!lost[start] || done[start]) continue;
    piece.clear();
    stack.assign(1, start);
    done[start] = 1;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      piece.push_back(f);
      for (const int g : context.adjacency[f])
        if (g >= 0 && lost[g] && !done[g]) {
          done[g] = 1;
          stack.push_back(g);
        }
    }
    std::sort(piece.begin(), piece.end());
    if (max_corridor > 0.0) corridors.join(piece, kept);
    assign_from(piece, kept, unseen_by_kept);
  }
  // What no kept direction sees: new directions, as few as may be (greedy cover: the direction
  // that sees most of what is left, while that is at least min_area), each then taking what it
  // sees. With join_small_pieces, a direction counts and takes only the pieces it can keep: those
  // of at least min_area, or bordering a chart that carries it already. The faces a direction
  // sees in one lost piece often fall apart into islands, and a direction counted by all it sees
  // takes islands that are each below min_area and all go back (david's final geometry: six
  // islands of 0.04-0.48 mm2 for one direction).
  std::sort(unseen_by_kept.begin(), unseen_by_kept.end());
  std::vector<std::uint8_t> open(num, 0);
  for (const int f : unseen_by_kept) open[f] = 1;
  std::vector<int> component_of(num, -1);
  std::vector<int> best_taken, taken;
  while (!unseen_by_kept.empty()) {
    int best = -1;
    double best_area = 0.0;
    for (int label = 0; label < n; ++label) {
      const double area = keepable_pieces(context, unseen_by_kept, open, rescued, label,
                                          join_small_pieces ? min_area : 0.0, component_of, taken);
      if (area > best_area) best = label, best_area = area, best_taken.swap(taken);
    }
    if (best < 0 || best_area < min_area) break;
    for (const int f : best_taken) rescued[f] = best, open[f] = 0;
    std::vector<int> still;
    for (const int f : unseen_by_kept)
      if (open[f]) still.push_back(f);
    unseen_by_kept.swap(still);
  }

  // The pieces the rescue makes charts of their own (no face of theirs kept its merged label):
  // below min_area they go back.
  std::vector<int> mark(num, 0);
  int stamp = 0;
  for (int start = 0; start < num; ++start) {
    if (rescued[start] == labels[start] || mark[start]) continue;
    // the chart of `start` under the rescued labels
    ++stamp;
    piece.clear();
    stack.assign(1, start);
    mark[start] = stamp;
    bool own = true;
    double area = 0.0;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      piece.push_back(f);
      area += context.areas[f];
      own = own && rescued[f] != labels[f];
      for (const int g : context.adjacency[f])
        if (g >= 0 && mark[g] != stamp && rescued[g] == rescued[f]) {
          mark[g] = stamp;
          stack.push_back(g);
        }
    }
    if (own && area < min_area)
      for (const int f : piece) rescued[f] = labels[f];
  }

  // What is still lost: pieces each too small for a chart of its own. Several pieces one direction
  // sees may together hold min_area, or reach a chart of that direction, through corridors.
  if (join_small_pieces && max_corridor > 0.0) {
    std::vector<std::uint8_t> left(num, 0), complete(n, 0);
    std::vector<int> left_faces;
    for (;;) {
      left_faces.clear();
      for (int f = 0; f < num; ++f) {
        left[f] = lost_at_start[f] && is_side_label(rescued[f], n) && !context.visibility[rescued[f]].test(f);
        if (left[f]) left_faces.push_back(f);
      }
      if (left_faces.empty()) break;
      std::vector<std::uint8_t> carried(n, 0);
      for (int f = 0; f < num; ++f)
        if (is_side_label(rescued[f], n)) carried[rescued[f]] = 1;
      // Directions that see enough of it for a chart, or carry a chart already: most seen first.
      std::vector<std::pair<double, int>> candidates;  // (-seen area, label)
      for (int l = 0; l < n; ++l) {
        double seen = 0.0;
        for (const int f : left_faces)
          if (context.visibility[l].test(f)) seen += context.areas[f];
        if (seen >= min_area || (seen > 0.0 && carried[l])) candidates.emplace_back(-seen, l);
      }
      std::sort(candidates.begin(), candidates.end());
      bool joined = false;
      for (const auto& [minus_seen, l] : candidates) {
        if (settings.complete_visibility && !complete[l]) settings.complete_visibility(l), complete[l] = 1;
        if ((joined = corridors.join_pieces(left, l, min_area))) break;
      }
      if (!joined) break;
    }
  }
  labels.swap(rescued);
}

RescueResult rescue_summary(const Mesh& mesh, const FaceData& data, const std::vector<int>& before,
                            const std::vector<int>& after, double min_chart_area) {
  RescueResult result;
  const int n = data.side_count;
  std::vector<std::uint8_t> carried(n, 0);
  for (const int l : before)
    if (is_side_label(l, n)) carried[l] = 1;
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (after[f] != before[f]) {
      ++result.faces;
      result.area += data.areas[f];
      if (is_side_label(after[f], n) && !carried[after[f]]) result.new_labels.push_back(after[f]);
    }
  std::sort(result.new_labels.begin(), result.new_labels.end());
  result.new_labels.erase(std::unique(result.new_labels.begin(), result.new_labels.end()), result.new_labels.end());
  if (result.faces == 0) return result;
  const double threshold = min_chart_area * data.total_area;
  for (const Chart& chart : charts_of(mesh, data.adjacency, after, n))
    if (chart.kind == ChartKind::side && chart.area < threshold &&
        std::any_of(chart.faces.begin(), chart.faces.end(), [&](int f) { return after[f] != before[f]; }))
      result.charts.push_back(chart.id);
  return result;
}

std::vector<std::vector<int>> hidden_from_own_direction(const VisibilityScene& scene,
                                                        const std::vector<std::vector<int>>& faces_by_label,
                                                        const std::vector<Vec3>& directions,
                                                        const VisibilityOptions& options) {
  std::vector<std::vector<int>> hidden(faces_by_label.size());
  tbb::parallel_for(std::size_t{0}, faces_by_label.size(), [&](std::size_t l) {
    if (faces_by_label[l].empty()) return;
    std::vector<std::uint8_t> seen;
    scene.visible_among(directions[l], faces_by_label[l], options, seen);
    for (std::size_t i = 0; i < seen.size(); ++i)
      if (!seen[i]) hidden[l].push_back(faces_by_label[l][i]);
  });
  return hidden;
}

std::vector<FaceBitset> seen_among(const VisibilityScene& scene, const std::vector<int>& faces,
                                   const std::vector<Vec3>& directions, int side_count,
                                   const VisibilityOptions& options) {
  std::vector<FaceBitset> sets(static_cast<std::size_t>(side_count), FaceBitset(scene.num_faces()));
  tbb::parallel_for(0, side_count, [&](int k) {
    std::vector<std::uint8_t> seen;
    scene.visible_among(directions[k], faces, options, seen);
    for (std::size_t i = 0; i < faces.size(); ++i)
      if (seen[i]) sets[k].set(faces[i]);
  });
  return sets;
}

}  // namespace rotomill::cleanup_detail

namespace rotomill {

RescueResult rescue_hidden_faces(const Mesh& working, const std::vector<FaceBitset>& side_visibility,
                                 const std::vector<int>& segmented, std::vector<int>& labels, const ChartOptions& options,
                                 int side_count) {
  const int num = working.num_faces();
  if (static_cast<int>(labels.size()) != num || static_cast<int>(segmented.size()) != num)
    throw Error("rescue_hidden_faces: the labels do not match the mesh");
  if (static_cast<int>(side_visibility.size()) != side_count)
    throw Error("rescue_hidden_faces: the visibility sets do not match the side count");
  RescueResult result;
  if (!(options.min_rescue_area > 0.0)) return result;
  const cleanup_detail::FaceData data(working, side_visibility, side_count);
  const cleanup_detail::Context context = data.context();
  const std::vector<int> before = labels;
  cleanup_detail::RescueSettings settings;
  settings.min_area = options.min_rescue_area * data.total_area;
  settings.max_corridor = options.rescue_corridor * bounding_box(working).diagonal();
  cleanup_detail::rescue_lost_faces(context, cleanup_detail::lost_faces(context, segmented, labels), labels, settings);
  return cleanup_detail::rescue_summary(working, data, before, labels, options.min_chart_area);
}

RescueResult rescue_hidden_on_final(const Mesh& mesh, const VisibilityScene& scene, std::vector<int>& labels,
                                    const ChartOptions& options, int side_count, const VisibilityOptions& visibility) {
  const int num = mesh.num_faces();
  if (static_cast<int>(labels.size()) != num || scene.num_faces() != num)
    throw Error("rescue_hidden_on_final: the labels or the scene do not match the mesh");
  if (!(options.final_corridor_interior_weight >= 1.0) || !std::isfinite(options.final_corridor_interior_weight))
    throw InputError("final_corridor_interior_weight must be a number of at least 1");
  RescueResult result;
  if (!(options.min_rescue_area > 0.0)) return result;
  const std::vector<Vec3> directions = label_directions(side_count);
  // The faces their own side direction does not see: one ray per face, grouped by label.
  std::vector<std::vector<int>> by_label(side_count);
  for (int f = 0; f < num; ++f)
    if (is_side_label(labels[f], side_count)) by_label[labels[f]].push_back(f);
  const std::vector<std::vector<int>> hidden_of = cleanup_detail::hidden_from_own_direction(scene, by_label, directions, visibility);
  std::vector<int> hidden;
  for (const std::vector<int>& faces : hidden_of) hidden.insert(hidden.end(), faces.begin(), faces.end());
  if (hidden.empty()) return result;
  std::sort(hidden.begin(), hidden.end());
  // Every side direction, for those faces only: the rescue reads no other face's bits.
  std::vector<FaceBitset> sets = cleanup_detail::seen_among(scene, hidden, directions, side_count, visibility);
  std::vector<std::uint8_t> seen(num, 0);
  for (const FaceBitset& set : sets)
    for (const int f : hidden) seen[f] |= static_cast<std::uint8_t>(set.test(f));
  // The corridors run through the faces the standing charts' directions see: those directions'
  // sets in full.
  if (options.rescue_corridor > 0.0) {
    std::vector<int> standing;
    for (int l = 0; l < side_count; ++l)
      if (!by_label[l].empty()) standing.push_back(l);
    tbb::parallel_for(std::size_t{0}, standing.size(), [&](std::size_t k) {
      const int l = standing[k];
      const FaceBitset all = scene.visible_faces(directions[l], visibility);
      for (std::size_t w = 0; w < all.words().size(); ++w) sets[l].words()[w] |= all.words()[w];
    });
  }
  const cleanup_detail::FaceData data(mesh, sets, side_count);
  const cleanup_detail::Context context = data.context();
  std::vector<std::uint8_t> lost(num, 0);
  for (const int f : hidden) lost[f] = seen[f];  // outside the floor
  const std::vector<int> before = labels;
  cleanup_detail::RescueSettings settings;
  settings.min_area = options.min_rescue_area * data.total_area;
  settings.max_corridor = options.final_rescue_corridor * bounding_box(mesh).diagonal();
  settings.interior_weight = options.final_corridor_interior_weight;
  settings.join_small_pieces = true;
  // A direction no chart carries gets its full set only when the rescue looks for corridors of it.
  std::vector<std::uint8_t> full(side_count, 0);
  for (int l = 0; l < side_count; ++l) full[l] = !by_label[l].empty();
  settings.complete_visibility = [&](int l) {
    if (full[l]) return;
    full[l] = 1;
    const FaceBitset all = scene.visible_faces(directions[l], visibility);
    for (std::size_t w = 0; w < all.words().size(); ++w) sets[l].words()[w] |= all.words()[w];
  };
  cleanup_detail::rescue_lost_faces(context, std::move(lost), labels, settings);
  if (labels == before) return result;
  // Faces that joined a bordering chart may have cut a thin chart apart: its small pieces join the
  // neighbour that sees them best.
  merge_fragments(mesh, labels, side_count, options.min_rescue_area * data.total_area, &scene, visibility);
  return cleanup_detail::rescue_summary(mesh, data, before, labels, options.min_chart_area);
}

}  // namespace rotomill
