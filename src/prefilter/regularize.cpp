// SPDX-License-Identifier: GPL-3.0-or-later
// The working copy of an irregular mesh: an isotropic remesh, so that the smoothing and the
// decisions on it do not follow the input's slivers and long edges.
#include "details/nearest_distance.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace rotomill {

namespace {

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

bool one_valid_shell(const Mesh& mesh) {
  const MeshReport report = inspect_mesh(mesh);
  return report.num_faces > 0 && report.closed() && report.manifold() && report.oriented() && report.degenerate_faces == 0 &&
         report.components == 1 && report.signed_volume > 0.0 && count_self_intersections(mesh) == 0;
}

}  // namespace

TessellationStats tessellation_stats(const Mesh& mesh) {
  TessellationStats stats;
  stats.diagonal = bounding_box(mesh).diagonal();
  if (mesh.faces.empty() || !(stats.diagonal > 0.0)) return stats;
  std::vector<double> edges, aspects;
  edges.reserve(3 * mesh.faces.size());
  aspects.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) {
    const Vec3 &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]], &c = mesh.vertices[f[2]];
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    edges.insert(edges.end(), {ab, bc, ca});
    const double longest = std::max({ab, bc, ca});
    const double area = 0.5 * (b - a).cross(c - a).norm();
    // An equilateral triangle of side s has area s^2 sqrt(3) / 4.
    aspects.push_back(area > 0.0 ? longest * longest * std::sqrt(3.0) / (4.0 * area) : std::numeric_limits<double>::infinity());
  }
  stats.edge_p95 = percentile(std::move(edges), 0.95) / stats.diagonal;
  stats.sliver_p99 = percentile(std::move(aspects), 0.99);
  return stats;
}

SimplifiedMesh regularize_for_planning(const Mesh& mesh, const PrefilterOptions& options) {
  SimplifiedMesh out;
  out.mesh = mesh;
  out.input_vertex.resize(mesh.vertices.size());
  std::iota(out.input_vertex.begin(), out.input_vertex.end(), 0);
  if (!(options.regular_edge > 0.0)) return out;
  const TessellationStats stats = tessellation_stats(mesh);
  if (!(stats.sliver_p99 > options.max_sliver_aspect || stats.edge_p95 > options.max_edge)) return out;
  const double edge = options.regular_edge * stats.diagonal;
  Mesh copy = isotropic_remesh(mesh, edge);
  if (!one_valid_shell(copy)) return out;
  const std::vector<double> d = details_internal::nearest_distances(copy, mesh.vertices);
  out.error = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  out.input_vertex.clear();
  out.input_face = details_internal::nearest_faces(mesh, face_centroids(copy));
  out.mesh = std::move(copy);
  out.simplified = out.remeshed = true;
  return out;
}

}  // namespace rotomill
