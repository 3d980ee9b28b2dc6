// Boundary smoothing: edge table, input model and chart topology (the invariants checked after
// every cut). Method: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "boundary_detail.h"
#include "mesh/union_find.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace rotomill::boundary_detail {

double min_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  const double area2 = ab.cross(-ca).norm();
  if (!(area2 > 0.0)) return 0.0;
  // angle at a vertex = atan2(|u x v|, u . v); |u x v| is twice the area for every corner.
  const double at_a = std::atan2(area2, ab.dot(-ca));
  const double at_b = std::atan2(area2, bc.dot(-ab));
  const double at_c = std::atan2(area2, ca.dot(-bc));
  return std::min({at_a, at_b, at_c}) * 180.0 / std::numbers::pi;
}

bool build_edge_table(const std::vector<Face>& faces, int num_vertices, EdgeTable& table) {
  struct Half {
    int hi, face, slot;
  };
  // Bucket the half-edges by their lower vertex (counting sort), then sort each small bucket.
  std::vector<int> start(static_cast<std::size_t>(num_vertices) + 1, 0);
  for (const Face& t : faces)
    for (int i = 0; i < 3; ++i) {
      const int a = t[i], b = t[(i + 1) % 3];
      if (a < 0 || b < 0 || a >= num_vertices || b >= num_vertices || a == b) return false;
      ++start[std::min(a, b) + 1];
    }
  for (int v = 0; v < num_vertices; ++v) start[v + 1] += start[v];
  std::vector<Half> halves(faces.size() * 3);
  std::vector<int> lo_of(faces.size() * 3);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int f = 0; f < static_cast<int>(faces.size()); ++f)
      for (int i = 0; i < 3; ++i) {
        const int a = faces[f][i], b = faces[f][(i + 1) % 3];
        const int k = fill[std::min(a, b)]++;
        halves[k] = {std::max(a, b), f, i};
        lo_of[k] = std::min(a, b);
      }
  }
  for (int v = 0; v < num_vertices; ++v)
    std::sort(halves.begin() + start[v], halves.begin() + start[v + 1], [](const Half& x, const Half& y) {
      return x.hi != y.hi ? x.hi < y.hi : x.face < y.face;
    });
  table.ends.clear();
  table.sides.clear();
  table.face_edge.assign(faces.size(), {-1, -1, -1});
  table.ends.reserve(halves.size() / 2);
  table.sides.reserve(halves.size() / 2);
  for (std::size_t k = 0; k < halves.size(); k += 2) {
    if (k + 1 >= halves.size()) return false;
    const Half& x = halves[k];
    const Half& y = halves[k + 1];
    const int lo = lo_of[k];
    if (lo_of[k + 1] != lo || x.hi != y.hi) return false;                                    // boundary edge
    if (k + 2 < halves.size() && lo_of[k + 2] == lo && halves[k + 2].hi == x.hi) return false;  // non-manifold
    const bool x_forward = faces[x.face][x.slot] == lo;
    const bool y_forward = faces[y.face][y.slot] == lo;
    if (x_forward == y_forward) return false;  // inconsistent orientation
    const int e = static_cast<int>(table.ends.size());
    table.ends.push_back({lo, x.hi});
    table.sides.push_back(x_forward ? std::array<int, 2>{x.face, y.face} : std::array<int, 2>{y.face, x.face});
    table.face_edge[x.face][x.slot] = e;
    table.face_edge[y.face][y.slot] = e;
  }
  return true;
}

ChartTopology chart_topology(const Mesh& mesh, const EdgeTable& edges, const std::vector<int>& chart, int num_charts) {
  const int nf = mesh.num_faces(), nv = mesh.num_vertices();
  ChartTopology topo;
  topo.faces.assign(num_charts, 0);
  topo.components.assign(num_charts, 0);
  topo.euler.assign(num_charts, 0);
  topo.degree.assign(nv, 0);
  for (int f = 0; f < nf; ++f) ++topo.faces[chart[f]];

  // Components: union-find over edges whose two faces share a chart.
  UnionFind sets(static_cast<std::size_t>(nf));
  std::vector<long long> boundary_edges(num_charts, 0);
  for (int e = 0; e < edges.num_edges(); ++e) {
    const int f = edges.sides[e][0], g = edges.sides[e][1];
    if (chart[f] == chart[g]) {
      sets.unite(f, g);
    } else {
      ++topo.degree[edges.ends[e][0]];
      ++topo.degree[edges.ends[e][1]];
      ++boundary_edges[chart[f]];
      ++boundary_edges[chart[g]];
    }
  }
  topo.face_component.assign(nf, -1);
  std::vector<int> root_id(nf, -1);
  for (int f = 0; f < nf; ++f) {
    const int r = sets.find(f);
    if (root_id[r] < 0) {
      root_id[r] = static_cast<int>(topo.component_chart.size());
      topo.component_chart.push_back(chart[f]);
      topo.component_area.push_back(0.0);
      ++topo.components[chart[f]];
    }
    topo.face_component[f] = root_id[r];
    const Face& t = mesh.faces[f];
    topo.component_area[root_id[r]] +=
        0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
  }

  // Vertices per chart: an interior vertex (degree 0) has one chart; boundary vertices collect
  // the distinct charts of their corners.
  std::vector<long long> vertices(num_charts, 0);
  std::vector<char> counted(nv, 0);
  std::vector<std::pair<int, int>> corners;  // (vertex, chart) at boundary vertices
  for (int f = 0; f < nf; ++f)
    for (int v : mesh.faces[f]) {
      if (topo.degree[v] > 0) {
        corners.push_back({v, chart[f]});
      } else if (!counted[v]) {
        counted[v] = 1;
        ++vertices[chart[f]];
      }
    }
  std::sort(corners.begin(), corners.end());
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  for (std::size_t k = 0; k < corners.size();) {
    std::size_t end = k;
    while (end < corners.size() && corners[end].first == corners[k].first) ++vertices[corners[end++].second];
    const int v = corners[k].first;
    if (topo.degree[v] >= 3) {
      std::vector<int> charts;
      for (std::size_t j = k; j < end; ++j) charts.push_back(corners[j].second);
      topo.junctions.push_back({v, std::move(charts)});
    }
    k = end;
  }
  for (int c = 0; c < num_charts; ++c) {
    const long long e = (3LL * topo.faces[c] + boundary_edges[c]) / 2;
    topo.euler[c] = vertices[c] - e + topo.faces[c];
  }
  return topo;
}

namespace {

Csr make_vertex_faces(const Mesh& mesh) {
  Csr csr;
  csr.offset.assign(mesh.vertices.size() + 1, 0);
  for (const Face& t : mesh.faces)
    for (int v : t) ++csr.offset[v + 1];
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) csr.offset[v + 1] += csr.offset[v];
  csr.items.resize(csr.offset.back());
  std::vector<int> fill(csr.offset.begin(), csr.offset.end() - 1);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int v : mesh.faces[f]) csr.items[fill[v]++] = f;  // ascending f within each row
  return csr;
}

Csr make_vertex_neighbors(const EdgeTable& edges, int nv) {
  Csr csr;
  csr.offset.assign(nv + 1, 0);
  for (const auto& e : edges.ends) {
    ++csr.offset[e[0] + 1];
    ++csr.offset[e[1] + 1];
  }
  for (int v = 0; v < nv; ++v) csr.offset[v + 1] += csr.offset[v];
  csr.items.resize(csr.offset.back());
  std::vector<int> fill(csr.offset.begin(), csr.offset.end() - 1);
  for (const auto& e : edges.ends) {
    csr.items[fill[e[0]]++] = e[1];
    csr.items[fill[e[1]]++] = e[0];
  }
  for (int v = 0; v < nv; ++v) std::sort(csr.items.begin() + csr.offset[v], csr.items.begin() + csr.offset[v + 1]);
  return csr;
}

}  // namespace

InputModel build_input_model(const Mesh& mesh, const std::vector<int>& face_chart, double crease_angle_deg) {
  InputModel in;
  in.mesh = &mesh;
  const int nf = mesh.num_faces(), nv = mesh.num_vertices();
  if (!build_edge_table(mesh.faces, nv, in.edges))
    throw InputError("boundary smoothing: the mesh is not closed, edge-manifold and consistently oriented");

  in.chart_ids = face_chart;
  std::sort(in.chart_ids.begin(), in.chart_ids.end());
  in.chart_ids.erase(std::unique(in.chart_ids.begin(), in.chart_ids.end()), in.chart_ids.end());
  in.num_charts = static_cast<int>(in.chart_ids.size());
  in.chart.resize(nf);
  for (int f = 0; f < nf; ++f)
    in.chart[f] = static_cast<int>(std::lower_bound(in.chart_ids.begin(), in.chart_ids.end(), face_chart[f]) -
                                   in.chart_ids.begin());

  in.vertex_faces = make_vertex_faces(mesh);
  in.vertex_neighbors = make_vertex_neighbors(in.edges, nv);

  in.corner_angle.resize(nf);
  in.face_area.resize(nf);
  in.face_min_angle.resize(nf);
  const std::vector<Vec3> normals = face_normals(mesh);
  for (int f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    for (int i = 0; i < 3; ++i) {
      const Vec3 u = mesh.vertices[t[(i + 1) % 3]] - mesh.vertices[t[i]];
      const Vec3 w = mesh.vertices[t[(i + 2) % 3]] - mesh.vertices[t[i]];
      const double c = u.cross(w).norm();
      in.corner_angle[f][i] = (c > 0.0 || u.dot(w) != 0.0) ? std::atan2(c, u.dot(w)) : 0.0;
    }
    const Vec3& a = mesh.vertices[t[0]];
    in.face_area[f] = 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    in.face_min_angle[f] = min_angle_deg(a, mesh.vertices[t[1]], mesh.vertices[t[2]]);
  }

  const int ne = in.edges.num_edges();
  in.boundary_edge.assign(ne, 0);
  in.junction.assign(nv, 0);
  in.crease.assign(nv, 0);
  const double cos_crease = std::cos(crease_angle_deg * std::numbers::pi / 180.0);
  std::vector<int> degree(nv, 0);
  for (int e = 0; e < ne; ++e) {
    const int f = in.edges.sides[e][0], g = in.edges.sides[e][1];
    if (in.chart[f] == in.chart[g]) continue;
    in.boundary_edge[e] = 1;
    ++degree[in.edges.ends[e][0]];
    ++degree[in.edges.ends[e][1]];
    const bool degenerate = normals[f].squaredNorm() == 0.0 || normals[g].squaredNorm() == 0.0;
    if (crease_angle_deg < 180.0 && !degenerate && normals[f].dot(normals[g]) < cos_crease) {
      in.crease[in.edges.ends[e][0]] = 1;
      in.crease[in.edges.ends[e][1]] = 1;
    }
  }
  for (int v = 0; v < nv; ++v) in.junction[v] = degree[v] >= 3 ? 1 : 0;
  in.topology = chart_topology(mesh, in.edges, in.chart, in.num_charts);
  return in;
}

}  // namespace rotomill::boundary_detail
