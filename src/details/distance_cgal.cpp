// SPDX-License-Identifier: GPL-3.0-or-later
// Nearest-point distances to a triangle mesh with CGAL's AABB tree (kept minimal: CGAL-heavy).
#include "details/nearest_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

namespace rotomill::details_internal {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point point(const Vec3& p) { return Point(p.x(), p.y(), p.z()); }

// Each point's query on the tree of the mesh's faces, side by side; nothing when it has none.
// `face_of` (when given) receives the mesh face of each of the tree's triangles, in order.
template <typename Query>
void for_each_nearest(const Mesh& mesh, std::size_t count, Query&& query, std::vector<int>* face_of = nullptr,
                      std::vector<Triangle>* kept = nullptr) {
  std::vector<Triangle> own;
  std::vector<Triangle>& triangles = kept ? *kept : own;
  triangles.reserve(mesh.faces.size());
  for (int i = 0; i < mesh.num_faces(); ++i) {
    const Face& f = mesh.faces[i];
    const Triangle t(point(mesh.vertices[f[0]]), point(mesh.vertices[f[1]]), point(mesh.vertices[f[2]]));
    if (t.is_degenerate()) continue;
    triangles.push_back(t);
    if (face_of) face_of->push_back(i);
  }
  if (triangles.empty()) return;
  Tree tree(triangles.cbegin(), triangles.cend());
  // Built before the queries share it: the tree would otherwise build itself on the first one.
  tree.build();
  tree.accelerate_distance_queries();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) query(tree, i);
  });
}

}  // namespace

std::vector<double> nearest_distances(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<double> out(points.size(), 0.0);
  for_each_nearest(mesh, points.size(),
                   [&](const Tree& tree, std::size_t i) { out[i] = std::sqrt(tree.squared_distance(point(points[i]))); });
  return out;
}

std::vector<Vec3> nearest_points(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<Vec3> out = points;
  for_each_nearest(mesh, points.size(), [&](const Tree& tree, std::size_t i) {
    const Point q = tree.closest_point(point(points[i]));
    out[i] = Vec3(q.x(), q.y(), q.z());
  });
  return out;
}

std::vector<int> nearest_faces(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<int> out(points.size(), -1), face_of;
  std::vector<Triangle> triangles;
  for_each_nearest(
      mesh, points.size(),
      [&](const Tree& tree, std::size_t i) {
        const auto nearest = tree.closest_point_and_primitive(point(points[i]));
        out[i] = face_of[static_cast<std::size_t>(nearest.second - triangles.cbegin())];
      },
      &face_of, &triangles);
  return out;
}

}  // namespace rotomill::details_internal
