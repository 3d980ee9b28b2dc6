// Boundary smoothing (paper section 3.3.3): driver, option checks, topology repair loop and
// statistics. Method and guarantees: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/boundary_smoothing.h"

#include "boundary_detail.h"
#include "rotomill/errors.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <string>

namespace rotomill {
namespace {

using namespace boundary_detail;

void check_options(const BoundarySmoothingOptions& o) {
  auto fail = [](const std::string& what) { throw InputError("boundary smoothing: " + what); };
  if (o.iterations < 0 || o.iterations > 10000) fail("iterations must be in [0, 10000]");
  if (!(o.step > 0.0 && o.step <= 1.0)) fail("step must be in (0, 1]");
  if (!(o.snap_threshold >= 0.0 && o.snap_threshold < 0.5)) fail("snap_threshold must be in [0, 0.5)");
  if (!(o.min_angle_deg >= 0.0 && o.min_angle_deg < 60.0)) fail("min_angle_deg must be in [0, 60)");
  if (!(o.min_area_fraction >= 0.0 && o.min_area_fraction <= 0.25)) fail("min_area_fraction must be in [0, 0.25]");
  if (!(o.crease_angle_deg > 0.0 && o.crease_angle_deg <= 180.0)) fail("crease_angle_deg must be in (0, 180]");
  if (o.max_repair_rounds < 0) fail("max_repair_rounds must be >= 0");
}

double boundary_length(const Mesh& mesh, const EdgeTable& edges, const std::vector<int>& chart) {
  double length = 0.0;
  for (int e = 0; e < edges.num_edges(); ++e)
    if (chart[edges.sides[e][0]] != chart[edges.sides[e][1]])
      length += (mesh.vertices[edges.ends[e][1]] - mesh.vertices[edges.ends[e][0]]).norm();
  return length;
}

// The input returned unchanged (dense chart indices).
SmoothedCharts identity(const InputModel& in) {
  SmoothedCharts out;
  const Mesh& mesh = *in.mesh;
  out.mesh = mesh;
  out.face_chart = in.chart;
  out.parent_face.resize(mesh.faces.size());
  for (int f = 0; f < mesh.num_faces(); ++f) out.parent_face[f] = f;
  out.vertex_origin.resize(mesh.vertices.size());
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (in.vertex_faces.size(v) == 0) continue;
    const int f = in.vertex_faces.items[in.vertex_faces.begin(v)];
    const Face& t = mesh.faces[f];
    out.vertex_origin[v].face = f;
    out.vertex_origin[v].barycentric[t[0] == v ? 0 : (t[1] == v ? 1 : 2)] = 1.0;
  }
  return out;
}

// Marks vertices to freeze (pin to their input state) and grows the marks by rings.
class Freezer {
 public:
  explicit Freezer(const InputModel& in) : in_(in), mark_(in.mesh->vertices.size(), 0) {}
  void vertex(int v) {
    if (!mark_[v]) {
      mark_[v] = 1;
      list_.push_back(v);
    }
  }
  void face(int f) {
    for (int v : in_.mesh->faces[f]) vertex(v);
  }
  // Adds the one-ring of every marked vertex, `rings` times.
  void grow(int rings) {
    for (int r = 0; r < rings; ++r) {
      const std::vector<int> current = list_;
      for (int v : current)
        for (int k = in_.vertex_neighbors.begin(v); k < in_.vertex_neighbors.end(v); ++k) vertex(in_.vertex_neighbors.items[k]);
    }
  }
  [[nodiscard]] const std::vector<int>& list() const { return list_; }

 private:
  const InputModel& in_;
  std::vector<char> mark_;
  std::vector<int> list_;
};

// Localises Euler characteristic changes of the given charts: the input faces whose output
// differs from them are grouped into components that share no vertex; the change of a chart's
// V - E + F is the sum of the changes made by each component alone, computed from the cells of
// the component's closure. Freezes the components that change it; if none does (not expected),
// every changed face.
void freeze_euler_changes(const InputModel& in, const CutResult& cut, const EdgeTable& out_edges,
                          const std::vector<int>& charts, Freezer& freeze) {
  const Mesh& mesh = *in.mesh;
  const Mesh& out = cut.out.mesh;
  const int nf = mesh.num_faces(), nv_out = out.num_vertices();
  std::vector<int> first_child(nf + 1, 0);
  for (int g = 0; g < out.num_faces(); ++g) ++first_child[cut.out.parent_face[g] + 1];
  for (int f = 0; f < nf; ++f) first_child[f + 1] += first_child[f];
  std::vector<char> changed(nf, 0);
  for (int f = 0; f < nf; ++f)
    changed[f] = first_child[f + 1] - first_child[f] != 1 || cut.out.face_chart[first_child[f]] != in.chart[f];

  // Components of changed faces through shared vertices.
  std::vector<int> comp(nf, -1);
  std::vector<std::vector<int>> members;
  for (int seed = 0; seed < nf; ++seed) {
    if (!changed[seed] || comp[seed] >= 0) continue;
    const int id = static_cast<int>(members.size());
    members.emplace_back();
    comp[seed] = id;
    std::deque<int> queue{seed};
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      members[id].push_back(f);
      for (int v : mesh.faces[f])
        for (int k = in.vertex_faces.begin(v); k < in.vertex_faces.end(v); ++k) {
          const int g = in.vertex_faces.items[k];
          if (changed[g] && comp[g] < 0) {
            comp[g] = id;
            queue.push_back(g);
          }
        }
    }
  }

  bool any = false;
  std::vector<int> seen_v_in(mesh.num_vertices(), -1), seen_e_in(in.edges.num_edges(), -1);
  std::vector<int> seen_v_out(nv_out, -1), seen_e_out(out_edges.num_edges(), -1);
  for (std::size_t ci = 0; ci < charts.size(); ++ci) {
    const int c = charts[ci];
    // Cell membership in chart c (a cell belongs to c when some face of c contains it).
    std::vector<char> v_in(mesh.num_vertices(), 0), e_in(in.edges.num_edges(), 0);
    std::vector<char> v_out(nv_out, 0), e_out(out_edges.num_edges(), 0);
    for (int f = 0; f < nf; ++f)
      if (in.chart[f] == c)
        for (int i = 0; i < 3; ++i) v_in[mesh.faces[f][i]] = e_in[in.edges.face_edge[f][i]] = 1;
    for (int g = 0; g < out.num_faces(); ++g)
      if (cut.out.face_chart[g] == c)
        for (int i = 0; i < 3; ++i) v_out[out.faces[g][i]] = e_out[out_edges.face_edge[g][i]] = 1;
    for (int k = 0; k < static_cast<int>(members.size()); ++k) {
      const int stamp = k + static_cast<int>(members.size() * ci);
      long long delta = 0;
      for (int f : members[k]) {
        delta -= in.chart[f] == c ? 1 : 0;
        for (int i = 0; i < 3; ++i) {
          const int v = mesh.faces[f][i], e = in.edges.face_edge[f][i];
          if (seen_v_in[v] != stamp) {
            seen_v_in[v] = stamp;
            delta -= v_in[v];
          }
          if (seen_e_in[e] != stamp) {
            seen_e_in[e] = stamp;
            delta += e_in[e];
          }
        }
        for (int g = first_child[f]; g < first_child[f + 1]; ++g) {
          delta += cut.out.face_chart[g] == c ? 1 : 0;
          for (int i = 0; i < 3; ++i) {
            const int v = out.faces[g][i], e = out_edges.face_edge[g][i];
            if (seen_v_out[v] != stamp) {
              seen_v_out[v] = stamp;
              delta += v_out[v];
            }
            if (seen_e_out[e] != stamp) {
              seen_e_out[e] = stamp;
              delta -= e_out[e];
            }
          }
        }
      }
      if (delta != 0) {
        any = true;
        for (int f : members[k]) freeze.face(f);
      }
    }
  }
  if (!any)
    for (int f = 0; f < nf; ++f)
      if (changed[f]) freeze.face(f);
}

// Compares the output's chart topology with the input's; marks what to freeze when they differ.
// Returns true when the output is valid.
bool check_topology(const InputModel& in, const CutResult& cut, const EdgeTable& out_edges, int iterations,
                    Freezer& freeze) {
  const Mesh& out_mesh = cut.out.mesh;
  const ChartTopology topo = chart_topology(out_mesh, out_edges, cut.out.face_chart, in.num_charts);
  const ChartTopology& ref = in.topology;
  const int nv = in.mesh->num_vertices();
  bool valid = true;

  // Vertices: junctions keep their degree and charts; nothing else may become one.
  std::size_t j = 0;
  bool vertex_problem = false;
  // An output vertex with a problem: an input vertex is frozen itself, a new vertex (a crossing)
  // freezes both ends of the input edge it lies on.
  auto freeze_output_vertex = [&](int v) {
    vertex_problem = true;
    if (v < nv) {
      freeze.vertex(v);
    } else {
      const int e = cut.new_vertex_edge[v - nv];
      freeze.vertex(in.edges.ends[e][0]);
      freeze.vertex(in.edges.ends[e][1]);
    }
  };
  for (const auto& [v, charts] : topo.junctions) {
    while (j < ref.junctions.size() && ref.junctions[j].first < v) ++j;
    const bool same = v < nv && j < ref.junctions.size() && ref.junctions[j].first == v &&
                      ref.junctions[j].second == charts && ref.degree[v] == topo.degree[v];
    if (!same) freeze_output_vertex(v);
  }
  for (const auto& [v, charts] : ref.junctions)
    if (topo.degree[v] != ref.degree[v]) {
      vertex_problem = true;
      freeze.vertex(v);
    }
  for (int v = 0; v < out_mesh.num_vertices(); ++v) {
    const int d = topo.degree[v];
    if (d == 1 || (d >= 3 && !(v < nv && in.junction[v]))) freeze_output_vertex(v);
  }
  if (vertex_problem) valid = false;

  // Charts: present, same component count, same Euler characteristic.
  const int nf = in.mesh->num_faces();
  std::vector<int> euler_charts;
  for (int c = 0; c < in.num_charts; ++c) {
    if (topo.faces[c] == 0) {
      valid = false;
      for (int f = 0; f < nf; ++f)
        if (in.chart[f] == c) freeze.face(f);
      continue;
    }
    if (topo.components[c] > ref.components[c]) {
      valid = false;
      // Keep the ref.components[c] largest components; the others are islands. Freeze the input
      // faces under the islands and the faces of chart c lost next to them (a pinched neck),
      // up to a depth of the diffusion radius.
      std::vector<std::pair<double, int>> comps;
      for (int k = 0; k < static_cast<int>(topo.component_chart.size()); ++k)
        if (topo.component_chart[k] == c) comps.push_back({-topo.component_area[k], k});
      std::sort(comps.begin(), comps.end());
      std::vector<char> main_comp(topo.component_chart.size(), 0);
      for (int k = 0; k < ref.components[c]; ++k) main_comp[comps[k].second] = 1;
      std::vector<char> keeps_c(nf, 0), island(nf, 0);
      for (int g = 0; g < out_mesh.num_faces(); ++g) {
        if (cut.out.face_chart[g] != c) continue;
        if (main_comp[topo.face_component[g]]) keeps_c[cut.out.parent_face[g]] = 1;
        else island[cut.out.parent_face[g]] = 1;
      }
      std::vector<int> depth(nf, -1);
      std::deque<int> queue;
      for (int f = 0; f < nf; ++f)
        if (island[f]) {
          depth[f] = 0;
          queue.push_back(f);
        }
      while (!queue.empty()) {
        const int f = queue.front();
        queue.pop_front();
        freeze.face(f);
        if (depth[f] >= iterations + 2) continue;
        for (int e : in.edges.face_edge[f])
          for (int g : in.edges.sides[e])
            if (depth[g] < 0 && in.chart[g] == c && !keeps_c[g]) {
              depth[g] = depth[f] + 1;
              queue.push_back(g);
            }
      }
      continue;
    }
    if (topo.components[c] < ref.components[c] || topo.euler[c] != ref.euler[c]) {
      valid = false;
      if (!vertex_problem) euler_charts.push_back(c);  // vertex problems are fixed first
    }
  }
  if (!euler_charts.empty()) freeze_euler_changes(in, cut, out_edges, euler_charts, freeze);
  if (topo.euler != ref.euler) valid = false;
  return valid;
}

}  // namespace

SmoothedCharts smooth_chart_boundaries(const Mesh& mesh, const std::vector<int>& face_chart,
                                       const BoundarySmoothingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  check_options(options);
  if (face_chart.size() != mesh.faces.size())
    throw InputError("boundary smoothing: " + std::to_string(face_chart.size()) + " chart ids for " +
                     std::to_string(mesh.faces.size()) + " faces");
  for (int c : face_chart)
    if (c < 0) throw InputError("boundary smoothing: negative chart id " + std::to_string(c));

  const InputModel in = build_input_model(mesh, face_chart, options.crease_angle_deg);
  const int nv = mesh.num_vertices();
  BoundarySmoothingStats stats;
  stats.boundary_length_before = boundary_length(mesh, in.edges, in.chart);

  // Fixed vertices: junctions (>= 3 boundary edges) with their one-ring, and crease vertices.
  std::vector<char> base_pinned(nv, 0);
  for (int v = 0; v < nv; ++v) {
    if (in.junction[v]) {
      ++stats.junction_vertices;
      base_pinned[v] = 1;
      for (int k = in.vertex_neighbors.begin(v); k < in.vertex_neighbors.end(v); ++k)
        base_pinned[in.vertex_neighbors.items[k]] = 1;
    }
    if (in.crease[v]) {
      ++stats.crease_vertices;
      base_pinned[v] = 1;
    }
  }
  // Fixed charts: every vertex of their faces is pinned, so their faces stay whole and in place,
  // and no free vertex may take a fixed chart (it is pinned instead, keeping its faces' charts).
  std::vector<char> is_fixed_chart;
  for (int c : options.fixed_charts) {
    if (c < 0) throw InputError("boundary smoothing: negative fixed chart id " + std::to_string(c));
    if (c >= static_cast<int>(is_fixed_chart.size())) is_fixed_chart.resize(c + 1, 0);
    is_fixed_chart[c] = 1;
  }
  auto fixed_chart = [&](int c) { return c >= 0 && c < static_cast<int>(is_fixed_chart.size()) && is_fixed_chart[c]; };
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (fixed_chart(face_chart[f]))
      for (int v : mesh.faces[f]) base_pinned[v] = 1;

  SmoothedCharts result;
  bool done = false;
  if (in.num_charts > 1 && options.iterations > 0) {
    std::vector<char> frozen(nv, 0);
    for (int round = 0; round <= options.max_repair_rounds && !done; ++round) {
      std::vector<char> pinned = base_pinned;
      for (int v = 0; v < nv; ++v) pinned[v] = pinned[v] || frozen[v];
      const ScoreField scores = diffuse_scores(in, pinned, options.iterations, options.step);
      const std::vector<int> label = vertex_labels(scores, nv);
      for (int v = 0; v < nv; ++v)
        if (!pinned[v] && fixed_chart(label[v])) pinned[v] = 1;
      CutResult cut = cut_along_labels(in, pinned, label, scores, options);
      stats.repair_rounds = round;
      Freezer freeze(in);
      if (!cut.three_label_faces.empty()) {
        // Three charts meeting inside a face away from an input junction: keep the input there.
        for (int f : cut.three_label_faces) freeze.face(f);
      } else {
        EdgeTable out_edges;
        if (!build_edge_table(cut.out.mesh.faces, cut.out.mesh.num_vertices(), out_edges)) {
          break;  // cannot happen by construction; fall back to the input
        }
        if (check_topology(in, cut, out_edges, options.iterations, freeze)) {
          stats.crossings_snapped = cut.crossings_snapped;
          stats.faces_split = cut.faces_split;
          stats.boundary_length_after = boundary_length(cut.out.mesh, out_edges, cut.out.face_chart);
          result = std::move(cut.out);
          done = true;
          break;
        }
      }
      freeze.grow(1);
      int added = 0;
      for (int v : freeze.list())
        if (!frozen[v] && !base_pinned[v]) {
          frozen[v] = 1;
          ++added;
        }
      if (added == 0) break;  // nothing left to freeze near the problem: give up
    }
    stats.frozen_vertices = static_cast<int>(std::count(frozen.begin(), frozen.end(), 1));
    if (!done) stats.fell_back = true;
  }
  if (!done) {
    result = identity(in);
    stats.boundary_length_after = stats.boundary_length_before;
    stats.crossings_snapped = 0;
    stats.faces_split = 0;
  }

  // Statistics and the caller's chart ids.
  const int nf_out = result.mesh.num_faces();
  std::vector<int> pieces(mesh.faces.size(), 0);
  for (int g = 0; g < nf_out; ++g) ++pieces[result.parent_face[g]];
  stats.vertices_added = result.mesh.num_vertices() - nv;
  stats.chart_ids = in.chart_ids;
  stats.chart_area_before.assign(in.num_charts, 0.0);
  stats.chart_area_after.assign(in.num_charts, 0.0);
  for (int f = 0; f < mesh.num_faces(); ++f) stats.chart_area_before[in.chart[f]] += in.face_area[f];
  double min_angle = std::numeric_limits<double>::infinity();
  for (int g = 0; g < nf_out; ++g) {
    const Face& t = result.mesh.faces[g];
    const Vec3& a = result.mesh.vertices[t[0]];
    const Vec3& b = result.mesh.vertices[t[1]];
    const Vec3& c = result.mesh.vertices[t[2]];
    stats.chart_area_after[result.face_chart[g]] += 0.5 * (b - a).cross(c - a).norm();
    const int f = result.parent_face[g];
    if (pieces[f] > 1) min_angle = std::min(min_angle, min_angle_deg(a, b, c));
    else if (result.face_chart[g] != in.chart[f]) ++stats.faces_relabelled;
  }
  stats.min_angle_new_deg = std::isfinite(min_angle) ? min_angle : 0.0;
  for (int& c : result.face_chart) c = in.chart_ids[c];
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stats = std::move(stats);
  return result;
}

}  // namespace rotomill
