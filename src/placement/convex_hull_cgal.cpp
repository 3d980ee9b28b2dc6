// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/placement.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <tuple>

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
  // CGAL's vertex order can vary from run to run; a canonical order keeps every later floating-
  // point result (the enclosing circle, hence the scale) identical across runs and thread counts.
  std::sort(out.begin(), out.end(), [](const Vec3& a, const Vec3& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  return out;
}

std::vector<int> convex_hull_vertex_indices(const std::vector<Vec3>& points) {
  // Hull vertices are copies of input points, so an exact coordinate lookup finds their indices.
  const std::vector<Vec3> hull = convex_hull_points(points);
  std::vector<std::pair<std::array<double, 3>, int>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) keyed[i] = {{points[i].x(), points[i].y(), points[i].z()}, static_cast<int>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> out;
  for (const Vec3& p : hull) {
    const std::array<double, 3> key{p.x(), p.y(), p.z()};
    auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(key, -1));
    // All points at that position (duplicates) count as hull vertices.
    for (; it != keyed.end() && it->first == key; ++it) out.push_back(it->second);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace rotomill
