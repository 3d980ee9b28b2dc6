// SPDX-License-Identifier: GPL-3.0-or-later
// Side segmentation (paper 3.3.1): labels, costs (eqs. 4-5) and the alpha-expansion optimiser
// (Boykov, Veksler, Zabih 2001) with the graph construction of Kolmogorov and Zabih 2004.
#include "rotomill/segmentation.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <maxflow.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rotomill {
namespace {

void check_options(const SegmentationOptions& options) {
  if (options.side_directions < 2 || options.side_directions > 3600)
    throw InputError("--side-directions must be in [2, 3600], got " + std::to_string(options.side_directions));
  if (!(options.compactness >= 0.0) || !std::isfinite(options.compactness))
    throw InputError("--compactness must be finite and >= 0, got " + std::to_string(options.compactness));
  if (!(options.saliency_factor >= 0.0) || !std::isfinite(options.saliency_factor))
    throw InputError("--saliency-factor must be finite and >= 0, got " + std::to_string(options.saliency_factor));
  if (!(options.cycle_tolerance >= 0.0) || !std::isfinite(options.cycle_tolerance))
    throw InputError("segmentation cycle_tolerance must be finite and >= 0, got " + std::to_string(options.cycle_tolerance));
  if (options.max_cycles < 1)
    throw InputError("segmentation max_cycles must be >= 1, got " + std::to_string(options.max_cycles));
  if (!(options.revisit_radius >= 0.0) || !std::isfinite(options.revisit_radius))
    throw InputError("segmentation revisit_radius must be finite and >= 0, got " + std::to_string(options.revisit_radius));
}

// Per-face end label (-1 for a free face) after checking that the regions fit the mesh.
std::vector<int> fixed_labels(int num_faces, const EndRegions& ends, int side_count) {
  std::vector<int> fixed(num_faces, -1);
  auto put = [&](const std::vector<int>& faces, int label, const char* name) {
    for (int f : faces) {
      if (f < 0 || f >= num_faces)
        throw Error(std::string("segmentation: ") + name + " region face " + std::to_string(f) + " out of range");
      if (fixed[f] >= 0 && fixed[f] != label)
        throw Error("segmentation: face " + std::to_string(f) + " is in both end regions");
      fixed[f] = label;
    }
  };
  put(ends.top, top_label(side_count), "top");
  put(ends.bottom, bottom_label(side_count), "bottom");
  return fixed;
}

// Everything the energy needs: unary costs on the fly from the normals, pairwise weights per face
// edge slot (slot i = edge v_i -> v_{i+1}, neighbour adjacency[f][i]).
struct Costs {
  int side_count = 0;
  std::vector<double> sin_k, cos_k;                 // d_k = (0, sin_k, cos_k)
  std::vector<double> ny, nz;                       // normal components; n . d_k ignores n_x
  std::vector<std::array<int, 3>> adjacency;
  std::vector<std::array<double, 3>> weight;        // eq. 5 scaled by edge length / mean edge length
  std::vector<int> fixed;                           // end label or -1
  std::vector<std::uint8_t> unseen;                 // free face visible from no side direction
  std::vector<std::uint64_t> free_words, unseen_words;  // the same as bitsets: free faces, unseen faces
  const std::vector<FaceBitset>* visibility = nullptr;

  [[nodiscard]] double data(int f, int k) const { return 1.0 - (ny[f] * sin_k[k] + nz[f] * cos_k[k]); }
  // May free face f take side label k?
  [[nodiscard]] bool feasible(int f, int k) const { return unseen[f] || (*visibility)[k].test(f); }
};

Costs make_costs(const Mesh& mesh, const EndRegions& ends, const std::vector<double>& saliency,
                 const std::vector<FaceBitset>& visibility, const SegmentationOptions& options) {
  const int num = mesh.num_faces();
  const int n = options.side_directions;
  if (!saliency.empty() && static_cast<int>(saliency.size()) != num)
    throw Error("segmentation: face_saliency has " + std::to_string(saliency.size()) + " values, the mesh " +
                std::to_string(num) + " faces");
  // Values in [0,1] keep every pairwise weight >= 0, which the expansion graph needs.
  for (double v : saliency)
    if (!(v >= 0.0 && v <= 1.0)) throw Error("segmentation: face saliency " + std::to_string(v) + " outside [0,1]");
  if (static_cast<int>(visibility.size()) != n)
    throw Error("segmentation: " + std::to_string(visibility.size()) + " visibility sets for " + std::to_string(n) +
                " side directions");
  for (const FaceBitset& set : visibility)
    if (set.size() != num) throw Error("segmentation: visibility set size does not match the mesh");

  Costs costs;
  costs.side_count = n;
  costs.visibility = &visibility;
  for (const Vec3& d : label_directions(n)) {
    costs.sin_k.push_back(d.y());
    costs.cos_k.push_back(d.z());
  }
  const std::vector<Vec3> normals = face_normals(mesh);
  costs.ny.resize(num);
  costs.nz.resize(num);
  for (int f = 0; f < num; ++f) {
    costs.ny[f] = normals[f].y();
    costs.nz[f] = normals[f].z();
  }
  costs.adjacency = face_adjacency(mesh);
  double mean_edge = mean_edge_length(mesh);
  if (!(mean_edge > 0.0)) mean_edge = 1.0;
  costs.weight.assign(num, {0.0, 0.0, 0.0});
  for (int f = 0; f < num; ++f)
    for (int i = 0; i < 3; ++i) {
      const int g = costs.adjacency[f][i];
      if (g < 0) continue;
      const double sal = saliency.empty() ? 0.0 : saliency[f] + saliency[g];
      const double length = (mesh.vertices[mesh.faces[f][i]] - mesh.vertices[mesh.faces[f][(i + 1) % 3]]).norm();
      costs.weight[f][i] = (options.compactness + options.saliency_factor * sal * 0.5) * (length / mean_edge);
    }
  costs.fixed = fixed_labels(num, ends, n);
  costs.unseen.assign(num, 0);
  for (int f = 0; f < num; ++f) {
    if (costs.fixed[f] >= 0) continue;
    bool seen = false;
    for (int k = 0; k < n && !seen; ++k) seen = visibility[k].test(f);
    costs.unseen[f] = seen ? 0 : 1;
  }
  costs.free_words.assign((static_cast<std::size_t>(num) + 63) / 64, 0);
  costs.unseen_words.assign(costs.free_words.size(), 0);
  for (int f = 0; f < num; ++f) {
    if (costs.fixed[f] < 0) costs.free_words[f >> 6] |= std::uint64_t{1} << (f & 63);
    if (costs.unseen[f]) costs.unseen_words[f >> 6] |= std::uint64_t{1} << (f & 63);
  }
  return costs;
}

SegmentationEnergy energy_of(const Costs& costs, const std::vector<int>& labels) {
  SegmentationEnergy energy;
  const int num = static_cast<int>(labels.size());
  for (int f = 0; f < num; ++f) {
    const int l = labels[f];
    if (costs.fixed[f] >= 0) {
      if (l != costs.fixed[f]) energy.data += kInfeasibleCost;
    } else if (is_side_label(l, costs.side_count)) {
      energy.data += costs.feasible(f, l) ? costs.data(f, l) : kInfeasibleCost;
    } else {
      energy.data += kInfeasibleCost;
    }
    for (int i = 0; i < 3; ++i) {
      const int g = costs.adjacency[f][i];
      if (g > f && labels[g] != l) energy.smoothness += costs.weight[f][i];
    }
  }
  return energy;
}

[[noreturn]] void maxflow_error(const char* message) {
  throw std::runtime_error(std::string("segmentation: max-flow failed: ") + message);
}

// The alpha-expansion move solver: one max-flow graph (reset and refilled for every move) and
// scratch memory. It computes the optimal move for the current labelling without applying it.
// Only the faces that can take alpha (they see it, or they are unseen) and do not carry
// it yet are variables; every other face is a constant whose pairwise terms with the variables
// become unary terms. With `since` >= 0 only the connected components of variables that contain
// or touch a face changed since log position `since` (the last expansion for alpha) are solved:
// an untouched component poses the same subproblem as last time, whose optimum was "no change"
// (see docs/segmentation.md). With revisit_rings > 0 (SegmentationOptions::revisit_radius in
// face rings), of those only the faces within that many rings of a changed face: the rest of a
// touched component keeps its label (not exact, but the later cycles' moves are small and local;
// docs/segmentation.md measures it).
class MoveSolver {
 public:
  MoveSolver(const Costs& costs, int num_faces, int revisit_rings)
      : costs_(costs),
        node_of_(num_faces, -1),
        graph_(num_faces / 2 + 16, num_faces + 16, maxflow_error),
        revisit_rings_(revisit_rings) {}

  void compute(int alpha, const std::vector<int>& labels, const std::vector<int>& log, int since) {
    alpha_ = alpha;
    switched_.clear();
    delta_ = 0.0;
    collect_variables(labels, log, since);
    if (!variables_.empty()) {
      ++solved_;
      solve(labels);
    }
  }
  // Forgets the variables of the last compute().
  void clear() {
    for (int f : variables_) node_of_[f] = -1;
    variables_.clear();
  }
  [[nodiscard]] int alpha() const { return alpha_; }
  [[nodiscard]] double delta() const { return delta_; }                    // exact energy change of the move
  [[nodiscard]] const std::vector<int>& switched() const { return switched_; }  // faces that take alpha
  [[nodiscard]] int solved() const { return solved_; }
  [[nodiscard]] long variables_solved() const { return variables_solved_; }
  // Is face f a variable candidate of the expansion for alpha under `labels`?
  [[nodiscard]] bool candidate(int f, int alpha, const std::vector<int>& labels) const {
    return costs_.fixed[f] < 0 && labels[f] != alpha && costs_.feasible(f, alpha);
  }

 private:
  void add_variable(int f) {
    node_of_[f] = static_cast<int>(variables_.size());
    variables_.push_back(f);
  }

  void collect_variables(const std::vector<int>& labels, const std::vector<int>& log, int since) {
    variables_.clear();
    if (since < 0) {
      // Every candidate, in face order: words of (visible from alpha or unseen) and free.
      const auto& visible = (*costs_.visibility)[alpha_].words();
      for (std::size_t w = 0; w < visible.size(); ++w) {
        std::uint64_t bits = (visible[w] | costs_.unseen_words[w]) & costs_.free_words[w];
        while (bits) {
          const int f = static_cast<int>(w * 64) + std::countr_zero(bits);
          bits &= bits - 1;
          if (labels[f] != alpha_) add_variable(f);
        }
      }
      return;
    }
    if (revisit_rings_ > 0) {
      // Only the candidates within revisit_rings_ rings of a changed face (breadth-first from all
      // the changed faces and their neighbours at once).
      depth_.clear();
      for (std::size_t e = static_cast<std::size_t>(since); e < log.size(); ++e) {
        const int g = log[e];
        for (int s = -1; s < 3; ++s) {
          const int seed = s < 0 ? g : costs_.adjacency[g][s];
          if (seed < 0 || node_of_[seed] >= 0 || !candidate(seed, alpha_, labels)) continue;
          add_variable(seed);
          depth_.push_back(0);
        }
      }
      for (std::size_t head = 0; head < variables_.size(); ++head) {
        if (depth_[head] >= revisit_rings_) continue;
        for (int q : costs_.adjacency[variables_[head]])
          if (q >= 0 && node_of_[q] < 0 && candidate(q, alpha_, labels)) {
            add_variable(q);
            depth_.push_back(depth_[head] + 1);
          }
      }
      return;
    }
    for (std::size_t e = static_cast<std::size_t>(since); e < log.size(); ++e) {
      const int g = log[e];
      for (int s = -1; s < 3; ++s) {
        const int seed = s < 0 ? g : costs_.adjacency[g][s];
        if (seed < 0 || node_of_[seed] >= 0 || !candidate(seed, alpha_, labels)) continue;
        std::size_t head = variables_.size();
        add_variable(seed);
        while (head < variables_.size()) {
          const int p = variables_[head++];
          for (int q : costs_.adjacency[p])
            if (q >= 0 && node_of_[q] < 0 && candidate(q, alpha_, labels)) add_variable(q);
        }
      }
    }
  }

  // The binary move problem: x_p = 0 keeps labels[p] (source side), x_p = 1 takes alpha (sink
  // side).
  void solve(const std::vector<int>& labels) {
    const int alpha = alpha_;
    const int n = static_cast<int>(variables_.size());
    variables_solved_ += n;
    graph_.reset();
    graph_.add_node(n);
    unary_.assign(n, 0.0);  // cost(x=1) - cost(x=0)
    for (int i = 0; i < n; ++i) {
      const int p = variables_[i];
      const int lp = labels[p];
      unary_[i] += costs_.data(p, alpha) - costs_.data(p, lp);
      for (int s = 0; s < 3; ++s) {
        const int q = costs_.adjacency[p][s];
        if (q < 0) continue;
        const double w = costs_.weight[p][s];
        const int j = node_of_[q];
        if (j < 0) {
          // Constant neighbour: E(x_p) = w [lp != lq] for x_p = 0, w [alpha != lq] for x_p = 1.
          const int lq = labels[q];
          unary_[i] += (alpha != lq ? w : 0.0) - (lp != lq ? w : 0.0);
        } else if (q > p) {
          // Both variables (Potts, neither is alpha now): E00 = w [lp != lq], E01 = E10 = w,
          // E11 = 0. Decomposition E = E00 + (E10 - E00) x_p + (E11 - E10) x_q
          //   + (E01 + E10 - E00 - E11) (1 - x_p) x_q, the last a p -> q arc (submodular: >= w).
          const double e00 = lp != labels[q] ? w : 0.0;
          unary_[i] += w - e00;
          unary_[j] -= w;
          graph_.add_edge(i, j, 2.0 * w - e00, 0.0);
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      // The source arc is cut when x = 1, the sink arc when x = 0: only the difference matters.
      const double d = unary_[i];
      graph_.add_tweights(i, d > 0.0 ? d : 0.0, d < 0.0 ? -d : 0.0);
    }
    graph_.maxflow();

    switching_.assign(n, 0);
    for (int i = 0; i < n; ++i)
      if (graph_.what_segment(i, Graph::SOURCE) == Graph::SINK) {
        switching_[i] = 1;
        switched_.push_back(variables_[i]);
      }
    // Exact energy change of the move.
    double delta = 0.0;
    for (int p : switched_) {
      const int lp = labels[p];
      delta += costs_.data(p, alpha) - costs_.data(p, lp);
      for (int s = 0; s < 3; ++s) {
        const int q = costs_.adjacency[p][s];
        if (q < 0) continue;
        const int j = node_of_[q];
        const bool q_switches = j >= 0 && switching_[j];
        if (q_switches && q < p) continue;  // counted once, from the lower face
        const double w = costs_.weight[p][s];
        const int new_q = q_switches ? alpha : labels[q];
        delta += (alpha != new_q ? w : 0.0) - (lp != labels[q] ? w : 0.0);
      }
    }
    delta_ = delta;
  }

  using Graph = maxflow::Graph_DDD;
  const Costs& costs_;
  std::vector<int> node_of_;     // face -> node of the current move, or -1
  std::vector<int> variables_;   // node -> face
  std::vector<double> unary_;
  std::vector<std::uint8_t> switching_;
  std::vector<int> switched_;
  Graph graph_;
  int alpha_ = -1;
  double delta_ = 0.0;
  int solved_ = 0;
  long variables_solved_ = 0;
  int revisit_rings_;
  std::vector<int> depth_;  // per variable of a revisit: its rings from the nearest changed face
};

// The expansion loop: labels in a fixed order, each move applied when it lowers the energy by
// more than `tolerance`. Two consecutive labels of the order are solved at once, on two cores,
// from the same labelling. That is exactly the sequential result whenever the first move leaves
// the second one's subproblem as it was: no face the first move switched is, or borders, a face
// the second expansion may change (then its variables, their constant neighbours and their
// order are the same). Otherwise the second move is solved again after the first. The order
// (van der Corput) puts nearly opposite directions next to each other, whose candidates seldom
// meet, so the labels come out the same whatever the thread count.
class ExpansionLoop {
 public:
  ExpansionLoop(const Costs& costs, std::vector<int>& labels, double tolerance, bool paired, int revisit_rings)
      : paired_(paired), costs_(costs), labels_(labels), first_(costs, static_cast<int>(labels.size()), revisit_rings),
        second_(costs, static_cast<int>(labels.size()), revisit_rings), since_(costs.side_count, -1),
        tolerance_(tolerance) {}

  // One cycle over `order`. Returns true if some move was applied.
  bool cycle(const std::vector<int>& order, Progress* progress) {
    bool improved = false;
    for (std::size_t i = 0; i < order.size();) {
      const int alpha = order[i];
      if (i + 1 == order.size() || !paired_) {
        first_.compute(alpha, labels_, log_, since_[alpha]);
        improved = apply(first_) || improved;
        if (progress) progress->advance();
        i += 1;
        continue;
      }
      const int beta = order[i + 1];
      tbb::parallel_invoke([&] { first_.compute(alpha, labels_, log_, since_[alpha]); },
                           [&] { second_.compute(beta, labels_, log_, since_[beta]); });
      const bool first_applied = apply(first_);
      improved = first_applied || improved;
      if (first_applied && touches_candidates(first_.switched(), beta)) {
        second_.clear();
        second_.compute(beta, labels_, log_, since_[beta]);
        ++recomputed_;
      }
      improved = apply(second_) || improved;
      if (progress) progress->advance(2);
      i += 2;
    }
    return improved;
  }
  [[nodiscard]] int solved() const { return first_.solved() + second_.solved(); }
  [[nodiscard]] long variables_solved() const { return first_.variables_solved() + second_.variables_solved(); }
  [[nodiscard]] int recomputed() const { return recomputed_; }

 private:
  // Applies the solver's move if it lowers the energy; returns whether it did.
  bool apply(MoveSolver& solver) {
    const bool applied = solver.delta() < -tolerance_;
    if (applied)
      for (int f : solver.switched()) {
        labels_[f] = solver.alpha();
        log_.push_back(f);
      }
    // After an optimal alpha-move the labelling is optimal among its own alpha-moves, so the
    // move's own changes need not be revisited by the next expansion for alpha.
    since_[solver.alpha()] = static_cast<int>(log_.size());
    solver.clear();
    return applied;
  }
  // Is one of `faces`, or a neighbour of one, a candidate of the expansion for `label` now?
  [[nodiscard]] bool touches_candidates(const std::vector<int>& faces, int label) const {
    for (int g : faces)
      for (int s = -1; s < 3; ++s) {
        const int f = s < 0 ? g : costs_.adjacency[g][s];
        if (f >= 0 && first_.candidate(f, label, labels_)) return true;
      }
    return false;
  }

  bool paired_;
  const Costs& costs_;
  std::vector<int>& labels_;
  MoveSolver first_, second_;
  std::vector<int> log_;     // faces changed, in order of change
  std::vector<int> since_;   // per label: log position after its last expansion, -1 before the first
  double tolerance_;
  int recomputed_ = 0;
};

// Bit-reversal of the low `bits` bits of k: the van der Corput order 0, 1/2, 1/4, 3/4, ...
unsigned reversed_bits(unsigned k, int bits) {
  unsigned r = 0;
  for (int b = 0; b < bits; ++b) r |= ((k >> b) & 1U) << (bits - 1 - b);
  return r;
}

}  // namespace

std::vector<Vec3> label_directions(int side_count) {
  std::vector<Vec3> directions;
  directions.reserve(static_cast<std::size_t>(side_count) + 2);
  for (int k = 0; k < side_count; ++k) {
    const double theta = 2.0 * std::numbers::pi * k / side_count;
    directions.emplace_back(0.0, std::sin(theta), std::cos(theta));
  }
  directions.push_back(Vec3::UnitX());
  directions.push_back(-Vec3::UnitX());
  return directions;
}

double label_angle_deg(int label, int side_count) {
  if (!is_side_label(label, side_count)) return std::numeric_limits<double>::quiet_NaN();
  return 360.0 * label / side_count;
}

std::vector<FaceBitset> side_visibility(const VisibilityScene& scene, int side_count,
                                        const VisibilityOptions& options) {
  std::vector<Vec3> directions = label_directions(side_count);
  directions.resize(side_count);
  return scene.visible_faces(directions, options);
}

SegmentationEnergy segmentation_energy(const Mesh& working, const EndRegions& ends,
                                       const std::vector<double>& face_saliency,
                                       const std::vector<FaceBitset>& side_visibility,
                                       const std::vector<int>& labels, const SegmentationOptions& options) {
  check_options(options);
  if (static_cast<int>(labels.size()) != working.num_faces())
    throw Error("segmentation_energy: " + std::to_string(labels.size()) + " labels for " +
                std::to_string(working.num_faces()) + " faces");
  const Costs costs = make_costs(working, ends, face_saliency, side_visibility, options);
  return energy_of(costs, labels);
}

Segmentation segment(const Mesh& working, const VisibilityScene& scene, const EndRegions& ends,
                     const std::vector<double>& face_saliency, const SegmentationOptions& options,
                     Progress* progress) {
  check_options(options);
  const int num = working.num_faces();
  const int n = options.side_directions;
  if (scene.num_faces() != num)
    throw Error("segmentation: the visibility scene has " + std::to_string(scene.num_faces()) + " faces, the mesh " +
                std::to_string(num));

  Segmentation result;
  result.directions = label_directions(n);
  result.side_visibility = side_visibility(scene, n, options.visibility);
  const Costs costs = make_costs(working, ends, face_saliency, result.side_visibility, options);

  const std::vector<double> areas = face_areas(working);
  for (int f = 0; f < num; ++f) {
    result.total_area += areas[f];
    if (costs.unseen[f]) {
      result.unseen_faces.push_back(f);
      result.unseen_area += areas[f];
    }
  }

  // Labels that some free face can see. If no free face sees any label (all unseen), every side
  // label is offered and the unseen faces just take the best-aligned one.
  const std::vector<std::uint64_t>& free_mask = costs.free_words;
  bool any_free = false;
  for (std::uint64_t w : free_mask) any_free = any_free || w != 0;
  for (int k = 0; k < n; ++k) {
    const auto& words = result.side_visibility[k].words();
    bool used = false;
    for (std::size_t i = 0; i < words.size() && !used; ++i) used = (words[i] & free_mask[i]) != 0;
    if (used) result.usable_labels.push_back(k);
  }
  if (result.usable_labels.empty() && any_free)
    for (int k = 0; k < n; ++k) result.usable_labels.push_back(k);

  // Start: end faces on their label, every free face on its best feasible usable label (lowest
  // label on ties).
  result.labels.assign(num, -1);
  for (int f = 0; f < num; ++f) {
    if (costs.fixed[f] >= 0) {
      result.labels[f] = costs.fixed[f];
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    for (int k : result.usable_labels)
      if (costs.feasible(f, k)) {
        const double cost = costs.data(f, k);
        if (cost < best) best = cost, result.labels[f] = k;
      }
  }
  result.initial_energy = energy_of(costs, result.labels).total();

  if (any_free) {
    // Visiting order: bit-reversed label index (van der Corput), so that consecutive expansions
    // are spread around the axis: 0, N/2, N/4, 3N/4, ... for N a power of two.
    int bits = 0;
    while ((1 << bits) < n) ++bits;
    std::vector<int> order = result.usable_labels;
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return reversed_bits(a, bits) < reversed_bits(b, bits); });
    // A move is applied when it lowers the energy by more than 1e-9 of the start energy: far above
    // the rounding of the summed costs, far below any change that matters.
    // The revisits' reach, a length, in face rings: one ring per mean edge length.
    int revisit_rings = 0;
    if (options.revisit_radius > 0.0) {
      const double mean_edge = mean_edge_length(working);
      const double reach = options.revisit_radius * bounding_box(working).diagonal();
      revisit_rings = mean_edge > 0.0 ? static_cast<int>(std::min(1e6, std::max(1.0, std::ceil(reach / mean_edge)))) : 0;
    }
    ExpansionLoop loop(costs, result.labels, 1e-9 * std::max(1.0, result.initial_energy), options.paired_moves,
                       revisit_rings);
    if (progress) progress->start_bar(static_cast<long>(result.usable_labels.size()));
    for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
      const bool improved = loop.cycle(order, cycle == 0 ? progress : nullptr);
      ++result.cycles;
      const double before = result.cycle_energy.empty() ? result.initial_energy : result.cycle_energy.back();
      result.cycle_energy.push_back(energy_of(costs, result.labels).total());
      if (!improved) break;
      // After a cycle that gained less than the tolerance, the next one applied no move on any of
      // the shared models (kitten 9.7e-4, then 0; david 8.5e-4, then 0; fandisk 1.6e-3, then 0),
      // and it costs about a quarter of the optimiser's time.
      if (before - result.cycle_energy.back() < options.cycle_tolerance * result.cycle_energy.back()) break;
    }
    result.expansions = loop.solved();
    result.resolved_expansions = loop.recomputed();
  }

  const SegmentationEnergy final_energy = energy_of(costs, result.labels);
  result.data_energy = final_energy.data;
  result.smoothness_energy = final_energy.smoothness;
  result.energy = final_energy.total();
  return result;
}

}  // namespace rotomill
