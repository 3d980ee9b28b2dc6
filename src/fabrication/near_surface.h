// Private to the fabrication stage: the open surfaces the local Booleans corefine
// (local_boolean_cgal.cpp), and their corefinement cluster by cluster with a cache
// (corefine_clusters_cgal.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "fabrication/booleans.h"
#include "mesh/cgal_solid_side.h"
#include "mesh/cgal_surface_mesh.h"

#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <utility>
#include <vector>

namespace rotomill::fabrication_internal {

// Faces of one operand as an open surface mesh. A vertex where the faces meet in more than one fan
// (touching only there) gets a vertex per fan, as a halfedge mesh needs; such a vertex lies on the
// border, so on no face of the other operand, and the fans keep its index.
struct NearSurface {
  cgal::SurfaceMesh mesh;
  cgal::SurfaceMesh::Property_map<cgal::SurfaceMesh::Vertex_index, int> original;  // the operand's vertex, -1 for new ones
  cgal::SurfaceMesh::Property_map<cgal::SurfaceMesh::Edge_index, bool> constrained;  // intersection edges (set by corefine)
};

// A mesh vertex as a CGAL point.
inline cgal::Kernel::Point_3 point_of(const Mesh& mesh, int v) {
  const Vec3& p = mesh.vertices[v];
  return {p.x(), p.y(), p.z()};
}

// Exact coordinates as a hash key (-0 and +0 alike): the local Booleans find the operands' vertices
// and the intersection points again by where they are.
struct PositionKey {
  std::array<double, 3> p;
  bool operator==(const PositionKey& o) const { return p == o.p; }
};
struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the coordinates' bits
    for (double x : k.p) {
      std::uint64_t bits;
      x += 0.0;
      std::memcpy(&bits, &x, sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
    }
    return static_cast<std::size_t>(h);
  }
};
inline PositionKey key_of(const cgal::Kernel::Point_3& p) { return {{p.x() + 0.0, p.y() + 0.0, p.z() + 0.0}}; }

// Builds `out` from triangles over vertex keys: a key >= 0 is the operand's vertex of that index,
// a key < 0 a point of its own; `point(key)` gives the coordinates. `corners` (optional)
// receives the vertex made of each triangle's corners, three per triangle. False when the
// triangles are not a manifold surface.
bool build_surface(const std::vector<std::array<int, 3>>& triangles, const std::function<cgal::Kernel::Point_3(int)>& point,
                   NearSurface& out, std::vector<cgal::SurfaceMesh::Vertex_index>* corners = nullptr);

// The faces of `a` and of `b` that meet (near_a, near_b), corefined, as two open surfaces, one
// cluster at a time: a cluster is a set of faces connected by the pairs that meet (`meeting`:
// (face of a, face of b)), and no face of one cluster meets a face of another, so clusters
// corefine apart from each other, in parallel, and a cluster met before is taken from `cache`
// (which holds the clusters of Booleans whose second operand was this same `b`). The faces are
// those of the corefinement of all near faces at once, except where a cut face holds four
// cocircular points (the Delaunay tie may fall the other way). False when it cannot tell
// (an operand's vertices share coordinates, a corefinement fails): the caller corefines the
// near surfaces whole.
bool corefine_by_clusters(const Mesh& a, const Mesh& b, const std::vector<char>& near_a, const std::vector<char>& near_b,
                          const std::vector<std::pair<int, int>>& meeting, CorefinementCache& cache, NearSurface& surface_a,
                          NearSurface& surface_b);

// The point-in-solid test of `b`, the second operand of every Boolean that shares `cache` (the
// part, in the stock chain's unions): built once, by the first Boolean that asks (its tree at its
// probe `p`), then shared between threads, the same test each Boolean would build for itself.
// Null when b is not an oriented manifold surface.
const cgal::SolidSide* second_operand_side(CorefinementCache& cache, const Mesh& b, const cgal::Kernel::Point_3& p);

}  // namespace rotomill::fabrication_internal
