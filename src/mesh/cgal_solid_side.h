// Private helper (CGAL translation units only): where points lie against a closed mesh.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "mesh/cgal_surface_mesh.h"

#include <CGAL/Side_of_triangle_mesh.h>

#include <optional>

namespace rotomill::cgal {

// Inside, outside or on a closed mesh, with exact predicates: CGAL's Side_of_triangle_mesh over a
// surface-mesh copy of the solid, its AABB tree built at the first query (under CGAL's lock, so
// one SolidSide may be queried from several threads). Not copyable or movable: the test points
// into the copy.
class SolidSide {
 public:
  explicit SolidSide(const Mesh& solid) {
    if (to_surface_mesh(solid, surface_)) side_.emplace(surface_);
  }
  SolidSide(const SolidSide&) = delete;
  SolidSide& operator=(const SolidSide&) = delete;

  // False when the solid is not an oriented manifold surface: then it answers nothing.
  [[nodiscard]] bool valid() const { return side_.has_value(); }
  [[nodiscard]] const SurfaceMesh& surface() const { return surface_; }
  // Requires valid().
  [[nodiscard]] CGAL::Bounded_side operator()(const Kernel::Point_3& p) const { return (*side_)(p); }

 private:
  SurfaceMesh surface_;
  std::optional<CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel>> side_;
};

}  // namespace rotomill::cgal
