// SPDX-License-Identifier: GPL-3.0-or-later
// Crossing faces of a surface, by CGAL's exact predicates (its own translation unit: CGAL-heavy).
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/mesh.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include <iterator>

namespace rotomill {

namespace {

// An output iterator that only counts the face pairs written to it.
struct PairCounter {
  using iterator_category = std::output_iterator_tag;
  using value_type = void;
  using difference_type = std::ptrdiff_t;
  using pointer = void;
  using reference = void;
  long* count;
  PairCounter& operator*() { return *this; }
  PairCounter& operator++() { return *this; }
  PairCounter operator++(int) { return *this; }
  template <typename Pair>
  PairCounter& operator=(const Pair&) {
    ++*count;
    return *this;
  }
};

}  // namespace

long count_self_intersections(const Mesh& mesh) {
  cgal::SurfaceMesh sm;
  if (!cgal::to_surface_mesh(mesh, sm)) return -1;
  long count = 0;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Sequential_tag>(faces(sm), sm, PairCounter{&count});
  return count;
}

}  // namespace rotomill
