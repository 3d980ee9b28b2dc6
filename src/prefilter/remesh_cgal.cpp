// SPDX-License-Identifier: GPL-3.0-or-later
// Isotropic remeshing with CGAL (Botsch & Kobbelt 2004 as implemented in CGAL PMP); paper 3.1
// asks for a dense, regular tessellation before segmentation.
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/errors.h"
#include "rotomill/prefilter.h"

#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>

namespace rotomill {

Mesh isotropic_remesh(const Mesh& mesh, double target_edge) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (!(target_edge > 0.0)) throw InputError("remesh edge length must be positive");
  cgal::SurfaceMesh sm;
  if (!cgal::to_surface_mesh(mesh, sm)) throw InputError("remeshing: mesh is not a manifold surface");
  // Keep sharp creases (dihedral angle above 60 degrees) so machined features survive.
  auto constrained = sm.add_property_map<cgal::SurfaceMesh::Edge_index, bool>("e:constrained", false).first;
  PMP::detect_sharp_edges(sm, 60.0, constrained);
  PMP::isotropic_remeshing(faces(sm), target_edge, sm,
                           CGAL::parameters::number_of_iterations(3).edge_is_constrained_map(constrained));
  sm.collect_garbage();
  return cgal::from_surface_mesh(sm);
}

}  // namespace rotomill
