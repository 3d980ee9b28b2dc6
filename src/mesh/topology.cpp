// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/mesh.h"
#include "mesh/union_find.h"

#include <algorithm>
#include <numeric>
#include <queue>

namespace rotomill {
namespace {

// One directed half-edge (from, to) of face `face`, slot `slot` (edge slot i = v_i -> v_{i+1}).
struct HalfEdge {
  int lo, hi;  // undirected key, lo < hi
  int face;
  int slot;
  bool forward;  // true when the face traverses lo -> hi
};

// All half-edges sorted by undirected key (lo, hi), then face, so that the faces of one edge are
// contiguous. A counting sort by lo (in face order), then each vertex's few half-edges by hi:
// linear in the faces, where one comparison sort of all of them cost most of a connected-
// components pass on a 100K-face solid.
std::vector<HalfEdge> sorted_half_edges(const Mesh& mesh) {
  int vertex_count = 0;
  for (const Face& t : mesh.faces) vertex_count = std::max({vertex_count, t[0] + 1, t[1] + 1, t[2] + 1});
  std::vector<int> start(static_cast<std::size_t>(vertex_count) + 1, 0);
  for (const Face& t : mesh.faces)
    for (int i = 0; i < 3; ++i) ++start[std::min(t[i], t[(i + 1) % 3]) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<HalfEdge> edges(mesh.faces.size() * 3);
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    for (int i = 0; i < 3; ++i) {
      const int a = t[i], b = t[(i + 1) % 3];
      edges[fill[std::min(a, b)]++] = {std::min(a, b), std::max(a, b), f, i, a < b};
    }
  }
  // Within a vertex's run the faces come in ascending order: an insertion sort by hi (stable; the
  // runs are a few half-edges long) keeps them so.
  for (int v = 0; v < vertex_count; ++v)
    for (int k = start[v] + 1; k < start[v + 1]; ++k) {
      const HalfEdge e = edges[k];
      int j = k;
      for (; j > start[v] && edges[j - 1].hi > e.hi; --j) edges[j] = edges[j - 1];
      edges[j] = e;
    }
  return edges;
}

// Calls visit(first, last) for each run of half-edges sharing one undirected edge.
template <class Visit>
void for_each_edge(const std::vector<HalfEdge>& edges, Visit visit) {
  std::size_t begin = 0;
  while (begin < edges.size()) {
    std::size_t end = begin + 1;
    while (end < edges.size() && edges[end].lo == edges[begin].lo && edges[end].hi == edges[begin].hi) ++end;
    visit(begin, end);
    begin = end;
  }
}

}  // namespace

std::vector<std::array<int, 3>> face_adjacency(const Mesh& mesh) {
  std::vector<std::array<int, 3>> adjacency(mesh.faces.size(), {-1, -1, -1});
  const std::vector<HalfEdge> edges = sorted_half_edges(mesh);
  for_each_edge(edges, [&](std::size_t begin, std::size_t end) {
    if (end - begin != 2) return;  // boundary or non-manifold edge: no neighbour
    const HalfEdge& a = edges[begin];
    const HalfEdge& b = edges[begin + 1];
    if (a.face == b.face) return;
    adjacency[a.face][a.slot] = b.face;
    adjacency[b.face][b.slot] = a.face;
  });
  return adjacency;
}

std::vector<std::vector<int>> vertex_neighbors(const Mesh& mesh) {
  std::vector<std::vector<int>> rings(mesh.vertices.size());
  for (const Face& t : mesh.faces)
    for (int i = 0; i < 3; ++i) {
      rings[t[i]].push_back(t[(i + 1) % 3]);
      rings[t[i]].push_back(t[(i + 2) % 3]);
    }
  for (auto& ring : rings) {
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  }
  return rings;
}

Components connected_components(const Mesh& mesh) {
  // Union-find over faces sharing any edge (non-manifold edges still connect).
  UnionFind sets(mesh.faces.size());
  const std::vector<HalfEdge> edges = sorted_half_edges(mesh);
  for_each_edge(edges, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin + 1; k < end; ++k) sets.unite(edges[begin].face, edges[k].face);
  });
  Components result;
  result.face_component.assign(mesh.faces.size(), -1);
  std::vector<int> root_id(mesh.faces.size(), -1);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int r = sets.find(f);
    if (root_id[r] < 0) root_id[r] = result.count++;
    result.face_component[f] = root_id[r];
  }
  return result;
}

MeshReport inspect_mesh(const Mesh& mesh) {
  MeshReport report;
  report.num_vertices = mesh.num_vertices();
  report.num_faces = mesh.num_faces();
  for (const Vec3& p : mesh.vertices)
    if (!p.allFinite()) ++report.non_finite_vertices;
  const std::vector<double> areas = face_areas(mesh);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(areas[f] > 0.0)) ++report.degenerate_faces;
  }
  const std::vector<HalfEdge> edges = sorted_half_edges(mesh);
  for_each_edge(edges, [&](std::size_t begin, std::size_t end) {
    const std::size_t uses = end - begin;
    if (uses == 1) ++report.boundary_edges;
    else if (uses > 2) ++report.non_manifold_edges;
    else if (edges[begin].forward == edges[begin + 1].forward) ++report.inconsistent_edges;
  });
  report.components = connected_components(mesh).count;
  report.signed_volume = report.non_finite_vertices == 0 ? signed_volume(mesh) : 0.0;
  return report;
}

bool orient_consistently(Mesh& mesh) {
  // BFS over manifold edges; a neighbour must traverse the shared edge in the opposite direction.
  const std::vector<HalfEdge> edges = sorted_half_edges(mesh);
  std::vector<std::vector<std::pair<int, bool>>> links(mesh.faces.size());  // (neighbour, same direction)
  for_each_edge(edges, [&](std::size_t begin, std::size_t end) {
    if (end - begin != 2) return;
    const HalfEdge& a = edges[begin];
    const HalfEdge& b = edges[begin + 1];
    const bool same = a.forward == b.forward;
    links[a.face].push_back({b.face, same});
    links[b.face].push_back({a.face, same});
  });
  std::vector<int> flip(mesh.faces.size(), -1);
  bool orientable = true;
  for (int seed = 0; seed < mesh.num_faces(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    std::queue<int> queue;
    queue.push(seed);
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop();
      for (auto [g, same] : links[f]) {
        const int want = flip[f] ^ (same ? 1 : 0);
        if (flip[g] < 0) {
          flip[g] = want;
          queue.push(g);
        } else if (flip[g] != want) {
          orientable = false;
        }
      }
    }
  }
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (flip[f] == 1) std::swap(mesh.faces[f][1], mesh.faces[f][2]);
  return orientable;
}

}  // namespace rotomill
