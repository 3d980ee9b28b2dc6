// SPDX-License-Identifier: GPL-3.0-or-later
// The working copy of a fine mesh: edge collapses onto the input's own vertices down to a face
// budget, each one keeping the surface a closed manifold and turning no face over.
#include "details/nearest_distance.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace rotomill {

namespace {

SimplifiedMesh the_input(const Mesh& mesh) {
  SimplifiedMesh same;
  same.mesh = mesh;
  same.input_vertex.resize(mesh.vertices.size());
  std::iota(same.input_vertex.begin(), same.input_vertex.end(), 0);
  return same;
}

bool valid_solid(const Mesh& mesh) {
  const MeshReport report = inspect_mesh(mesh);
  return report.num_faces > 0 && report.closed() && report.manifold() && report.oriented() && report.degenerate_faces == 0 &&
         report.components == 1 && report.signed_volume > 0.0 && count_self_intersections(mesh) == 0;
}

}  // namespace

SimplifiedMesh simplify_for_planning(const Mesh& mesh, int max_faces, double max_error) {
  if (max_faces <= 0 || mesh.num_faces() <= max_faces) return the_input(mesh);
  // Edges shorter than the side of the equilateral triangles that would tile the surface with
  // the budget's faces collapse (repeatedly: the edges left grow as their neighbours go), each
  // keeping the surface a closed manifold, turning no face by more than a set angle, making no
  // sliver (lowest altitude under 5% of the longest side) and no edge longer than twice the side
  // (chains of collapses would stretch edges across the part).
  // Survivors end up at least `side` apart, a sparser tiling than the equilateral one (about a
  // third of its faces on a fine uniform mesh), hence the 0.6 to start with; while too many
  // faces remain, the side grows with their square root and the copy is collapsed further.
  // Should the surface move by more than the error, the faces may turn less (curved and sharp
  // parts then keep more faces than the budget asks: the error comes first).
  const double area = surface_area(mesh);
  const double limit = max_error * bounding_box(mesh).diagonal();
  for (const double min_cos : {0.94, 0.985, 0.996}) {  // 20, 10 and 5 degrees per collapse
    double side = 0.6 * std::sqrt(4.0 * area / (std::sqrt(3.0) * max_faces));
    Mesh copy = mesh;
    for (int round = 0; round < 6 && copy.num_faces() > max_faces; ++round) {
      if (round > 0) side *= std::sqrt(static_cast<double>(copy.num_faces()) / max_faces);
      const double s = side;
      const CollapseLimits limits{.min_cos = min_cos, .max_edge = 2.0 * s, .min_altitude_ratio = 0.05};
      if (collapse_edges(copy, [s](const Vec3& keep, const Vec3& gone) { return (gone - keep).norm() < s; }, limits) == 0)
        break;
    }
    if (copy.num_faces() >= mesh.num_faces()) break;  // nothing to gain
    if (!valid_solid(copy)) continue;
    // How far the input's vertices lie from the copy's surface: the error as it is, not as hoped.
    const std::vector<double> d = details_internal::nearest_distances(copy, mesh.vertices);
    const double error = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
    if (error > limit) continue;
    SimplifiedMesh out;
    out.mesh = std::move(copy);
    out.error = error;
    out.simplified = true;
    // Each survivor is an input vertex at its input position: found by that position (a
    // validated solid has no two vertices at one point; should it, either serves).
    std::vector<std::size_t> order(mesh.vertices.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    const auto less = [](const Vec3& a, const Vec3& b) {
      return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return less(mesh.vertices[a], mesh.vertices[b]); });
    out.input_vertex.reserve(out.mesh.vertices.size());
    for (const Vec3& p : out.mesh.vertices) {
      const auto at = std::lower_bound(order.begin(), order.end(), p,
                                       [&](std::size_t v, const Vec3& q) { return less(mesh.vertices[v], q); });
      out.input_vertex.push_back(static_cast<int>(*at));
    }
    return out;
  }
  return the_input(mesh);
}

}  // namespace rotomill
