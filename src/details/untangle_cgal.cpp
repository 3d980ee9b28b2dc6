// SPDX-License-Identifier: GPL-3.0-or-later
// Removing self-intersections that detail recovery may create (CGAL's box-intersection based
// self-intersection test), by moving the offending vertices back to the smoothed surface.
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/details.h"
#include "rotomill/errors.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include <algorithm>
#include <iterator>
#include <vector>

namespace rotomill {

int untangle_self_intersections(Mesh& restored, const Mesh& smoothed, int max_rounds) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (restored.num_vertices() != smoothed.num_vertices() || restored.faces != smoothed.faces)
    throw Error("untangle_self_intersections: the two meshes must share their connectivity");
  std::vector<char> moved(restored.vertices.size(), 0);
  std::vector<char> involved(restored.vertices.size(), 0);
  for (int round = 0; round < max_rounds; ++round) {
    cgal::SurfaceMesh sm;
    if (!cgal::to_surface_mesh(restored, sm)) throw Error("untangle_self_intersections: not a manifold surface");
    std::vector<std::pair<cgal::SurfaceMesh::Face_index, cgal::SurfaceMesh::Face_index>> pairs;
    PMP::self_intersections(sm, std::back_inserter(pairs));
    if (pairs.empty()) break;
    // Faces are added in order, so surface-mesh face i is restored.faces[i].
    std::fill(involved.begin(), involved.end(), 0);
    for (const auto& [f, g] : pairs)
      for (int face : {static_cast<int>(f.idx()), static_cast<int>(g.idx())})
        for (int v : restored.faces[face]) involved[v] = 1;
    // Halfway back each round, then all the way: the smoothed surface itself is assumed clean.
    const double t = round + 1 < max_rounds ? 0.5 : 1.0;
    for (std::size_t v = 0; v < involved.size(); ++v)
      if (involved[v]) {
        restored.vertices[v] += t * (smoothed.vertices[v] - restored.vertices[v]);
        moved[v] = 1;
      }
  }
  return static_cast<int>(std::count(moved.begin(), moved.end(), 1));
}

}  // namespace rotomill
