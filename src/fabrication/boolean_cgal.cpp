// SPDX-License-Identifier: GPL-3.0-or-later
// Exact Booleans by CGAL corefinement and the solid checks they rely on. The Booleans run on the
// exact-constructions kernel: with rounded intersection points a chain of operations drifts into
// self-intersecting results, which the next corefinement cannot take. Kept in its own
// translation unit: CGAL's Polygon Mesh Processing headers compile slowly.
#include "fabrication/exact_solid.h"
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>

namespace rotomill {
namespace fabrication_internal {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<ExactKernel::Point_3>;

enum class Operation { unite, intersect, subtract };

}  // namespace

struct ExactSolid::Impl {
  ExactMesh mesh;

  static ExactSolid run(const ExactSolid& a, const ExactSolid& b, const std::string& what, Operation operation) {
    // Corefinement refines its operands, so it works on copies.
    ExactMesh sa = a.impl_->mesh, sb = b.impl_->mesh;
    ExactSolid out;
    ExactMesh& result = out.impl_->mesh;
    bool ok = false;
    try {
      switch (operation) {
        case Operation::unite: ok = PMP::corefine_and_compute_union(sa, sb, result); break;
        case Operation::intersect: ok = PMP::corefine_and_compute_intersection(sa, sb, result); break;
        case Operation::subtract: ok = PMP::corefine_and_compute_difference(sa, sb, result); break;
      }
    } catch (const std::exception& e) {
      throw Error(what + ": the Boolean failed (" + e.what() + ")");
    }
    if (!ok) throw Error(what + ": the Boolean result is not a manifold solid");
    return out;
  }
};

ExactSolid::ExactSolid() : impl_(std::make_unique<Impl>()) {}

ExactSolid::ExactSolid(const Mesh& mesh, const std::string& what) : ExactSolid() {
  std::vector<ExactMesh::Vertex_index> handles;
  handles.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices) handles.push_back(impl_->mesh.add_vertex({p.x(), p.y(), p.z()}));
  bool ok = true;
  for (const Face& t : mesh.faces)
    if (impl_->mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]) == ExactMesh::null_face()) ok = false;
  if (!ok || !CGAL::is_closed(impl_->mesh)) throw Error(what + ": not a closed manifold surface");
}

ExactSolid::ExactSolid(const ExactSolid& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
ExactSolid& ExactSolid::operator=(const ExactSolid& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
ExactSolid::ExactSolid(ExactSolid&&) noexcept = default;
ExactSolid& ExactSolid::operator=(ExactSolid&&) noexcept = default;
ExactSolid::~ExactSolid() = default;

int ExactSolid::num_faces() const { return static_cast<int>(impl_->mesh.number_of_faces()); }

Mesh ExactSolid::to_mesh() const {
  const ExactMesh& sm = impl_->mesh;
  Mesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (auto v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    const auto& p = sm.point(v);
    out.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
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

ExactSolid ExactSolid::unite(const ExactSolid& a, const ExactSolid& b, const std::string& what) {
  return Impl::run(a, b, what, Operation::unite);
}
ExactSolid ExactSolid::intersect(const ExactSolid& a, const ExactSolid& b, const std::string& what) {
  return Impl::run(a, b, what, Operation::intersect);
}
ExactSolid ExactSolid::subtract(const ExactSolid& a, const ExactSolid& b, const std::string& what) {
  return Impl::run(a, b, what, Operation::subtract);
}

}  // namespace fabrication_internal

namespace {
namespace PMP = CGAL::Polygon_mesh_processing;
using fabrication_internal::ExactSolid;
}  // namespace

Mesh mesh_union(const Mesh& a, const Mesh& b, const std::string& what) {
  return ExactSolid::unite(ExactSolid(a, what + " (first operand)"), ExactSolid(b, what + " (second operand)"), what).to_mesh();
}
Mesh mesh_intersection(const Mesh& a, const Mesh& b, const std::string& what) {
  return ExactSolid::intersect(ExactSolid(a, what + " (first operand)"), ExactSolid(b, what + " (second operand)"), what).to_mesh();
}
Mesh mesh_difference(const Mesh& a, const Mesh& b, const std::string& what) {
  return ExactSolid::subtract(ExactSolid(a, what + " (first operand)"), ExactSolid(b, what + " (second operand)"), what).to_mesh();
}

bool is_valid_solid(const Mesh& mesh, std::string* problem) {
  auto fail = [problem](const char* why) {
    if (problem) *problem = why;
    return false;
  };
  if (mesh.empty()) return fail("it has no faces");
  cgal::SurfaceMesh sm;
  if (!cgal::to_surface_mesh(mesh, sm)) return fail("it is not an oriented manifold surface");
  if (!CGAL::is_closed(sm)) return fail("it is not closed");
  if (PMP::does_self_intersect(sm)) return fail("it intersects itself");
  if (!PMP::is_outward_oriented(sm)) return fail("it is not outward oriented");
  return true;
}

}  // namespace rotomill
