// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/placement.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/Surface_mesh.h>

namespace rotomill {

std::vector<Vec3> convex_hull_points(const std::vector<Vec3>& points) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  std::vector<Point> input;
  input.reserve(points.size());
  for (const Vec3& p : points) input.emplace_back(p.x(), p.y(), p.z());
  if (input.size() < 4) return points;
  CGAL::Surface_mesh<Point> hull;
  CGAL::convex_hull_3(input.begin(), input.end(), hull);
  std::vector<Vec3> out;
  out.reserve(hull.number_of_vertices());
  for (auto v : hull.vertices()) {
    const Point& p = hull.point(v);
    out.emplace_back(p.x(), p.y(), p.z());
  }
  if (out.empty()) return points;  // degenerate (coplanar) input: every point is a hull candidate
  return out;
}

}  // namespace rotomill
