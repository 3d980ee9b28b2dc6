// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/mesh.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>

namespace rotomill {

namespace {

// Spreads the low 10 bits of x so that two zero bits separate consecutive ones.
std::uint32_t spread_bits(std::uint32_t x) {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x030000ff;
  x = (x | (x << 8)) & 0x0300f00f;
  x = (x | (x << 4)) & 0x030c30c3;
  x = (x | (x << 2)) & 0x09249249;
  return x;
}

}  // namespace

BoundingBox bounding_box(const Mesh& mesh) {
  BoundingBox box;
  if (mesh.vertices.empty()) return box;
  box.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  box.max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  for (const Vec3& p : mesh.vertices) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

std::vector<Vec3> face_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    const Vec3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double len = n.norm();
    normals[f] = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
  }
  return normals;
}

std::vector<double> face_areas(const Mesh& mesh) {
  std::vector<double> areas(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    areas[f] = 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
  }
  return areas;
}

std::vector<Vec3> face_centroids(const Mesh& mesh) {
  std::vector<Vec3> centroids(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    centroids[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
  }
  return centroids;
}

double surface_area(const Mesh& mesh) {
  double total = 0.0;
  for (double a : face_areas(mesh)) total += a;
  return total;
}

double signed_volume(const Mesh& mesh) {
  // Divergence theorem: sum of signed tetrahedra against the bounding-box centre (which keeps
  // the terms small and the sum accurate for meshes far from the origin).
  const Vec3 c = bounding_box(mesh).center();
  double six_volume = 0.0;
  for (const Face& t : mesh.faces) {
    const Vec3 a = mesh.vertices[t[0]] - c, b = mesh.vertices[t[1]] - c, d = mesh.vertices[t[2]] - c;
    six_volume += a.dot(b.cross(d));
  }
  return six_volume / 6.0;
}

double mean_edge_length(const Mesh& mesh) {
  if (mesh.faces.empty()) return 0.0;
  double total = 0.0;
  for (const Face& t : mesh.faces)
    for (int i = 0; i < 3; ++i) total += (mesh.vertices[t[(i + 1) % 3]] - mesh.vertices[t[i]]).norm();
  return total / (3.0 * static_cast<double>(mesh.faces.size()));
}

Mesh concatenated(const Mesh& a, const Mesh& b) {
  Mesh out = a;
  const int offset = a.num_vertices();
  out.vertices.insert(out.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Face& t : b.faces) out.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return out;
}

Mesh transformed(const Mesh& mesh, const Mat4& transform) {
  Mesh out = mesh;
  const Mat3 linear = transform.topLeftCorner<3, 3>();
  const Vec3 shift = transform.topRightCorner<3, 1>();
  for (Vec3& p : out.vertices) p = linear * p + shift;
  if (linear.determinant() < 0.0)
    for (Face& t : out.faces) std::swap(t[1], t[2]);  // keep outward orientation under reflection
  return out;
}

std::vector<int> morton_order(const std::vector<Vec3>& points, const BoundingBox& box) {
  const Vec3 extent = box.extent().cwiseMax(Vec3::Constant(1e-300));
  std::vector<std::pair<std::uint32_t, int>> keys(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 u = ((points[i] - box.min).cwiseQuotient(extent) * 1023.0).cwiseMax(Vec3::Zero()).cwiseMin(Vec3::Constant(1023.0));
    keys[i] = {spread_bits(static_cast<std::uint32_t>(u.x())) | (spread_bits(static_cast<std::uint32_t>(u.y())) << 1) |
                   (spread_bits(static_cast<std::uint32_t>(u.z())) << 2),
               static_cast<int>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<int> order(points.size());
  for (std::size_t i = 0; i < keys.size(); ++i) order[i] = keys[i].second;
  return order;
}

}  // namespace rotomill
