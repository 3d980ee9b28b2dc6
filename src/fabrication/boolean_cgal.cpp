// SPDX-License-Identifier: GPL-3.0-or-later
// Exact Booleans by CGAL corefinement (exact predicates) and the solid checks they rely on.
// Kept in its own translation unit: CGAL's Polygon Mesh Processing headers compile slowly.
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>

namespace rotomill {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using cgal::SurfaceMesh;

SurfaceMesh to_closed_surface(const Mesh& mesh, const std::string& what, const char* operand) {
  SurfaceMesh sm;
  if (!cgal::to_surface_mesh(mesh, sm) || !CGAL::is_closed(sm))
    throw Error(what + ": the " + operand + " operand is not a closed manifold surface");
  return sm;
}

enum class Operation { unite, intersect, subtract };

Mesh run(const Mesh& a, const Mesh& b, const std::string& what, Operation operation) {
  SurfaceMesh sa = to_closed_surface(a, what, "first");
  SurfaceMesh sb = to_closed_surface(b, what, "second");
  SurfaceMesh out;
  bool ok = false;
  try {
    switch (operation) {
      case Operation::unite: ok = PMP::corefine_and_compute_union(sa, sb, out); break;
      case Operation::intersect: ok = PMP::corefine_and_compute_intersection(sa, sb, out); break;
      case Operation::subtract: ok = PMP::corefine_and_compute_difference(sa, sb, out); break;
    }
  } catch (const std::exception& e) {
    throw Error(what + ": the Boolean failed (" + e.what() + ")");
  }
  if (!ok) throw Error(what + ": the Boolean result is not a manifold solid");
  return cgal::from_surface_mesh(out);
}

}  // namespace

Mesh mesh_union(const Mesh& a, const Mesh& b, const std::string& what) { return run(a, b, what, Operation::unite); }
Mesh mesh_intersection(const Mesh& a, const Mesh& b, const std::string& what) { return run(a, b, what, Operation::intersect); }
Mesh mesh_difference(const Mesh& a, const Mesh& b, const std::string& what) { return run(a, b, what, Operation::subtract); }

bool is_valid_solid(const Mesh& mesh, std::string* problem) {
  auto fail = [problem](const char* why) {
    if (problem) *problem = why;
    return false;
  };
  if (mesh.empty()) return fail("it has no faces");
  SurfaceMesh sm;
  if (!cgal::to_surface_mesh(mesh, sm)) return fail("it is not an oriented manifold surface");
  if (!CGAL::is_closed(sm)) return fail("it is not closed");
  if (PMP::does_self_intersect(sm)) return fail("it intersects itself");
  if (!PMP::is_outward_oriented(sm)) return fail("it is not outward oriented");
  return true;
}

}  // namespace rotomill
