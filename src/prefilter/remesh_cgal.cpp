// SPDX-License-Identifier: GPL-3.0-or-later
// Isotropic remeshing with CGAL (Botsch & Kobbelt 2004 as implemented in CGAL PMP); paper 3.1
// asks for a dense, regular tessellation before segmentation.
#include "rotomill/errors.h"
#include "rotomill/prefilter.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

namespace rotomill {
namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;
}  // namespace

Mesh isotropic_remesh(const Mesh& mesh, double target_edge) {
  if (!(target_edge > 0.0)) throw InputError("remesh edge length must be positive");
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> handles;
  handles.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices) handles.push_back(sm.add_vertex({p.x(), p.y(), p.z()}));
  for (const Face& t : mesh.faces)
    if (sm.add_face(handles[t[0]], handles[t[1]], handles[t[2]]) == SurfaceMesh::null_face())
      throw InputError("remeshing: mesh is not a manifold surface");

  // Keep sharp creases (dihedral angle above 60 degrees) so machined features survive.
  auto constrained = sm.add_property_map<SurfaceMesh::Edge_index, bool>("e:constrained", false).first;
  PMP::detect_sharp_edges(sm, 60.0, constrained);
  PMP::isotropic_remeshing(faces(sm), target_edge, sm,
                           CGAL::parameters::number_of_iterations(3).edge_is_constrained_map(constrained).protect_constraints(false));
  sm.collect_garbage();

  Mesh out;
  std::vector<int> index(sm.number_of_vertices(), -1);
  for (auto v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    const auto& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : sm.faces()) {
    Face t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm))
      if (k < 3) t[k++] = index[v.idx()];
    out.faces.push_back(t);
  }
  return out;
}

}  // namespace rotomill
