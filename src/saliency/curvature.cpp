// RotoMill stage "saliency": per-vertex signed mean curvature by a local quadric fit.
// Lee et al. 2005 feed the saliency operator with mean curvature (they use Taubin's estimator);
// the authors' code fits a quadric over a k-ring, which is robust on noisy scans. We fit a
// height-field quadric in the vertex's normal frame, least squares, and differentiate it.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/mesh.h"
#include "rotomill/saliency.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace rotomill {
namespace {

// The fit needs 6 unknowns; ask for a comfortable over-determination before trusting it.
constexpr int kMinFitPoints = 10;
// Extra rings we may add to reach kMinFitPoints (low-valence or boundary vertices).
constexpr int kMaxExtraRings = 3;
// Reciprocal condition number below which a normal-equations system is considered singular.
constexpr double kMinRcond = 1e-10;

// Area-weighted vertex normals (sum of the unnormalised face normals, then normalised; zero for
// a vertex without non-degenerate faces).
std::vector<Vec3> area_weighted_vertex_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.vertices.size(), Vec3::Zero());
  for (const Face& f : mesh.faces) {
    const Vec3 n = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                       .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (int corner : f) normals[corner] += n;
  }
  for (Vec3& n : normals) {
    const double len = n.norm();
    n = (len > 0.0 && std::isfinite(len)) ? Vec3(n / len) : Vec3::Zero();
  }
  return normals;
}

// Per-thread scratch for the ring gathering.
struct RingScratch {
  std::vector<int> stamp;     // stamp[u] == v when u was already gathered for vertex v
  std::vector<int> gathered;  // the neighbourhood of the current vertex, v first
};

// Collects the k-ring of v (breadth first, ring by ring) into scratch.gathered; grows it by up to
// kMaxExtraRings further rings while it has fewer than kMinFitPoints vertices.
void gather_rings(int v, int rings, const std::vector<std::vector<int>>& adjacency,
                  RingScratch& scratch) {
  std::vector<int>& out = scratch.gathered;
  out.clear();
  out.push_back(v);
  scratch.stamp[v] = v;
  std::size_t ring_begin = 0;
  for (int ring = 0; ring < rings + kMaxExtraRings; ++ring) {
    if (ring >= rings && static_cast<int>(out.size()) >= kMinFitPoints) break;
    const std::size_t ring_end = out.size();
    for (std::size_t i = ring_begin; i < ring_end; ++i) {
      for (int u : adjacency[out[i]]) {
        if (scratch.stamp[u] != v) {
          scratch.stamp[u] = v;
          out.push_back(u);
        }
      }
    }
    if (out.size() == ring_end) break;  // the component is exhausted
    ring_begin = ring_end;
  }
}

// Mean curvature of the height field z(x,y) at the origin given its derivatives, with the
// standard formula H = ((1+zy^2) zxx - 2 zx zy zxy + (1+zx^2) zyy) / (2 (1+zx^2+zy^2)^(3/2)).
// This is positive when the surface bends towards +z (the normal side); we return the opposite
// so that convex regions (bending away from the outward normal) are positive.
double convex_positive_mean_curvature(double zx, double zy, double zxx, double zxy, double zyy) {
  const double g = 1.0 + zx * zx + zy * zy;
  const double h = ((1.0 + zy * zy) * zxx - 2.0 * zx * zy * zxy + (1.0 + zx * zx) * zyy) /
                   (2.0 * g * std::sqrt(g));
  return -h;
}

// Fits z = a x^2 + b xy + c y^2 + d x + e y + f to the gathered neighbourhood of v expressed in
// the frame (t1, t2, n) and returns the mean curvature at v. Coordinates are divided by the
// neighbourhood radius for conditioning; curvature scales back by 1/radius.
double fit_mean_curvature(const Mesh& mesh, int v, const Vec3& normal,
                          const std::vector<int>& neighbourhood) {
  if (neighbourhood.size() < 6 || normal.isZero()) return 0.0;
  // Any unit tangent perpendicular to the normal, then the third axis.
  const Vec3 helper = std::abs(normal.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 t1 = normal.cross(helper).normalized();
  const Vec3 t2 = normal.cross(t1);
  const Vec3& origin = mesh.vertices[v];

  double radius = 0.0;
  for (int u : neighbourhood) radius = std::max(radius, (mesh.vertices[u] - origin).norm());
  if (!(radius > 0.0) || !std::isfinite(radius)) return 0.0;
  const double inv_radius = 1.0 / radius;

  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  Mat6 normal_matrix = Mat6::Zero();
  Vec6 rhs = Vec6::Zero();
  for (int u : neighbourhood) {
    const Vec3 q = (mesh.vertices[u] - origin) * inv_radius;
    const double x = q.dot(t1);
    const double y = q.dot(t2);
    const double z = q.dot(normal);
    Vec6 row;
    row << x * x, x * y, y * y, x, y, 1.0;
    normal_matrix.noalias() += row * row.transpose();
    rhs += z * row;
  }
  const Eigen::LDLT<Mat6> full(normal_matrix);
  if (full.info() == Eigen::Success && full.rcond() > kMinRcond) {
    const Vec6 c = full.solve(rhs);
    return convex_positive_mean_curvature(c[3], c[4], 2.0 * c[0], c[1], 2.0 * c[2]) * inv_radius;
  }
  // Fallback for a neighbourhood too degenerate for the tilted fit: z = a x^2 + b xy + c y^2 + f
  // (the normal is trusted as the tangent-plane normal).
  Eigen::Matrix4d small_matrix;
  Eigen::Vector4d small_rhs;
  const int pick[4] = {0, 1, 2, 5};
  for (int i = 0; i < 4; ++i) {
    small_rhs[i] = rhs[pick[i]];
    for (int j = 0; j < 4; ++j) small_matrix(i, j) = normal_matrix(pick[i], pick[j]);
  }
  const Eigen::LDLT<Eigen::Matrix4d> reduced(small_matrix);
  if (reduced.info() == Eigen::Success && reduced.rcond() > kMinRcond) {
    const Eigen::Vector4d c = reduced.solve(small_rhs);
    return convex_positive_mean_curvature(0.0, 0.0, 2.0 * c[0], c[1], 2.0 * c[2]) * inv_radius;
  }
  return 0.0;
}

}  // namespace

std::vector<double> vertex_mean_curvature(const Mesh& mesh, int rings) {
  assert(rings >= 1);
  rings = std::max(rings, 1);
  const int nv = mesh.num_vertices();
  std::vector<double> curvature(static_cast<std::size_t>(nv), 0.0);
  if (nv == 0 || mesh.empty()) return curvature;

  const std::vector<std::vector<int>> adjacency = vertex_neighbors(mesh);
  const std::vector<Vec3> normals = area_weighted_vertex_normals(mesh);
  tbb::enumerable_thread_specific<RingScratch> scratch_per_thread([nv] {
    RingScratch s;
    s.stamp.assign(static_cast<std::size_t>(nv), -1);
    return s;
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 256), [&](const tbb::blocked_range<int>& r) {
    RingScratch& scratch = scratch_per_thread.local();
    for (int v = r.begin(); v != r.end(); ++v) {
      if (adjacency[v].empty()) continue;
      gather_rings(v, rings, adjacency, scratch);
      const double h = fit_mean_curvature(mesh, v, normals[v], scratch.gathered);
      curvature[v] = std::isfinite(h) ? h : 0.0;
    }
  });
  return curvature;
}

}  // namespace rotomill
