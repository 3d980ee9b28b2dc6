// SPDX-License-Identifier: GPL-3.0-or-later
// Hole filling for --repair, with CGAL's Polygon Mesh Processing (kept in its own translation unit
// so that CGAL headers do not slow down the rest of the build).
#include "rotomill/mesh.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

namespace rotomill {
namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;
}  // namespace

int fill_holes(Mesh& mesh) {
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> handles;
  handles.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices) handles.push_back(sm.add_vertex({p.x(), p.y(), p.z()}));
  for (const Face& t : mesh.faces) sm.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);

  std::vector<SurfaceMesh::Halfedge_index> borders;
  PMP::extract_boundary_cycles(sm, std::back_inserter(borders));
  int filled = 0;
  for (auto h : borders) {
    std::vector<SurfaceMesh::Face_index> new_faces;
    std::vector<SurfaceMesh::Vertex_index> new_vertices;
    const auto result = PMP::triangulate_refine_and_fair_hole(
        sm, h, std::back_inserter(new_faces), std::back_inserter(new_vertices));
    if (std::get<0>(result)) ++filled;
  }
  sm.collect_garbage();

  Mesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (auto v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    const auto& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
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
  mesh = std::move(out);
  return filled;
}

}  // namespace rotomill
