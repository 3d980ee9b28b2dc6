// SPDX-License-Identifier: GPL-3.0-or-later
// Hole filling for --repair, with CGAL's Polygon Mesh Processing (kept in its own translation unit
// so that CGAL headers do not slow down the rest of the build).
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/mesh.h"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

namespace rotomill {

int fill_holes(Mesh& mesh) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  cgal::SurfaceMesh sm;
  cgal::to_surface_mesh(mesh, sm);
  std::vector<cgal::SurfaceMesh::Halfedge_index> borders;
  PMP::extract_boundary_cycles(sm, std::back_inserter(borders));
  int filled = 0;
  for (auto h : borders) {
    std::vector<cgal::SurfaceMesh::Face_index> new_faces;
    std::vector<cgal::SurfaceMesh::Vertex_index> new_vertices;
    const auto result = PMP::triangulate_refine_and_fair_hole(sm, h, std::back_inserter(new_faces),
                                                              std::back_inserter(new_vertices));
    if (std::get<0>(result)) ++filled;
  }
  sm.collect_garbage();
  mesh = cgal::from_surface_mesh(sm);
  return filled;
}

}  // namespace rotomill
