// RotoMill: core plain-data types shared by every stage.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <vector>

namespace rotomill {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Face = std::array<int, 3>;

// An indexed triangle mesh: #V positions and #F counter-clockwise (outward) vertex triples.
// Units are whatever the producer says (input units on load, millimetres in the machine frame).
struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<Face> faces;

  [[nodiscard]] int num_vertices() const { return static_cast<int>(vertices.size()); }
  [[nodiscard]] int num_faces() const { return static_cast<int>(faces.size()); }
  [[nodiscard]] bool empty() const { return faces.empty(); }
};

// Axis-aligned bounding box.
struct BoundingBox {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);
  [[nodiscard]] Vec3 extent() const { return max - min; }
  [[nodiscard]] Vec3 center() const { return 0.5 * (min + max); }
  [[nodiscard]] double diagonal() const { return extent().norm(); }
};

// Per-face 8-bit RGB colour.
using Rgb = std::array<std::uint8_t, 3>;

}  // namespace rotomill
