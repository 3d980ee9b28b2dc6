// SPDX-License-Identifier: GPL-3.0-or-later
// Booleans by CGAL corefinement and the solid checks they rely on. Two arithmetics:
//  * ExactSolid: the exact-constructions kernel, nothing rounded between operations;
//  * rounded_*: the exact-predicates kernel on doubles. Corefinement still decides every
//    predicate exactly (it keeps exact copies of the intersection points while it works) and
//    rounds each new point to doubles once, at the end, as ExactSolid::to_mesh does. Rounding can
//    in principle make a result intersect itself, which the next corefinement cannot take: the
//    caller checks the results and falls back to the exact kernel (stock_chain.cpp).
// Kept in its own translation unit: CGAL's Polygon Mesh Processing headers compile slowly.
#include "fabrication/booleans.h"
#include "mesh/cgal_solid_side.h"
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/mesh.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>

#include <algorithm>
#include <cmath>
#include <tuple>

namespace rotomill {
namespace fabrication_internal {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<ExactKernel::Point_3>;

enum class Operation { unite, intersect, subtract };

// a <- a op b by corefinement, on either kernel; b is refined too. Error naming `what` on failure.
template <class SurfaceMesh>
void corefine_in_place(SurfaceMesh& a, SurfaceMesh& b, const std::string& what, Operation operation) {
  bool ok = false;
  try {
    switch (operation) {
      case Operation::unite: ok = PMP::corefine_and_compute_union(a, b, a); break;
      case Operation::intersect: ok = PMP::corefine_and_compute_intersection(a, b, a); break;
      case Operation::subtract: ok = PMP::corefine_and_compute_difference(a, b, a); break;
    }
  } catch (const std::exception& e) {
    throw Error(what + ": the Boolean failed (" + e.what() + ")");
  }
  if (!ok) throw Error(what + ": the Boolean result is not a manifold solid");
}

// Corefinement numbers its output through pointer-keyed containers, so the order of vertices
// and faces differs between runs. Sorting vertices by position and faces by their (rotated)
// vertex triples makes the output, and every sum over it, the same whatever the run.
Mesh canonical_order(Mesh mesh) {
  const int n = mesh.num_vertices();
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  auto less = [&](int a, int b) {
    const Vec3& p = mesh.vertices[a];
    const Vec3& q = mesh.vertices[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> rank(n);
  Mesh out;
  out.vertices.reserve(n);
  for (int i = 0; i < n; ++i) {
    rank[order[i]] = i;
    out.vertices.push_back(mesh.vertices[order[i]]);
  }
  out.faces.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) {
    Face t{rank[f[0]], rank[f[1]], rank[f[2]]};
    // Rotate (keeping the orientation) so that the smallest index comes first.
    while (t[0] > t[1] || t[0] > t[2]) t = {t[1], t[2], t[0]};
    out.faces.push_back(t);
  }
  std::sort(out.faces.begin(), out.faces.end());
  return out;
}

// Collapses the edges and flips the caps that the floats of an STL would turn over.
Mesh survive_float_rounding(Mesh mesh, std::vector<Vec3>* mended = nullptr) {
  // Intersection curves passing close to a vertex leave edges so short that the floats of a binary
  // STL can merge their ends into one point (in whichever step frame the solid is written), and
  // the file then has degenerate faces: collapse the edges below a few float steps at the
  // solid's largest coordinate (canonical order first, so the result does not depend on the run).
  // Longer ones stay: collapsing them would swing the sliver faces around into their neighbours.
  const double float_step = float_spacing(mesh);
  const double shortest = 4.0 * float_step;
  auto too_short = [shortest](const Vec3& p, const Vec3& q) { return (p - q).norm() < shortest; };
  // Where the mending may act: the vertices of faces with such an edge or such a cap. A collapse
  // keeps one end of its edge and a flip keeps all four points, so these positions find the
  // vertices whose faces changed. Most results have no such edge: then no collapse is tried.
  std::vector<Vec3> touched;
  bool any_short = false;
  for (const Face& t : mesh.faces) {
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3& b = mesh.vertices[t[1]];
    const Vec3& c = mesh.vertices[t[2]];
    const bool needle = too_short(a, b) || too_short(b, c) || too_short(c, a);
    any_short |= needle;
    if (!mended) continue;
    if (needle || cap_altitude(a, b, c) < 2.0 * float_step) touched.insert(touched.end(), {a, b, c});
  }
  if (mended) {
    std::sort(touched.begin(), touched.end(), position_before);
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    *mended = std::move(touched);
  }
  int changed = any_short ? collapse_edges(mesh, too_short) : 0;
  // Caps (an apex within two float steps of the opposite edge, typically where a cut passes next
  // to an edge of the other solid) turn over when the coordinates are rounded to floats, in
  // whichever frame: their long edge is flipped instead, which moves the surface by their altitude.
  // On the shared models the STL files with a crossing went from 26 to 6 of 69.
  changed += flip_caps(mesh, 2.0 * float_step);
  if (changed > 0) mesh = canonical_order(std::move(mesh));
  return mesh;
}

}  // namespace

struct ExactSolid::Impl {
  ExactMesh mesh;

  // Corefinement refines both operands; the result replaces the first one's mesh in place, so
  // the parts of it the operation leaves alone are neither copied nor rebuilt.
  static ExactSolid run(ExactSolid a, ExactSolid b, const std::string& what, Operation operation) {
    corefine_in_place(a.impl_->mesh, b.impl_->mesh, what, operation);
    return a;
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
  // Round the exact value: the lazy kernel's own approximation depends on which predicates
  // happened to force exact evaluation, so it would differ between runs and thread counts.
  // Points whose approximation is a single double (the operands' own vertices) are that double;
  // only constructed points need the exact value.
  Mesh mesh = canonical_order(cgal::from_any_surface_mesh(impl_->mesh, [](const ExactKernel::Point_3& point) {
    const auto& a = CGAL::approx(point);
    if (a.x().is_point() && a.y().is_point() && a.z().is_point()) return Vec3(a.x().inf(), a.y().inf(), a.z().inf());
    const auto& p = CGAL::exact(point);
    return Vec3(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  }));
  return survive_float_rounding(std::move(mesh));
}

ExactSolid ExactSolid::unite(ExactSolid a, ExactSolid b, const std::string& what) {
  return Impl::run(std::move(a), std::move(b), what, Operation::unite);
}
ExactSolid ExactSolid::intersect(ExactSolid a, ExactSolid b, const std::string& what) {
  return Impl::run(std::move(a), std::move(b), what, Operation::intersect);
}
ExactSolid ExactSolid::subtract(ExactSolid a, ExactSolid b, const std::string& what) {
  return Impl::run(std::move(a), std::move(b), what, Operation::subtract);
}

namespace {

Mesh rounded_boolean(const Mesh& a, const Mesh& b, const std::string& what, Operation operation, std::vector<Vec3>* mended,
                     bool local, CorefinementCache* cache = nullptr) {
  if (local && operation != Operation::subtract)
    if (std::optional<Mesh> result = local_boolean(a, b, operation == Operation::unite, cache))
      return survive_float_rounding(canonical_order(*std::move(result)), mended);
  cgal::SurfaceMesh sa, sb;
  if (!cgal::to_surface_mesh(a, sa) || !CGAL::is_closed(sa)) throw Error(what + ": the first operand is not a closed manifold surface");
  if (!cgal::to_surface_mesh(b, sb) || !CGAL::is_closed(sb)) throw Error(what + ": the second operand is not a closed manifold surface");
  corefine_in_place(sa, sb, what, operation);
  return survive_float_rounding(canonical_order(cgal::from_surface_mesh(sa)), mended);
}

}  // namespace

Mesh rounded_union(const Mesh& a, const Mesh& b, const std::string& what, std::vector<Vec3>* mended, bool local,
                   CorefinementCache* cache) {
  return rounded_boolean(a, b, what, Operation::unite, mended, local, cache);
}
Mesh rounded_intersection(const Mesh& a, const Mesh& b, const std::string& what, std::vector<Vec3>* mended, bool local) {
  return rounded_boolean(a, b, what, Operation::intersect, mended, local);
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

namespace fabrication_internal {

struct PartContact::Impl {
  using Triangle = cgal::Kernel::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<cgal::Kernel, CGAL::AABB_triangle_primitive<cgal::Kernel, Iterator>>>;
  std::vector<Triangle> triangles;
  Tree tree;
  std::unique_ptr<cgal::SolidSide> side;
};

PartContact::PartContact(const Mesh& part) : impl_(std::make_unique<Impl>()) {
  const auto point = [](const Vec3& p) { return cgal::Kernel::Point_3(p.x(), p.y(), p.z()); };
  for (const Face& f : part.faces) {
    const Impl::Triangle t(point(part.vertices[f[0]]), point(part.vertices[f[1]]), point(part.vertices[f[2]]));
    if (!t.is_degenerate()) impl_->triangles.push_back(t);
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->side = std::make_unique<cgal::SolidSide>(part);
  if (!impl_->side->valid() || !CGAL::is_closed(impl_->side->surface()))
    throw Error("fabrication: the part is not a closed surface");
}

PartContact::~PartContact() = default;

bool PartContact::meets(const Mesh& piece) const {
  const auto point = [](const Vec3& p) { return cgal::Kernel::Point_3(p.x(), p.y(), p.z()); };
  for (const Vec3& v : piece.vertices)
    if ((*impl_->side)(point(v)) != CGAL::ON_UNBOUNDED_SIDE) return true;
  for (const Face& f : piece.faces) {
    const Impl::Triangle t(point(piece.vertices[f[0]]), point(piece.vertices[f[1]]), point(piece.vertices[f[2]]));
    if (!t.is_degenerate() && impl_->tree.do_intersect(t)) return true;
  }
  return false;
}

}  // namespace fabrication_internal

std::vector<char> points_inside(const Mesh& solid, const std::vector<Vec3>& points) {
  const cgal::SolidSide side(solid);
  if (!side.valid() || !CGAL::is_closed(side.surface())) throw Error("points_inside: not a closed surface");
  std::vector<char> inside(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i)
    inside[i] = side(cgal::Kernel::Point_3(points[i].x(), points[i].y(), points[i].z())) != CGAL::ON_UNBOUNDED_SIDE;
  return inside;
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
