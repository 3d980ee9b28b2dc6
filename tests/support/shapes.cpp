// SPDX-License-Identifier: GPL-3.0-or-later
#include "support/shapes.h"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace rotomill::test {

Mesh make_subdivided_box(const Vec3& min, const Vec3& max, int n) {
  Mesh mesh;
  // Each side: a grid of (n+1)^2 vertices on the side, triangles oriented outward. Duplicate
  // vertices along box edges are welded by looking up a position index.
  auto vertex = [&](const Vec3& p) {
    for (int i = 0; i < mesh.num_vertices(); ++i)
      if ((mesh.vertices[i] - p).squaredNorm() < 1e-20) return i;
    mesh.vertices.push_back(p);
    return mesh.num_vertices() - 1;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = 0; sign < 2; ++sign) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      std::vector<int> grid((n + 1) * (n + 1));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Vec3 p;
          p[axis] = sign ? max[axis] : min[axis];
          p[u] = min[u] + (max[u] - min[u]) * i / n;
          p[v] = min[v] + (max[v] - min[v]) * j / n;
          grid[i * (n + 1) + j] = vertex(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int a = grid[i * (n + 1) + j], b = grid[(i + 1) * (n + 1) + j];
          const int c = grid[(i + 1) * (n + 1) + j + 1], d = grid[i * (n + 1) + j + 1];
          // (u, v, axis) is right-handed: u x v = +axis, so (a, b, c) faces +axis.
          if (sign) {
            mesh.faces.push_back({a, b, c});
            mesh.faces.push_back({a, c, d});
          } else {
            mesh.faces.push_back({a, c, b});
            mesh.faces.push_back({a, d, c});
          }
        }
    }
  return mesh;
}

Mesh make_box(const Vec3& min, const Vec3& max) { return make_subdivided_box(min, max, 1); }

Mesh make_cylinder(const Vec3& center, const Vec3& axis_in, double radius, double length, int segments, int rings) {
  const Vec3 axis = axis_in.normalized();
  const Mat3 frame = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis).toRotationMatrix();
  Mesh m;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / segments;
      m.vertices.push_back(Vec3(radius * std::cos(phi), radius * std::sin(phi), -0.5 * length + length * r / rings));
    }
  const int bottom = m.num_vertices();
  m.vertices.push_back(Vec3(0, 0, -0.5 * length));
  const int top = m.num_vertices();
  m.vertices.push_back(Vec3(0, 0, 0.5 * length));
  auto id = [&](int r, int s) { return r * segments + (s % segments); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      m.faces.push_back({id(r, s), id(r, s + 1), id(r + 1, s + 1)});
      m.faces.push_back({id(r, s), id(r + 1, s + 1), id(r + 1, s)});
    }
  for (int s = 0; s < segments; ++s) {
    m.faces.push_back({bottom, id(0, s + 1), id(0, s)});
    m.faces.push_back({top, id(rings, s), id(rings, s + 1)});
  }
  for (Vec3& p : m.vertices) p = center + frame * p;
  return m;
}

Mesh make_sphere(const Vec3& center, double radius, int segments, int rings) {
  Mesh m;
  m.vertices.push_back(center + Vec3(0, 0, -radius));
  for (int r = 1; r < rings; ++r) {
    const double theta = std::numbers::pi * r / rings - std::numbers::pi / 2;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / segments;
      m.vertices.push_back(center + radius * Vec3(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), std::sin(theta)));
    }
  }
  m.vertices.push_back(center + Vec3(0, 0, radius));
  const int north = m.num_vertices() - 1;
  auto id = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) m.faces.push_back({0, id(1, s + 1), id(1, s)});
  for (int r = 1; r < rings - 1; ++r)
    for (int s = 0; s < segments; ++s) {
      m.faces.push_back({id(r, s), id(r, s + 1), id(r + 1, s + 1)});
      m.faces.push_back({id(r, s), id(r + 1, s + 1), id(r + 1, s)});
    }
  for (int s = 0; s < segments; ++s) m.faces.push_back({north, id(rings - 1, s), id(rings - 1, s + 1)});
  return m;
}

Mesh make_torus(double R, double r, int segments, int sides) {
  Mesh m;
  for (int s = 0; s < segments; ++s) {
    const double u = 2.0 * std::numbers::pi * s / segments;
    for (int t = 0; t < sides; ++t) {
      const double v = 2.0 * std::numbers::pi * t / sides;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  }
  const auto id = [&](int s, int t) { return (s % segments) * sides + (t % sides); };
  for (int s = 0; s < segments; ++s)
    for (int t = 0; t < sides; ++t) {
      m.faces.push_back({id(s, t), id(s + 1, t), id(s + 1, t + 1)});
      m.faces.push_back({id(s, t), id(s + 1, t + 1), id(s, t + 1)});
    }
  return m;
}

Mesh make_capsule(const Vec3& axis_in, double radius, double length, int segments, int rings) {
  // A sphere with an odd ring count (no equator ring) whose hemispheres are pulled apart by
  // `length` along Z: the band between the two middle rings becomes the cylindrical side.
  Mesh m = make_sphere(Vec3::Zero(), radius, segments, 2 * rings + 1);
  for (Vec3& p : m.vertices) p.z() += (p.z() > 0.0 ? 0.5 : -0.5) * length;
  const Mat3 frame = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis_in.normalized()).toRotationMatrix();
  for (Vec3& p : m.vertices) p = frame * p;
  return m;
}

Mesh split_edge_near_vertex(Mesh mesh, double offset) {
  const Face f = mesh.faces[0];
  const int a = f[0], b = f[1];
  const Vec3 m = mesh.vertices[a] + offset * (mesh.vertices[b] - mesh.vertices[a]).normalized();
  const int mi = mesh.num_vertices();
  mesh.vertices.push_back(m);
  std::vector<Face> faces;
  for (const Face& t : mesh.faces) {
    int k = -1;
    for (int e = 0; e < 3; ++e)
      if ((t[e] == a && t[(e + 1) % 3] == b) || (t[e] == b && t[(e + 1) % 3] == a)) k = e;
    if (k < 0) {
      faces.push_back(t);
      continue;
    }
    const int u = t[k], v = t[(k + 1) % 3], w = t[(k + 2) % 3];
    faces.push_back({u, mi, w});
    faces.push_back({mi, v, w});
  }
  mesh.faces = faces;
  return mesh;
}

Mesh split_face_near_edge(Mesh mesh, double offset) {
  const Face t = mesh.faces[0];
  const Vec3& a = mesh.vertices[t[0]];
  const Vec3& b = mesh.vertices[t[1]];
  const Vec3& c = mesh.vertices[t[2]];
  const Vec3 m = 0.5 * (a + b);
  const Vec3 ab = (b - a).normalized();
  const Vec3 towards_c = ((c - m) - (c - m).dot(ab) * ab).normalized();
  const int p = mesh.num_vertices();
  mesh.vertices.push_back(m + offset * towards_c);
  mesh.faces[0] = {t[0], t[1], p};
  mesh.faces.push_back({t[1], t[2], p});
  mesh.faces.push_back({t[2], t[0], p});
  return mesh;
}

}  // namespace rotomill::test
