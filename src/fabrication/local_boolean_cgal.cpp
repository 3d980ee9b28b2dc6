// SPDX-License-Identifier: GPL-3.0-or-later
// Local Booleans: the corefinement of only the faces that can meet the other operand.
//
// CGAL's Booleans pay, for every face of both operands, for the boxes, their sort and the patch
// labelling, although in the stock chain only 2-43% of a Boolean's faces (median 20%, kitten)
// have a box that meets a box of the other operand's. Here those faces ("near") are cut out of
// each operand as an open surface, the two are corefined (PMP::corefine needs no closed input;
// no intersection lies on their border, which only faces that meet nothing share), and the
// operands are put together again around them. The faces are then labelled by patches (connected
// across edges that are not intersection edges) and each patch is classified by local orientation
// tests at its intersection edges, as the wedge of the other operand's two faces there says; a
// patch with no intersection edge asks a point-in-solid test. The faces are those of the whole
// corefinement (the same nodes, rounded the same way, and each cut face triangulated alone); only
// where a cut face holds four cocircular points may its Delaunay tie fall the other way (the
// insertion order differs), which leaves the surface as it is. Where a decision is not certain (an orientation within
// rounding of zero at every probe of a patch, coplanar overlaps, a result that would not be
// manifold), the caller runs the whole Boolean.
#include "fabrication/booleans.h"
#include "fabrication/near_surface.h"
#include "mesh/cgal_solid_side.h"
#include "mesh/cgal_surface_mesh.h"
#include "mesh/union_find.h"

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <unordered_map>

namespace rotomill::fabrication_internal {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using cgal::SurfaceMesh;
using Point = cgal::Kernel::Point_3;
using VertexIndex = SurfaceMesh::Vertex_index;
using EdgeIndex = SurfaceMesh::Edge_index;
using HalfedgeIndex = SurfaceMesh::Halfedge_index;
using FaceIndex = SurfaceMesh::Face_index;

BoundingBox face_box(const Mesh& mesh, const Face& f) { return box_of_vertices(mesh, {f[0], f[1], f[2]}); }

std::vector<BoundingBox> face_boxes(const Mesh& mesh) {
  std::vector<BoundingBox> boxes(mesh.faces.size());
  for (std::size_t f = 0; f < boxes.size(); ++f) boxes[f] = face_box(mesh, mesh.faces[f]);
  return boxes;
}

BoundingBox enclosing(const std::vector<BoundingBox>& boxes) {
  BoundingBox all{Vec3::Constant(std::numeric_limits<double>::infinity()), Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const BoundingBox& b : boxes) {
    all.min = all.min.cwiseMin(b.min);
    all.max = all.max.cwiseMax(b.max);
  }
  return all;
}

using Triangle = cgal::Kernel::Triangle_3;

Triangle triangle(const Mesh& mesh, int f) {
  const Face& t = mesh.faces[f];
  return {point_of(mesh, t[0]), point_of(mesh, t[1]), point_of(mesh, t[2])};
}

// True when the three corners `s` lie surely on one side of the plane of triangle `t` (none on
// it): then the triangles do not meet. The sides are evaluated in floating point and trusted only
// beyond 1e-12 of the terms' magnitude (Shewchuk's error bound for this evaluation of orient3d is
// below 1e-15 of it), so a rejection is what the exact predicates would decide.
bool surely_one_side(const std::array<Vec3, 3>& t, const std::array<Vec3, 3>& s) {
  const Vec3 u = t[1] - t[0], v = t[2] - t[0];
  const Vec3 n = u.cross(v);
  const Vec3 magnitude(std::abs(u.y() * v.z()) + std::abs(u.z() * v.y()), std::abs(u.z() * v.x()) + std::abs(u.x() * v.z()),
                       std::abs(u.x() * v.y()) + std::abs(u.y() * v.x()));
  int side = 0;
  for (const Vec3& p : s) {
    const Vec3 w = p - t[0];
    const double det = n.dot(w);
    if (!(std::abs(det) > 1e-12 * magnitude.dot(w.cwiseAbs()))) return false;  // on the plane, or not sure
    const int sign = det > 0.0 ? 1 : -1;
    if (side != 0 && sign != side) return false;
    side = sign;
  }
  return true;
}

std::array<Vec3, 3> corners(const Mesh& mesh, int f) {
  const Face& t = mesh.faces[f];
  return {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
}

// Marks (1) the faces of each operand that meet a face of the other's. Candidates first: the
// faces of B go into a uniform grid over the common box (cells twice B's median face box across),
// each into the cells of its box that its plane passes through, and each face of A looks in its
// own such cells; then the pairs whose boxes meet are tested exactly. In the stock chain only a quarter to a half of the faces whose boxes meet
// really meet (clearance surfaces pass close by each other and by the part).
// The pairs that meet, (face of A, face of B), go to `meeting`, sorted: all of them with
// `all_pairs`, else enough to mark the faces.
void mark_near(const Mesh& a, const Mesh& b, std::vector<char>& near_a, std::vector<char>& near_b,
               std::vector<std::pair<int, int>>& meeting, bool all_pairs) {
  const std::vector<BoundingBox> boxes_a = face_boxes(a), boxes_b = face_boxes(b);
  near_a.assign(boxes_a.size(), 0);
  near_b.assign(boxes_b.size(), 0);
  const BoundingBox ea = enclosing(boxes_a), eb = enclosing(boxes_b);
  const BoundingBox common{ea.min.cwiseMax(eb.min), ea.max.cwiseMin(eb.max)};
  for (int k = 0; k < 3; ++k)
    if (common.min[k] > common.max[k]) return;  // the operands' boxes are apart: nothing meets
  std::vector<int> candidates_a, candidates_b;
  for (std::size_t f = 0; f < boxes_a.size(); ++f)
    if (boxes_meet(boxes_a[f], common)) candidates_a.push_back(static_cast<int>(f));
  for (std::size_t f = 0; f < boxes_b.size(); ++f)
    if (boxes_meet(boxes_b[f], common)) candidates_b.push_back(static_cast<int>(f));
  if (candidates_a.empty() || candidates_b.empty()) return;
  // Cells from the median face (the removal solids' few large flat triangles would make a mean
  // too coarse for the many small faces): large faces just fill more cells.
  std::vector<double> extents;
  extents.reserve(candidates_b.size());
  for (int f : candidates_b) {
    extents.push_back(boxes_b[f].extent().maxCoeff());
  }
  std::nth_element(extents.begin(), extents.begin() + static_cast<long>(extents.size() / 2), extents.end());
  const double extent = extents[extents.size() / 2];
  double cell = std::max(2.0 * extent, 1e-9);
  const double most_cells = 4.0 * static_cast<double>(candidates_a.size() + candidates_b.size()) + 64.0;
  std::array<int, 3> dims{};
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      dims[k] = std::max(1, static_cast<int>(std::ceil((common.max[k] - common.min[k]) / cell)));
      cells *= dims[k];
    }
    if (cells <= most_cells) break;
    cell *= 1.25;
  }
  auto cell_range = [&](const BoundingBox& b, int k) {
    auto at = [&](double x) {
      return std::clamp(static_cast<int>(std::floor((x - common.min[k]) / cell)), 0, dims[k] - 1);
    };
    return std::pair<int, int>{at(b.min[k]), at(b.max[k])};
  };
  // The cells of a face's box that its plane passes through (within a cell's reach, and a
  // margin far above the rounding of the test): a slanted face's box holds far more cells than
  // the face, and the removal solids' walls and clearing planes span the stock. Each cell a face
  // is listed in costs a visit of every face of the other operand's there.
  auto for_cells = [&](const Mesh& mesh, int f, const BoundingBox& b, auto&& visit) {
    const Face& t = mesh.faces[f];
    const Vec3& p = mesh.vertices[t[0]];
    const Vec3 normal = (mesh.vertices[t[1]] - p).cross(mesh.vertices[t[2]] - p);
    const double reach = 0.5 * cell * normal.cwiseAbs().sum() * (1.0 + 1e-6) +
                         1e-12 * normal.cwiseAbs().sum() * (common.max - common.min).cwiseAbs().maxCoeff();
    const auto [x0, x1] = cell_range(b, 0);
    const auto [y0, y1] = cell_range(b, 1);
    const auto [z0, z1] = cell_range(b, 2);
    const auto centre = [&](int i, int k) { return common.min[k] + (i + 0.5) * cell - p[k]; };
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y) {
        const double row = normal.y() * centre(y, 1) + normal.z() * centre(z, 2);
        for (int x = x0; x <= x1; ++x)
          if (std::abs(row + normal.x() * centre(x, 0)) <= reach)
            visit(static_cast<std::size_t>(x) + dims[0] * (static_cast<std::size_t>(y) + dims[1] * static_cast<std::size_t>(z)));
      }
  };
  const std::size_t cell_count = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<int> start(cell_count + 1, 0);
  for (int f : candidates_b) for_cells(b, f, boxes_b[f], [&](std::size_t c) { ++start[c + 1]; });
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> members(start.back());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int f : candidates_b) for_cells(b, f, boxes_b[f], [&](std::size_t c) { members[fill[c]++] = f; });
  // Pairs whose boxes meet, each once: a pair that shares several cells is found in each, and
  // `seen_by[g]` remembers the face of A that found g last.
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> seen_by(boxes_b.size(), -1);
  for (int f : candidates_a) {
    const BoundingBox& box = boxes_a[f];
    for_cells(a, f, box, [&](std::size_t c) {
      for (int i = start[c]; i < start[c + 1]; ++i) {
        const int g = members[i];
        if (seen_by[g] != f && boxes_meet(box, boxes_b[g])) {
          seen_by[g] = f;
          pairs.emplace_back(f, g);
        }
      }
    });
  }
  // Of those, the faces that really meet (exact predicates; closed triangles, so touching counts).
  // A face whose box meets others but which meets none stays with the far faces: no intersection
  // lies on it, so none on the edges it shares with near faces either. Without `all_pairs`, a
  // pair of faces both known to be near already is not tested.
  // A degenerate face counts as meeting every face its box meets. Most pairs whose boxes meet are
  // apart, which one plane shows, cheaply (surely_one_side).
  std::vector<signed char> degenerate_a(boxes_a.size(), -1), degenerate_b(boxes_b.size(), -1);
  auto degenerate = [](const Mesh& mesh, int f, std::vector<signed char>& known) {
    if (known[f] < 0) known[f] = triangle(mesh, f).is_degenerate() ? 1 : 0;
    return known[f] == 1;
  };
  for (const auto& [f, g] : pairs) {
    if (!all_pairs && near_a[f] && near_b[g]) continue;
    bool meet = degenerate(a, f, degenerate_a) || degenerate(b, g, degenerate_b);
    if (!meet) {
      const std::array<Vec3, 3> corners_a = corners(a, f), corners_b = corners(b, g);
      meet = !surely_one_side(corners_a, corners_b) && !surely_one_side(corners_b, corners_a) &&
             CGAL::do_intersect(triangle(a, f), triangle(b, g));
    }
    if (meet) {
      near_a[f] = 1;
      near_b[g] = 1;
      meeting.emplace_back(f, g);
    }
  }
  std::sort(meeting.begin(), meeting.end());
}

// The near faces of one operand as an open surface (near_surface.h).
bool build_near_surface(const Mesh& operand, const std::vector<char>& near, NearSurface& out) {
  std::vector<std::array<int, 3>> triangles;
  for (std::size_t f = 0; f < near.size(); ++f)
    if (near[f]) triangles.push_back(operand.faces[f]);
  return build_surface(triangles, [&](int v) { return point_of(operand, v); }, out);
}

std::uint64_t edge_key(int u, int v) { return static_cast<std::uint64_t>(u) << 32 | static_cast<std::uint32_t>(v); }

// Sign of orientation(a, b, c, d), or 0 when it is within rounding of zero: the rounded
// intersection points are within a few units in the last place of the exact ones, so only a
// determinant this far from zero is surely the exact points' sign too.
int certain_orientation(const Point& a, const Point& b, const Point& c, const Point& d) {
  const auto u = b - a, v = c - a, w = d - a;
  const double det = CGAL::to_double(CGAL::determinant(u, v, w));
  const double scale = std::sqrt(u.squared_length() * v.squared_length() * w.squared_length());
  if (!(std::abs(det) > 1e-9 * scale)) return 0;
  return CGAL::orientation(a, b, c, d) == CGAL::POSITIVE ? 1 : -1;
}

// Where r lies against the solid whose surface about the edge pq is its two faces (p, q, s1) and
// (q, p, s2), outward: 1 inside, 0 outside, -1 not certain. Behind both planes is inside and in
// front of both outside, whatever the edge; between them, a convex edge (s2 behind the first face)
// leaves r outside and a reflex one inside.
int wedge_side(const Point& p, const Point& q, const Point& s1, const Point& s2, const Point& r) {
  const int o1 = certain_orientation(p, q, s1, r);
  const int o2 = certain_orientation(q, p, s2, r);
  if (o1 == 0 || o2 == 0) return -1;
  if (o1 == o2) return o1 < 0 ? 1 : 0;
  const int convex = certain_orientation(p, q, s1, s2);
  if (convex == 0) return -1;
  return convex < 0 ? 0 : 1;
}

// One operand put together again: its far faces (operand indices) and its corefined near surface.
struct OperandParts {
  const Mesh* operand = nullptr;
  const std::vector<char>* near = nullptr;
  NearSurface* surface = nullptr;
  int vertex_offset = 0;  // merged id of the operand's vertex 0
  int face_offset = 0;    // union-find node of its face 0; near faces follow its far ones
  std::vector<int> merged;  // merged id of each near-surface vertex
  // Third vertex (merged id) of the face holding each directed intersection edge (merged ids).
  std::unordered_map<std::uint64_t, int> third;

  [[nodiscard]] int near_node(FaceIndex f) const {
    return face_offset + static_cast<int>(operand->faces.size()) + static_cast<int>(f.idx());
  }
};

// Whether the kept faces are manifold where patches meet: at every intersection edge (keys of
// `curve_edges`, both directions) as many kept faces hold u->v as v->u, at most one each; around
// every curve point the kept faces make one fan. Elsewhere each edge's two faces are in one patch,
// kept or dropped together.
bool manifold_where_patches_meet(const std::vector<Face>& kept, const std::vector<char>& on_curve,
                                 const std::unordered_map<std::uint64_t, int>& curve_edges) {
  std::unordered_map<std::uint64_t, int> directed;  // kept faces per directed intersection edge
  struct Corner {
    int vertex, next, previous;
  };
  std::vector<Corner> corners;
  for (const Face& t : kept)
    for (int k = 0; k < 3; ++k) {
      const int u = t[k], v = t[(k + 1) % 3];
      if (on_curve[u] && on_curve[v] && curve_edges.count(edge_key(u, v))) ++directed[edge_key(u, v)];
      if (on_curve[u]) corners.push_back({u, v, t[(k + 2) % 3]});
    }
  for (const auto& [key, count] : directed) {
    const int u = static_cast<int>(key >> 32), v = static_cast<int>(key & 0xffffffffu);
    const auto back = directed.find(edge_key(v, u));
    if (count != 1 || back == directed.end() || back->second != 1) return false;
  }
  std::sort(corners.begin(), corners.end(), [](const Corner& x, const Corner& y) {
    return x.vertex != y.vertex ? x.vertex < y.vertex : x.next < y.next;
  });
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i;
    while (j < corners.size() && corners[j].vertex == corners[i].vertex) ++j;
    // Walk the fan from its first corner: the face after one holds the edge back from its
    // `previous` vertex, which is that face's `next`. One cycle through all of them or none.
    const auto first = corners.begin() + static_cast<long>(i), last = corners.begin() + static_cast<long>(j);
    const std::size_t count = j - i;
    std::size_t at = i, steps = 0;
    do {
      const int want = corners[at].previous;
      const auto it = std::lower_bound(first, last, want, [](const Corner& c, int next) { return c.next < next; });
      if (it == last || it->next != want) return false;
      if (it + 1 != last && (it + 1)->next == want) return false;
      at = static_cast<std::size_t>(it - corners.begin());
      ++steps;
    } while (at != i && steps <= count);
    if (steps != count) return false;
    i = j;
  }
  return true;
}

// The kept faces with their vertices only, numbered in merged-id order.
Mesh compacted(std::vector<Face> kept, const std::vector<Point>& position) {
  Mesh out;
  std::vector<int> index(position.size(), -1);
  for (const Face& t : kept)
    for (int v : t) index[v] = 0;
  int next = 0;
  for (std::size_t v = 0; v < index.size(); ++v)
    if (index[v] == 0) {
      index[v] = next++;
      out.vertices.emplace_back(position[v].x(), position[v].y(), position[v].z());
    }
  for (Face& t : kept)
    for (int& v : t) v = index[v];
  out.faces = std::move(kept);
  return out;
}

}  // namespace

bool build_surface(const std::vector<std::array<int, 3>>& triangles, const std::function<Point(int)>& point, NearSurface& out,
                   std::vector<VertexIndex>* corners_out) {
  // Pair the triangles' edges: corners of neighbouring faces at a shared vertex are one fan.
  struct HalfEdge {
    std::uint64_t key;  // (min, max) vertex key
    int corner;         // 3 * triangle + slot of the edge's first vertex
  };
  std::vector<HalfEdge> edges;
  edges.reserve(3 * triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const std::array<int, 3>& t = triangles[i];
    for (int k = 0; k < 3; ++k) {
      const auto u = static_cast<std::uint32_t>(t[k]), v = static_cast<std::uint32_t>(t[(k + 1) % 3]);
      edges.push_back({static_cast<std::uint64_t>(std::min(u, v)) << 32 | std::max(u, v), static_cast<int>(3 * i + k)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const HalfEdge& a, const HalfEdge& b) {
    return a.key != b.key ? a.key < b.key : a.corner < b.corner;
  });
  const std::size_t corners = 3 * triangles.size();
  UnionFind fans(corners);
  auto next_corner = [](int c) { return c - c % 3 + (c % 3 + 1) % 3; };
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    if (j - i > 2) return false;  // a non-manifold edge: not a solid's surface
    if (j - i == 2) {
      // f's edge u->v against g's v->u: f's corner at u meets g's corner after the edge, and so on.
      const int cf = edges[i].corner, cg = edges[i + 1].corner;
      fans.unite(cf, next_corner(cg));
      fans.unite(next_corner(cf), cg);
    }
    i = j;
  }
  out.original = out.mesh.add_property_map<VertexIndex, int>("v:original", -1).first;
  out.constrained = out.mesh.add_property_map<EdgeIndex, bool>("e:constrained", false).first;
  std::vector<VertexIndex> fan_vertex(corners);
  for (std::size_t c = 0; c < corners; ++c) {
    const int root = fans.find(static_cast<int>(c));
    if (root == static_cast<int>(c)) {
      const int key = triangles[c / 3][c % 3];
      fan_vertex[c] = out.mesh.add_vertex(point(key));
      out.original[fan_vertex[c]] = key >= 0 ? key : -1;
    } else {
      fan_vertex[c] = fan_vertex[root];  // roots are the smallest corner of their fan: seen first
    }
  }
  for (std::size_t i = 0; i < triangles.size(); ++i)
    if (out.mesh.add_face(fan_vertex[3 * i], fan_vertex[3 * i + 1], fan_vertex[3 * i + 2]) == SurfaceMesh::null_face())
      return false;
  if (corners_out) *corners_out = std::move(fan_vertex);
  return true;
}

std::optional<Mesh> local_boolean(const Mesh& a, const Mesh& b, bool unite, CorefinementCache* cache) {
  std::vector<char> near_a, near_b;
  std::vector<std::pair<int, int>> meeting;
  mark_near(a, b, near_a, near_b, meeting, cache != nullptr);
  NearSurface surface_a, surface_b;
  if (!cache || !corefine_by_clusters(a, b, near_a, near_b, meeting, *cache, surface_a, surface_b)) {
    surface_a = NearSurface{};
    surface_b = NearSurface{};
    if (!build_near_surface(a, near_a, surface_a) || !build_near_surface(b, near_b, surface_b)) return std::nullopt;
    try {
      PMP::corefine(surface_a.mesh, surface_b.mesh, PMP::parameters::edge_is_constrained_map(surface_a.constrained),
                    PMP::parameters::edge_is_constrained_map(surface_b.constrained));
    } catch (const std::exception&) {
      return std::nullopt;  // the whole Boolean reports it
    }
  }

  // Merged vertex ids: a's vertices, then b's, then the new intersection points. Points on the
  // intersection are one vertex for both operands (corefinement gives both the same rounding).
  const int na = a.num_vertices(), nb = b.num_vertices();
  std::vector<Point> position;
  position.reserve(static_cast<std::size_t>(na + nb));
  for (const Vec3& p : a.vertices) position.emplace_back(p.x(), p.y(), p.z());
  for (const Vec3& p : b.vertices) position.emplace_back(p.x(), p.y(), p.z());
  std::vector<char> on_curve(position.size(), 0);  // incident to an intersection edge
  std::unordered_map<PositionKey, int, PositionHash> at_position;
  auto curve_vertex = [&](const Point& p, int fallback) {
    const auto [it, inserted] = at_position.emplace(key_of(p), fallback);
    if (inserted && fallback < 0) {
      it->second = static_cast<int>(position.size());
      position.push_back(p);
      on_curve.push_back(1);
    }
    return it->second;
  };

  OperandParts parts_a{&a, &near_a, &surface_a, 0, 0, {}, {}};
  OperandParts parts_b{&b, &near_b, &surface_b, na, static_cast<int>(a.faces.size() + surface_a.mesh.number_of_faces() +
                                                              surface_a.mesh.number_of_removed_faces()), {}, {}};
  for (OperandParts* parts : {&parts_a, &parts_b}) {
    SurfaceMesh& sm = parts->surface->mesh;
    std::vector<char> vertex_on_curve(sm.number_of_vertices() + sm.number_of_removed_vertices(), 0);
    for (EdgeIndex e : sm.edges())
      if (parts->surface->constrained[e]) {
        vertex_on_curve[sm.source(sm.halfedge(e)).idx()] = 1;
        vertex_on_curve[sm.target(sm.halfedge(e)).idx()] = 1;
      }
    parts->merged.assign(vertex_on_curve.size(), -1);
    for (VertexIndex v : sm.vertices()) {
      const int original = parts->surface->original[v];
      int id;
      if (vertex_on_curve[v.idx()]) {
        // a's curve points define the merged ids; b's must find theirs among them
        id = curve_vertex(sm.point(v), parts == &parts_a && original >= 0 ? original : -1);
        on_curve[id] = 1;
      } else {
        if (original < 0) return std::nullopt;  // a new point off every intersection edge: not expected
        id = parts->vertex_offset + original;
      }
      parts->merged[v.idx()] = id;
    }
  }
  // A curve point of b's that a lacks gets an id of its own: the edge maps below then disagree.

  for (OperandParts* parts : {&parts_a, &parts_b}) {
    SurfaceMesh& sm = parts->surface->mesh;
    for (EdgeIndex e : sm.edges()) {
      if (!parts->surface->constrained[e]) continue;
      for (HalfedgeIndex h : {sm.halfedge(e), sm.opposite(sm.halfedge(e))}) {
        if (sm.is_border(h)) return std::nullopt;  // an intersection on the near surface's border
        parts->third[edge_key(parts->merged[sm.source(h).idx()], parts->merged[sm.target(h).idx()])] =
            parts->merged[sm.target(sm.next(h)).idx()];
      }
    }
  }
  if (parts_a.third.size() != parts_b.third.size()) return std::nullopt;

  // Patches: faces connected across edges that are not intersection edges. Far faces touch no
  // intersection point, so faces sharing a vertex off the curves are in one patch; near faces are
  // also joined across their own edges (two curve points can span an edge that is not a curve's).
  const int nodes = parts_b.face_offset + static_cast<int>(b.faces.size() + surface_b.mesh.number_of_faces() +
                                                          surface_b.mesh.number_of_removed_faces());
  UnionFind patches(static_cast<std::size_t>(nodes));
  std::vector<int> vertex_node(position.size(), -1);
  auto join_at_vertex = [&](int vertex, int node) {
    if (on_curve[vertex]) return;
    if (vertex_node[vertex] < 0) vertex_node[vertex] = node;
    else patches.unite(vertex_node[vertex], node);
  };
  for (OperandParts* parts : {&parts_a, &parts_b}) {
    const Mesh& operand = *parts->operand;
    for (std::size_t f = 0; f < operand.faces.size(); ++f) {
      if ((*parts->near)[f]) continue;
      for (int k = 0; k < 3; ++k) join_at_vertex(parts->vertex_offset + operand.faces[f][k], parts->face_offset + static_cast<int>(f));
    }
    SurfaceMesh& sm = parts->surface->mesh;
    for (FaceIndex f : sm.faces()) {
      const int node = parts->near_node(f);
      for (HalfedgeIndex h : CGAL::halfedges_around_face(sm.halfedge(f), sm)) {
        join_at_vertex(parts->merged[sm.target(h).idx()], node);
        const HalfedgeIndex o = sm.opposite(h);
        if (!sm.is_border(o) && !parts->surface->constrained[sm.edge(h)]) patches.unite(node, parts->near_node(sm.face(o)));
      }
    }
  }

  // Votes: at each intersection edge, where the third vertex of each face holding it lies against
  // the other operand's wedge there. 1 inside, 2 outside; both is a contradiction.
  std::vector<std::uint8_t> vote(static_cast<std::size_t>(nodes), 0);
  for (OperandParts* parts : {&parts_a, &parts_b}) {
    const OperandParts& other = parts == &parts_a ? parts_b : parts_a;
    SurfaceMesh& sm = parts->surface->mesh;
    for (EdgeIndex e : sm.edges()) {
      if (!parts->surface->constrained[e]) continue;
      for (HalfedgeIndex h : {sm.halfedge(e), sm.opposite(sm.halfedge(e))}) {
        const int u = parts->merged[sm.source(h).idx()], v = parts->merged[sm.target(h).idx()];
        const int r = parts->merged[sm.target(sm.next(h)).idx()];
        const auto s1 = other.third.find(edge_key(u, v)), s2 = other.third.find(edge_key(v, u));
        if (s1 == other.third.end() || s2 == other.third.end()) return std::nullopt;
        const int where = wedge_side(position[u], position[v], position[s1->second], position[s2->second], position[r]);
        if (where >= 0) vote[patches.find(parts->near_node(sm.face(h)))] |= where == 1 ? 1 : 2;
      }
    }
  }

  // Keep a patch outside the other operand (union) or inside it (intersection). A patch without a
  // certain vote (no intersection edge: a shell apart, or an operand the other does not cut) asks
  // a point-in-solid test at a face's centroid, far faces first (they are off the other surface).
  std::vector<std::int8_t> keep(static_cast<std::size_t>(nodes), -1);
  for (int n = 0; n < nodes; ++n) {
    const int root = patches.find(n);
    if (root != n) continue;
    if (vote[n] == 3) return std::nullopt;
    if (vote[n] != 0) keep[n] = (vote[n] == 2) == unite ? 1 : 0;
  }
  std::unique_ptr<cgal::SolidSide> own_side[2];  // this Boolean's own tests of a and b, made when asked
  auto decide_by_point = [&](int root, int which_other, const Point& probe) {
    const cgal::SolidSide* side = nullptr;
    if (which_other == 1 && cache) {
      side = second_operand_side(*cache, b, probe);  // b is the same for every Boolean sharing the cache
    } else {
      if (!own_side[which_other]) own_side[which_other] = std::make_unique<cgal::SolidSide>(which_other == 0 ? a : b);
      if (own_side[which_other]->valid()) side = own_side[which_other].get();
    }
    if (!side) return false;
    const CGAL::Bounded_side s = (*side)(probe);
    if (s == CGAL::ON_BOUNDARY) return false;
    keep[root] = (s == CGAL::ON_UNBOUNDED_SIDE) == unite ? 1 : 0;
    return true;
  };
  auto centroid = [](const Point& p, const Point& q, const Point& r) {
    return Point((p.x() + q.x() + r.x()) / 3.0, (p.y() + q.y() + r.y()) / 3.0, (p.z() + q.z() + r.z()) / 3.0);
  };
  for (OperandParts* parts : {&parts_a, &parts_b}) {
    const int other = parts == &parts_a ? 1 : 0;
    const Mesh& operand = *parts->operand;
    for (std::size_t f = 0; f < operand.faces.size(); ++f) {
      if ((*parts->near)[f]) continue;
      const int root = patches.find(parts->face_offset + static_cast<int>(f));
      if (keep[root] >= 0) continue;
      const Face& t = operand.faces[f];
      if (!decide_by_point(root, other, centroid(position[parts->vertex_offset + t[0]], position[parts->vertex_offset + t[1]],
                                                 position[parts->vertex_offset + t[2]])))
        return std::nullopt;
    }
    SurfaceMesh& sm = parts->surface->mesh;
    for (FaceIndex f : sm.faces()) {
      const int root = patches.find(parts->near_node(f));
      if (keep[root] >= 0) continue;
      const HalfedgeIndex h = sm.halfedge(f);
      if (!decide_by_point(root, other, centroid(sm.point(sm.source(h)), sm.point(sm.target(h)), sm.point(sm.target(sm.next(h))))))
        return std::nullopt;
    }
  }

  // The kept faces, on merged ids.
  std::vector<Face> kept;
  kept.reserve(a.faces.size() + b.faces.size());
  for (OperandParts* parts : {&parts_a, &parts_b}) {
    const Mesh& operand = *parts->operand;
    for (std::size_t f = 0; f < operand.faces.size(); ++f)
      if (!(*parts->near)[f] && keep[patches.find(parts->face_offset + static_cast<int>(f))] == 1) {
        const Face& t = operand.faces[f];
        kept.push_back({parts->vertex_offset + t[0], parts->vertex_offset + t[1], parts->vertex_offset + t[2]});
      }
    SurfaceMesh& sm = parts->surface->mesh;
    for (FaceIndex f : sm.faces()) {
      if (keep[patches.find(parts->near_node(f))] != 1) continue;
      const HalfedgeIndex h = sm.halfedge(f);
      kept.push_back({parts->merged[sm.source(h).idx()], parts->merged[sm.target(h).idx()],
                      parts->merged[sm.target(sm.next(h)).idx()]});
    }
  }

  if (!manifold_where_patches_meet(kept, on_curve, parts_a.third)) return std::nullopt;
  return compacted(std::move(kept), position);
}

}  // namespace rotomill::fabrication_internal
