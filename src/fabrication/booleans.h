// Private to the fabrication stage: the Booleans, in two arithmetics (boolean_cgal.cpp). ExactSolid
// keeps exact (rational) vertex coordinates, so that a chain of Booleans never rounds an
// intersection point between two operations and rounds to doubles once, when a result leaves the
// chain. The rounded_* functions round after every operation; stock_chain.cpp uses them first,
// and checks their results with is_valid_after_rounding (float_rounding_cgal.cpp, which shares
// that local test with the rounding of the step meshes for their STL files).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/mesh.h"
#include "rotomill/types.h"

#include <cmath>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

namespace rotomill::fabrication_internal {

class ExactSolid {
 public:
  ExactSolid();
  // Throws Error naming `what` when `mesh` is not a closed manifold surface.
  ExactSolid(const Mesh& mesh, const std::string& what);
  ExactSolid(const ExactSolid& other);
  ExactSolid& operator=(const ExactSolid& other);
  ExactSolid(ExactSolid&&) noexcept;
  ExactSolid& operator=(ExactSolid&&) noexcept;
  ~ExactSolid();

  // The solid with its coordinates rounded to doubles.
  [[nodiscard]] Mesh to_mesh() const;
  [[nodiscard]] int num_faces() const;

  // Exact Booleans (CGAL corefinement on the exact kernel); Error naming `what` on failure. The
  // operands are consumed (corefinement refines them): move in what is no longer needed.
  [[nodiscard]] static ExactSolid unite(ExactSolid a, ExactSolid b, const std::string& what);
  [[nodiscard]] static ExactSolid intersect(ExactSolid a, ExactSolid b, const std::string& what);
  [[nodiscard]] static ExactSolid subtract(ExactSolid a, ExactSolid b, const std::string& what);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The corefined clusters of local Booleans whose second operand is one and the same mesh (the
// stock chain's unions with the part): a cluster met again, the same faces on both sides, is
// not corefined again (corefine_clusters_cgal.cpp). Safe to share between threads.
class CorefinementCache {
 public:
  CorefinementCache();
  ~CorefinementCache();
  CorefinementCache(const CorefinementCache&) = delete;
  CorefinementCache& operator=(const CorefinementCache&) = delete;
  [[nodiscard]] long clusters_reused() const;   // clusters taken from the cache
  [[nodiscard]] long clusters_computed() const;  // clusters corefined

  struct Impl;  // the clusters and their keys (corefine_clusters_cgal.cpp, the only user of impl())
  [[nodiscard]] Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Booleans of double meshes with exact predicates whose new points are rounded to doubles once
// (then edges and caps the floats of an STL would turn over are mended, as in to_mesh). Much
// cheaper than ExactSolid. The operands must be closed and free of self-intersections; the result
// may in principle intersect itself (the rounding and the mending), which the caller checks with
// is_valid_after_rounding when it matters; `mended` (optional) receives the points where it was
// mended, sorted. Error naming `what` for a failed Boolean.
// `local`: corefine only the faces that can meet the other operand (local_boolean), the whole
// operands when it cannot decide; the same solid either way (local_boolean says where its faces
// may differ).
[[nodiscard]] Mesh rounded_intersection(const Mesh& a, const Mesh& b, const std::string& what,
                                        std::vector<Vec3>* mended = nullptr, bool local = true);
// `cache` (optional, with `local`): the clusters of earlier unions with the same `b`.
[[nodiscard]] Mesh rounded_union(const Mesh& a, const Mesh& b, const std::string& what, std::vector<Vec3>* mended = nullptr,
                                 bool local = true, CorefinementCache* cache = nullptr);

// a ∪ b (`unite`) or a ∩ b of closed, self-intersection-free meshes, by corefining only the faces
// that meet a face of the other operand and classifying the rest by patches
// (local_boolean_cgal.cpp): the faces of the whole corefinement's result, in another order and
// before the float mending that rounded_* add, except that a cut face with four cocircular points
// may be split along its other diagonal (the same surface). Nothing when it cannot be sure (coplanar overlaps,
// probes within rounding of a plane, a result that would not be manifold, a corefinement error):
// the whole Boolean then decides, and reports.
// With `cache`, the faces that meet corefine cluster by cluster, and clusters met before (with
// the same `b`) come from the cache (corefine_by_clusters).
[[nodiscard]] std::optional<Mesh> local_boolean(const Mesh& a, const Mesh& b, bool unite, CorefinementCache* cache = nullptr);

// Whether a closed piece meets the part: one of its faces meets the part's surface, or one of
// its vertices lies inside the part (an AABB tree of the part's faces, built once).
class PartContact {
 public:
  explicit PartContact(const Mesh& part);
  ~PartContact();
  [[nodiscard]] bool meets(const Mesh& piece) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The box of some of a mesh's vertices (a face's, an edge's).
inline BoundingBox box_of_vertices(const Mesh& mesh, std::initializer_list<int> vertices) {
  BoundingBox box{Vec3::Constant(HUGE_VAL), Vec3::Constant(-HUGE_VAL)};
  for (const int v : vertices) {
    box.min = box.min.cwiseMin(mesh.vertices[v]);
    box.max = box.max.cwiseMax(mesh.vertices[v]);
  }
  return box;
}

// Closed boxes, exact on doubles: shapes that only touch still count as meeting.
inline bool boxes_meet(const BoundingBox& a, const BoundingBox& b) {
  for (int k = 0; k < 3; ++k)
    if (a.max[k] < b.min[k] || b.max[k] < a.min[k]) return false;
  return true;
}

// Lexicographic order of points: the order of the `mended` lists.
inline bool position_before(const Vec3& p, const Vec3& q) {
  return std::tie(p.x(), p.y(), p.z()) < std::tie(q.x(), q.y(), q.z());
}

// Whether a rounded Boolean's result is still free of self-intersections, checked exactly where
// rounding and mending can have made faces cross: around its faces with an edge or an altitude
// below about a micrometre and around the `mended` points (sorted, as rounded_* give them). Closed,
// manifold and outward it is by construction. Much cheaper than is_valid_solid
// (float_rounding_cgal.cpp says what it cannot see).
[[nodiscard]] bool is_valid_after_rounding(const Mesh& solid, const std::vector<Vec3>& mended);

}  // namespace rotomill::fabrication_internal
