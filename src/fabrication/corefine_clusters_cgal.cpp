// SPDX-License-Identifier: GPL-3.0-or-later
// Corefinement cluster by cluster, with a cache (near_surface.h).
//
// In the stock chain, result_i = part ∪ E_i, and E_i differs from E_(i-1) only where step i
// removed material: over the charts milled before, E_i keeps E_(i-1)'s faces, which cross the
// part's surface just as they did (a removal height follows the surface within its bands). The
// union with the part redid those crossings at every step, so that a plan's unions cost grew with
// the square of its steps. The faces that meet fall apart into clusters (faces joined by the pairs
// that meet); a cluster is a corefinement problem of its own (nothing of it meets anything outside
// it), and one whose faces are the same as in an earlier union gives the same corefined faces.
// Only the clusters that a step changed are corefined again: the late unions of kitten at the
// paper's sizes take 90-95% of their clusters' faces from the cache.
//
// The corefined faces are a function of the cluster's input: the faces in the operand's order,
// which the chain's canonical vertex order keeps from one Boolean to the next (faces sorted by
// their vertices' coordinates), so a cluster taken from the cache is the one that would have been
// computed, whatever the threads did first.
#include "fabrication/near_surface.h"
#include "mesh/cgal_solid_side.h"
#include "mesh/union_find.h"

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstring>
#include <memory>
#include <mutex>
#include <unordered_map>

namespace rotomill::fabrication_internal {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using cgal::SurfaceMesh;
using Point = cgal::Kernel::Point_3;
using VertexIndex = SurfaceMesh::Vertex_index;
using FaceIndex = SurfaceMesh::Face_index;
using HalfedgeIndex = SurfaceMesh::Halfedge_index;

// One operand's side of a corefined cluster.
struct Piece {
  std::vector<Point> points;               // its vertices
  std::vector<char> original;              // the vertex is one of the operand's (else an intersection point)
  std::vector<std::array<int, 3>> faces;   // into points
  std::vector<std::uint8_t> constrained;   // per face: bit k when its edge from corner k to k + 1 is an intersection edge
};

struct ClusterResult {
  Piece a, b;
};

// What makes a cluster the same: a's faces by their coordinates (a changes from one Boolean to
// the next, its faces keep their places), b's by index (b is the same mesh).
struct ClusterKey {
  std::vector<double> a;  // nine per face, corner by corner
  std::vector<int> b;
  bool operator==(const ClusterKey&) const = default;
};

std::uint64_t mix(std::uint64_t h, std::uint64_t x) { return (h ^ x) * 1099511628211ull; }

std::uint64_t hash_of(const ClusterKey& key) {
  std::uint64_t h = 1469598103934665603ull;
  for (double x : key.a) {
    std::uint64_t bits;
    x += 0.0;  // -0 and +0 alike
    std::memcpy(&bits, &x, sizeof bits);
    h = mix(h, bits);
  }
  for (int f : key.b) h = mix(h, static_cast<std::uint64_t>(f) + 0x9e3779b97f4a7c15ull);
  return h;
}

struct Cluster {
  std::vector<int> faces_a, faces_b;  // ascending
  ClusterKey key;
  std::uint64_t hash = 0;
  std::shared_ptr<const ClusterResult> result;
};

Piece extract(const NearSurface& s) {
  Piece piece;
  const SurfaceMesh& mesh = s.mesh;
  std::vector<int> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
  for (VertexIndex v : mesh.vertices()) {
    index[v.idx()] = static_cast<int>(piece.points.size());
    piece.points.push_back(mesh.point(v));
    piece.original.push_back(s.original[v] >= 0 ? 1 : 0);
  }
  for (FaceIndex f : mesh.faces()) {
    std::array<int, 3> t{};
    std::uint8_t bits = 0;
    int k = 0;
    for (HalfedgeIndex h : CGAL::halfedges_around_face(mesh.halfedge(f), mesh)) {
      if (k == 3) return {};  // not a triangle: the caller corefines whole
      t[k] = index[mesh.source(h).idx()];
      if (s.constrained[mesh.edge(h)]) bits |= static_cast<std::uint8_t>(1u << k);
      ++k;
    }
    piece.faces.push_back(t);
    piece.constrained.push_back(bits);
  }
  return piece;
}

// Corefines one cluster on its own; nothing when the corefinement fails.
std::shared_ptr<const ClusterResult> corefine_cluster(const Mesh& a, const Mesh& b, const Cluster& cluster) {
  NearSurface sa, sb;
  std::vector<std::array<int, 3>> ta, tb;
  for (int f : cluster.faces_a) ta.push_back(a.faces[f]);
  for (int f : cluster.faces_b) tb.push_back(b.faces[f]);
  if (!build_surface(ta, [&](int v) { return point_of(a, v); }, sa) || !build_surface(tb, [&](int v) { return point_of(b, v); }, sb))
    return nullptr;
  try {
    PMP::corefine(sa.mesh, sb.mesh, PMP::parameters::edge_is_constrained_map(sa.constrained),
                  PMP::parameters::edge_is_constrained_map(sb.constrained));
  } catch (const std::exception&) {
    return nullptr;
  }
  auto result = std::make_shared<ClusterResult>();
  result->a = extract(sa);
  result->b = extract(sb);
  if (result->a.faces.empty() || result->b.faces.empty()) return nullptr;
  return result;
}

using PositionIndex = std::unordered_map<PositionKey, int, PositionHash>;

// The vertices of an operand's near faces by their coordinates; false when two share coordinates
// (a cached piece could not tell them apart).
bool index_positions(const Mesh& mesh, const std::vector<char>& near, PositionIndex& out) {
  for (std::size_t f = 0; f < near.size(); ++f) {
    if (!near[f]) continue;
    for (int v : mesh.faces[f]) {
      const auto [it, inserted] = out.emplace(key_of(point_of(mesh, v)), v);
      if (!inserted && it->second != v) return false;
    }
  }
  return true;
}

// One operand's near surface from the pieces of all its clusters, in cluster order: the operand's
// vertices by their coordinates, each intersection point a vertex of its own.
bool assemble(const Mesh& operand, const std::vector<char>& near, const std::vector<const Piece*>& pieces, NearSurface& out) {
  PositionIndex at;
  if (!index_positions(operand, near, at)) return false;
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::uint8_t> constrained;
  std::vector<Point> new_points;
  for (const Piece* piece : pieces) {
    std::vector<int> key(piece->points.size());
    for (std::size_t v = 0; v < key.size(); ++v) {
      if (piece->original[v]) {
        const auto it = at.find(key_of(piece->points[v]));
        if (it == at.end()) return false;
        key[v] = it->second;
      } else {
        key[v] = -static_cast<int>(new_points.size()) - 1;
        new_points.push_back(piece->points[v]);
      }
    }
    for (std::size_t f = 0; f < piece->faces.size(); ++f) {
      const std::array<int, 3>& t = piece->faces[f];
      triangles.push_back({key[t[0]], key[t[1]], key[t[2]]});
      constrained.push_back(piece->constrained[f]);
    }
  }
  std::vector<VertexIndex> corners;
  const bool built = build_surface(triangles, [&](int k) { return k >= 0 ? point_of(operand, k) : new_points[-k - 1]; }, out,
                                   &corners);
  if (!built) return false;
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      if (!(constrained[f] & (1u << k))) continue;
      const auto [h, found] = CGAL::halfedge(corners[3 * f + k], corners[3 * f + (k + 1) % 3], out.mesh);
      if (!found) return false;
      out.constrained[out.mesh.edge(h)] = true;
    }
  return true;
}

}  // namespace

struct CorefinementCache::Impl {
  std::mutex mutex;
  std::unordered_multimap<std::uint64_t, std::pair<ClusterKey, std::shared_ptr<const ClusterResult>>> entries;
  std::atomic<long> reused{0}, computed{0};
  // The second operand's point-in-solid test, built once (second_operand_side).
  std::once_flag second_once;
  std::unique_ptr<cgal::SolidSide> second_side;

  std::shared_ptr<const ClusterResult> find(const Cluster& cluster) {
    const auto [first, last] = entries.equal_range(cluster.hash);
    for (auto it = first; it != last; ++it)
      if (it->second.first == cluster.key) return it->second.second;
    return nullptr;
  }
};

const cgal::SolidSide* second_operand_side(CorefinementCache& cache, const Mesh& b, const cgal::Kernel::Point_3& p) {
  CorefinementCache::Impl& impl = cache.impl();
  std::call_once(impl.second_once, [&] {
    impl.second_side = std::make_unique<cgal::SolidSide>(b);
    if (impl.second_side->valid()) (void)(*impl.second_side)(p);  // builds the tree here, before any other thread asks
  });
  return impl.second_side->valid() ? impl.second_side.get() : nullptr;
}

CorefinementCache::CorefinementCache() : impl_(std::make_unique<Impl>()) {}
CorefinementCache::~CorefinementCache() = default;
long CorefinementCache::clusters_reused() const { return impl_->reused.load(); }
long CorefinementCache::clusters_computed() const { return impl_->computed.load(); }

bool corefine_by_clusters(const Mesh& a, const Mesh& b, const std::vector<char>& near_a, const std::vector<char>& near_b,
                          const std::vector<std::pair<int, int>>& meeting, CorefinementCache& cache, NearSurface& surface_a,
                          NearSurface& surface_b) {
  const int na = a.num_faces();
  UnionFind joined(static_cast<std::size_t>(na + b.num_faces()));
  for (const auto& [f, g] : meeting) joined.unite(f, na + g);
  // Clusters numbered by their smallest face (a root), so in an order that the operands fix.
  std::vector<int> cluster_of(static_cast<std::size_t>(na + b.num_faces()), -1);
  std::vector<Cluster> clusters;
  auto cluster_at = [&](int node) -> Cluster& {
    const int root = joined.find(node);
    if (cluster_of[root] < 0) {
      cluster_of[root] = static_cast<int>(clusters.size());
      clusters.emplace_back();
    }
    return clusters[cluster_of[root]];
  };
  for (int f = 0; f < na; ++f)
    if (near_a[f]) cluster_at(f).faces_a.push_back(f);
  for (int g = 0; g < b.num_faces(); ++g)
    if (near_b[g]) cluster_at(na + g).faces_b.push_back(g);

  std::vector<std::size_t> missing;
  {
    for (Cluster& c : clusters) {
      c.key.a.reserve(9 * c.faces_a.size());
      for (int f : c.faces_a)
        for (int v : a.faces[f])
          for (int k = 0; k < 3; ++k) c.key.a.push_back(a.vertices[v][k]);
      c.key.b = c.faces_b;
      c.hash = hash_of(c.key);
    }
    const std::lock_guard lock(cache.impl().mutex);
    for (std::size_t i = 0; i < clusters.size(); ++i) {
      clusters[i].result = cache.impl().find(clusters[i]);
      if (!clusters[i].result) missing.push_back(i);
    }
  }
  cache.impl().reused += static_cast<long>(clusters.size() - missing.size());
  cache.impl().computed += static_cast<long>(missing.size());
  std::atomic<bool> failed{false};
  tbb::parallel_for(std::size_t{0}, missing.size(), [&](std::size_t m) {
    Cluster& c = clusters[missing[m]];
    c.result = corefine_cluster(a, b, c);
    if (!c.result) failed = true;
  });
  if (failed) return false;
  {
    const std::lock_guard lock(cache.impl().mutex);
    for (std::size_t i : missing) {
      const Cluster& c = clusters[i];
      if (!cache.impl().find(c)) cache.impl().entries.emplace(c.hash, std::make_pair(c.key, c.result));
    }
  }
  std::vector<const Piece*> pieces_a, pieces_b;
  for (const Cluster& c : clusters) {
    pieces_a.push_back(&c.result->a);
    pieces_b.push_back(&c.result->b);
  }
  return assemble(a, near_a, pieces_a, surface_a) && assemble(b, near_b, pieces_b, surface_b);
}

}  // namespace rotomill::fabrication_internal
