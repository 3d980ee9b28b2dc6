// SPDX-License-Identifier: GPL-3.0-or-later
// Nearest points on a triangle mesh with Embree 3's point queries: Embree's BVH (built on float
// copies of the vertices) finds the candidate triangles, and each candidate's closest point is
// computed here in double precision from the mesh itself. The search radius is kept a little above
// the best distance found, by more than the float rounding of the BVH's bounds and of the query
// point, so no triangle is culled that could be nearer.
#include "details/nearest_distance.h"

#include "mesh/embree_scene.h"
#include "rotomill/mesh.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace rotomill::details_internal {
namespace {

// Closest point of triangle (a, b, c) to p, by the Voronoi regions of its vertices, edges and
// interior (the barycentric tests of Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denominator = va + vb + vc;
  return a + (vb / denominator) * ab + (vc / denominator) * ac;
}

// The mesh in an Embree scene, with what a query needs to compute in double precision.
class NearestScene {
 public:
  explicit NearestScene(const Mesh& mesh) : mesh_(mesh), usable_(mesh.faces.size(), 0) {
    double largest = 0.0;
    for (const Vec3& v : mesh.vertices) largest = std::max(largest, v.cwiseAbs().maxCoeff());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const Face& t = mesh.faces[f];
      const Vec3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
      usable_[f] = n.squaredNorm() > 0.0;  // as CGAL's nearest queries, degenerate faces are left out
      any_ = any_ || usable_[f];
    }
    largest_ = largest;
    // The medium-quality BVH builds in a fifth of the time of the high one and answers the
    // queries as fast (kitten: 6 against 33 ms to build, 42 against 43 ms for 119K queries).
    if (any_) embree_ = std::make_unique<EmbreeTriangleScene>(mesh, RTC_BUILD_QUALITY_MEDIUM, "nearest points");
  }
  NearestScene(const NearestScene&) = delete;
  NearestScene& operator=(const NearestScene&) = delete;

  [[nodiscard]] bool empty() const { return !any_; }

  struct Nearest {
    Vec3 point = Vec3::Zero();
    double squared_distance = std::numeric_limits<double>::infinity();
    int face = -1;
  };

  // The nearest point of the mesh to p; of equally near faces, the one of lowest index. `hint`
  // (a face, or -1) only seeds the search radius with its distance: the answer does not depend
  // on it, the time does (a nearby point's face is a good one).
  [[nodiscard]] Nearest query(const Vec3& p, int hint = -1) const {
    Search search{this, p, {}, slack(p)};
    RTCPointQuery q;
    q.x = static_cast<float>(p.x());
    q.y = static_cast<float>(p.y());
    q.z = static_cast<float>(p.z());
    q.time = 0.0f;
    q.radius = std::numeric_limits<float>::infinity();
    if (hint >= 0 && usable_[hint]) {
      const Face& t = mesh_.faces[hint];
      const Vec3 c = closest_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
      // Seeds the radius only: the hint's face is visited again by the search, and ties go by index.
      q.radius = static_cast<float>((c - p).norm() + search.slack);
    }
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(embree_->scene(), &q, &context, &NearestScene::visit, &search);
    return search.best;
  }

 private:
  struct Search {
    const NearestScene* scene;
    Vec3 point;
    Nearest best;
    double slack;
  };

  // More than the float rounding of the point, the vertices and the bounds near p.
  [[nodiscard]] double slack(const Vec3& p) const {
    return 16.0 * FLT_EPSILON * std::max({largest_, p.cwiseAbs().maxCoeff(), 1.0});
  }

  static bool visit(RTCPointQueryFunctionArguments* args) {
    auto* search = static_cast<Search*>(args->userPtr);
    const NearestScene& s = *search->scene;
    const int f = static_cast<int>(args->primID);
    if (!s.usable_[f]) return false;
    const Face& t = s.mesh_.faces[f];
    const Vec3 c = closest_on_triangle(search->point, s.mesh_.vertices[t[0]], s.mesh_.vertices[t[1]], s.mesh_.vertices[t[2]]);
    const double d2 = (c - search->point).squaredNorm();
    Nearest& best = search->best;
    if (d2 > best.squared_distance || (d2 == best.squared_distance && f > best.face)) return false;
    best = {c, d2, f};
    const float radius = static_cast<float>(std::sqrt(d2) + search->slack);
    if (radius < args->query->radius) {
      args->query->radius = radius;
      return true;
    }
    return false;
  }

  const Mesh& mesh_;
  std::vector<char> usable_;
  bool any_ = false;
  double largest_ = 0.0;
  std::unique_ptr<EmbreeTriangleScene> embree_;
};

// Runs the queries along a Morton order of the points, in blocks, each query seeded with the face
// its predecessor in the block found.
template <typename Take>
void for_each_nearest(const Mesh& mesh, const std::vector<Vec3>& points, Take&& take) {
  const NearestScene scene(mesh);
  if (scene.empty() || points.empty()) return;
  BoundingBox box;
  box.min = box.max = points.front();
  for (const Vec3& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  const std::vector<int> order = morton_order(points, box);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    int hint = -1;
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      const std::size_t i = static_cast<std::size_t>(order[k]);
      const auto nearest = scene.query(points[i], hint);
      hint = nearest.face;
      take(i, nearest);
    }
  });
}

}  // namespace

std::vector<double> nearest_distances(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<double> out(points.size(), 0.0);
  for_each_nearest(mesh, points, [&](std::size_t i, const auto& n) { out[i] = std::sqrt(n.squared_distance); });
  return out;
}

std::vector<Vec3> nearest_points(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<Vec3> out = points;
  for_each_nearest(mesh, points, [&](std::size_t i, const auto& n) { out[i] = n.point; });
  return out;
}

std::vector<int> nearest_faces(const Mesh& mesh, const std::vector<Vec3>& points) {
  std::vector<int> out(points.size(), -1);
  for_each_nearest(mesh, points, [&](std::size_t i, const auto& n) { out[i] = n.face; });
  return out;
}

}  // namespace rotomill::details_internal
