// Private helper (CGAL translation units only): conversion between rotomill::Mesh and
// CGAL::Surface_mesh with the EPICK kernel.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

namespace rotomill::cgal {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

// Builds a surface mesh; returns false (leaving `out` partial) when a face cannot be added
// because the input is not a manifold surface.
inline bool to_surface_mesh(const Mesh& mesh, SurfaceMesh& out) {
  std::vector<SurfaceMesh::Vertex_index> handles;
  handles.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices) handles.push_back(out.add_vertex({p.x(), p.y(), p.z()}));
  bool ok = true;
  for (const Face& t : mesh.faces)
    if (out.add_face(handles[t[0]], handles[t[1]], handles[t[2]]) == SurfaceMesh::null_face()) ok = false;
  return ok;
}

// Copies the live vertices and triangles of any CGAL surface mesh (garbage skipped, indices
// compacted); `to_vec3` turns one of its points into doubles.
template <class AnySurfaceMesh, class ToVec3>
Mesh from_any_surface_mesh(const AnySurfaceMesh& sm, ToVec3 to_vec3) {
  Mesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (auto v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(to_vec3(sm.point(v)));
  }
  for (auto f : sm.faces()) {
    Face t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) t[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) out.faces.push_back(t);
  }
  return out;
}

// Copies the live vertices and triangles of `sm` (garbage skipped, indices compacted).
inline Mesh from_surface_mesh(const SurfaceMesh& sm) {
  return from_any_surface_mesh(sm, [](const Kernel::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); });
}

}  // namespace rotomill::cgal
