// SPDX-License-Identifier: GPL-3.0-or-later
// Side segmentation (paper 3.3.1): labels, costs (eqs. 4-5) and the alpha-expansion optimiser
// (Boykov, Veksler, Zabih 2001) with the graph construction of Kolmogorov and Zabih 2004.
#include "rotomill/segmentation.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <maxflow.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <stdexcept>
#include <numbers>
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
  if (options.max_cycles < 1)
    throw InputError("segmentation max_cycles must be >= 1, got " + std::to_string(options.max_cycles));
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

// Alpha expansion over the free faces. Only the faces that can take alpha (they see it, or they
// are unseen) and do not carry it yet are variables of the expansion for alpha; every other face
// is a constant whose pairwise terms with the variables become unary terms. After the first
// cycle only the connected components of variables that touch a face changed since the last
// expansion for alpha are solved: an untouched component poses the same subproblem as last time,
// whose optimum was "no change" (see docs/segmentation.md).
class Expansion {
 public:
  Expansion(const Costs& costs, std::vector<int>& labels)
      : costs_(costs), labels_(labels), node_of_(labels.size(), -1),
        graph_(static_cast<int>(labels.size()) / 2 + 16, static_cast<int>(labels.size()) + 16, maxflow_error) {}

  // Runs the expansion for alpha; returns the (negative) energy change applied, or 0.
  double expand(int alpha, int& last_log_position) {
    collect_variables(alpha, last_log_position);
    double delta = 0.0;
    if (!variables_.empty()) {
      ++solved_;
      delta = solve(alpha);
    }
    for (int f : variables_) node_of_[f] = -1;
    last_log_position = static_cast<int>(log_.size());
    return delta;
  }
  [[nodiscard]] int solved() const { return solved_; }
  long dbg_vars = 0;
  void set_energy_scale(double scale) { tolerance_ = 1e-9 * std::max(1.0, scale); }

 private:
  [[nodiscard]] bool candidate(int f, int alpha) const {
    return costs_.fixed[f] < 0 && labels_[f] != alpha && costs_.feasible(f, alpha);
  }

  void add_variable(int f) {
    node_of_[f] = static_cast<int>(variables_.size());
    variables_.push_back(f);
  }

  void collect_variables(int alpha, int last_log_position) {
    variables_.clear();
    const int num = static_cast<int>(labels_.size());
    if (last_log_position < 0) {
      for (int f = 0; f < num; ++f)
        if (candidate(f, alpha)) add_variable(f);
      return;
    }
    // Components of the candidate faces touching a change since the last expansion for alpha.
    for (std::size_t e = static_cast<std::size_t>(last_log_position); e < log_.size(); ++e) {
      const int g = log_[e];
      for (int s = -1; s < 3; ++s) {
        const int seed = s < 0 ? g : costs_.adjacency[g][s];
        if (seed < 0 || node_of_[seed] >= 0 || !candidate(seed, alpha)) continue;
        std::size_t head = variables_.size();
        add_variable(seed);
        while (head < variables_.size()) {
          const int p = variables_[head++];
          for (int q : costs_.adjacency[p])
            if (q >= 0 && node_of_[q] < 0 && candidate(q, alpha)) add_variable(q);
        }
      }
    }
  }

  // Builds and solves the binary move problem: x_p = 0 keeps labels_[p] (source side), x_p = 1
  // takes alpha (sink side). Applies the move when it lowers the energy.
  double solve(int alpha) {
    const int n = static_cast<int>(variables_.size());
    dbg_vars += n;
    graph_.reset();
    graph_.add_node(n);
    unary_.assign(n, 0.0);  // cost(x=1) - cost(x=0)
    for (int i = 0; i < n; ++i) {
      const int p = variables_[i];
      const int lp = labels_[p];
      unary_[i] += costs_.data(p, alpha) - costs_.data(p, lp);
      for (int s = 0; s < 3; ++s) {
        const int q = costs_.adjacency[p][s];
        if (q < 0) continue;
        const double w = costs_.weight[p][s];
        const int j = node_of_[q];
        if (j < 0) {
          // Constant neighbour: E(x_p) = w [lp != lq] for x_p = 0, w [alpha != lq] for x_p = 1.
          const int lq = labels_[q];
          unary_[i] += (alpha != lq ? w : 0.0) - (lp != lq ? w : 0.0);
        } else if (q > p) {
          // Both variables (Potts, neither is alpha now): E00 = w [lp != lq], E01 = E10 = w,
          // E11 = 0. Decomposition E = E00 + (E10 - E00) x_p + (E11 - E10) x_q
          //   + (E01 + E10 - E00 - E11) (1 - x_p) x_q, the last a p -> q arc (submodular: >= w).
          const double e00 = lp != labels_[q] ? w : 0.0;
          unary_[i] += w - e00;
          unary_[j] -= w;
          graph_.add_edge(i, j, 2.0 * w - e00, 0.0);
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      // Source arc is cut when x = 1, sink arc when x = 0: only the difference matters.
      const double d = unary_[i];
      graph_.add_tweights(i, d > 0.0 ? d : 0.0, d < 0.0 ? -d : 0.0);
    }
    auto dbg_m0 = std::chrono::steady_clock::now();
    graph_.maxflow();
    double dbg_mt = std::chrono::duration<double>(std::chrono::steady_clock::now()-dbg_m0).count();

    switching_.assign(n, 0);
    bool any = false;
    for (int i = 0; i < n; ++i)
      if (graph_.what_segment(i, Graph::SOURCE) == Graph::SINK) switching_[i] = 1, any = true;
    if (!any) return 0.0;

    // Exact energy change of the move, before applying it.
    double delta = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!switching_[i]) continue;
      const int p = variables_[i];
      const int lp = labels_[p];
      delta += costs_.data(p, alpha) - costs_.data(p, lp);
      for (int s = 0; s < 3; ++s) {
        const int q = costs_.adjacency[p][s];
        if (q < 0) continue;
        const int j = node_of_[q];
        const bool q_switches = j >= 0 && switching_[j];
        if (q_switches && q < p) continue;  // counted once, from the lower face
        const double w = costs_.weight[p][s];
        const int new_q = q_switches ? alpha : labels_[q];
        delta += (alpha != new_q ? w : 0.0) - (lp != labels_[q] ? w : 0.0);
      }
    }
    if (std::getenv("SEGDBG2")) { int c=0; for (int i=0;i<n;++i) c+=switching_[i]; std::fprintf(stderr, "  alpha %d: %d vars, %d switch, delta %.1f, maxflow %.2f ms\n", alpha, n, c, delta, dbg_mt*1e3); }
    if (!(delta < -tolerance_)) return 0.0;
    for (int i = 0; i < n; ++i)
      if (switching_[i]) {
        labels_[variables_[i]] = alpha;
        log_.push_back(variables_[i]);
      }
    return delta;
  }

  using Graph = maxflow::Graph_DDD;
  const Costs& costs_;
  std::vector<int>& labels_;
  std::vector<int> node_of_;     // face -> node of the current expansion, or -1
  std::vector<int> variables_;   // node -> face
  std::vector<double> unary_;
  std::vector<std::uint8_t> switching_;
  std::vector<int> log_;         // faces changed, in order of change
  Graph graph_;
  int solved_ = 0;
  double tolerance_ = 1e-9;
};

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
  std::vector<std::uint64_t> free_mask((static_cast<std::size_t>(num) + 63) / 64, 0);
  for (int f = 0; f < num; ++f)
    if (costs.fixed[f] < 0) free_mask[f >> 6] |= std::uint64_t{1} << (f & 63);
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
    Expansion expansion(costs, result.labels);
    expansion.set_energy_scale(result.initial_energy);
    std::vector<int> last_log(n, -1);
    double energy = result.initial_energy;
    if (progress) progress->start_bar(static_cast<long>(result.usable_labels.size()));
    for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
      auto dbg_t0 = std::chrono::steady_clock::now(); int dbg_s0 = expansion.solved(); long dbg_v0 = expansion.dbg_vars;
      bool improved = false;
      for (int alpha : result.usable_labels) {
        const double delta = expansion.expand(alpha, last_log[alpha]);
        if (delta < 0.0) energy += delta, improved = true;
        if (progress && cycle == 0) progress->advance();
      }
      ++result.cycles;
      energy = energy_of(costs, result.labels).total();  // exact, no drift of the summed deltas
      result.cycle_energy.push_back(energy);
      if (std::getenv("SEGDBG")) std::fprintf(stderr, "cycle %d: %.3f s, %d solves, %ld vars, E=%.1f\n", cycle, std::chrono::duration<double>(std::chrono::steady_clock::now()-dbg_t0).count(), expansion.solved()-dbg_s0, expansion.dbg_vars-dbg_v0, energy);
      if (!improved) break;
    }
    result.expansions = expansion.solved();
  }

  const SegmentationEnergy final_energy = energy_of(costs, result.labels);
  result.data_energy = final_energy.data;
  result.smoothness_energy = final_energy.smoothness;
  result.energy = final_energy.total();
  return result;
}

}  // namespace rotomill
