// Tiny shapes made in code, with known answers, for the tests.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

namespace rotomill::test {

// Axis-aligned box [min, max], 12 triangles, outward oriented.
Mesh make_box(const Vec3& min, const Vec3& max);
// Box with each face split into n x n quads (2 n^2 triangles per side), outward oriented.
Mesh make_subdivided_box(const Vec3& min, const Vec3& max, int n);
// Closed cylinder along `axis` (unit), centred at `center`, `segments` around, `rings` along.
Mesh make_cylinder(const Vec3& center, const Vec3& axis, double radius, double length,
                   int segments, int rings);
// Capsule (cylinder with hemispherical caps) along `axis` through the origin.
Mesh make_capsule(const Vec3& axis, double radius, double length, int segments, int rings);
// UV sphere, outward oriented.
Mesh make_sphere(const Vec3& center, double radius, int segments, int rings);
// Torus about Z through the origin: tube of radius `r` around a circle of radius `R`, `segments`
// around Z, `sides` around the tube, outward oriented.
Mesh make_torus(double R, double r, int segments, int sides);
// Splits the edge from face 0's first vertex to its second at `offset` from the first vertex
// (both faces of the edge are split): a needle edge of length `offset`.
Mesh split_edge_near_vertex(Mesh mesh, double offset);
// Splits face 0 (a, b, c) at a point `offset` from the middle of its edge a-b toward c: the face
// (a, b, p) is then a cap of altitude `offset`.
Mesh split_face_near_edge(Mesh mesh, double offset);

}  // namespace rotomill::test
