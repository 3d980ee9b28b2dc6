// SPDX-License-Identifier: GPL-3.0-or-later
// Rounding a solid to the single-precision coordinates of a binary STL, in the frame it is written
// in, and mending what the rounding turns over. Rounding moves each vertex by at most half a float
// step (a few nanometres at our sizes), so it can only make faces cross where the surface has
// features of that size: the sub-micron edges and caps that intersection curves leave where they
// pass close to a vertex or an edge of the other solid. Those are found, checked exactly on the
// rounded coordinates, and collapsed or flipped until the rounded solid is valid. The same local
// test checks the stock chain's solids after each rounded Boolean (is_valid_after_rounding).
// Kept in its own translation unit: CGAL's Polygon Mesh Processing headers compile slowly.
#include "fabrication/booleans.h"
#include "mesh/cgal_surface_mesh.h"
#include "rotomill/fabrication.h"
#include "rotomill/mesh.h"

#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <numeric>
#include <span>
#include <tuple>
#include <vector>

namespace rotomill {
namespace {

// x rounded to the nearest float. Through a volatile: GCC 12 at -O2 vectorises the round trip
// double -> float -> double of a point's coordinates and folds it away for some of them (seen
// here: x and y kept their doubles, only z was rounded).
double to_float(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

// Edges and altitudes below this many float steps at the solid's largest coordinate are where a
// rounding can make faces cross: about a micrometre at our sizes.
constexpr double kSmallFloatSteps = 256.0;

// A face's shortest edge (as its position k: edge k -> k+1) and its smallest altitude.
struct FaceShape {
  int shortest_edge = 0;
  double shortest = 0.0;
  double altitude = 0.0;
};

FaceShape face_shape(const Mesh& mesh, const Face& t) {
  FaceShape s;
  s.shortest = HUGE_VAL;
  for (int k = 0; k < 3; ++k) {
    const double length = (mesh.vertices[t[(k + 1) % 3]] - mesh.vertices[t[k]]).norm();
    if (length < s.shortest) s.shortest = length, s.shortest_edge = k;
  }
  s.altitude = cap_altitude(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
  return s;
}

// Whether two distinct faces meet anywhere but in the vertices and the edge they share, decided
// exactly on their coordinates (CGAL's rules for neighbouring faces). `degenerate` says which
// faces are flattened onto a line, decided once per face: a small face is tested against dozens of
// neighbours, and for a sliver the exact test is the slow one.
bool faces_cross(const Mesh& mesh, int face_f, int face_g, const std::vector<char>& degenerate) {
  const Face& f = mesh.faces[face_f];
  const Face& g = mesh.faces[face_g];
  using Kernel = cgal::Kernel;
  auto point = [&](int v) { return Kernel::Point_3(mesh.vertices[v].x(), mesh.vertices[v].y(), mesh.vertices[v].z()); };
  int shared = 0, kf = -1, kg = -1;  // the last shared vertex's position in each face
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (f[a] == g[b]) ++shared, kf = a, kg = b;
  // A face flattened onto a line is a defect of its own (rounding_defects flags it as
  // degenerate); CGAL's intersection tests are undefined for it (their preconditions).
  if (degenerate[face_f] || degenerate[face_g]) return false;
  // Shapes whose boxes are apart cannot meet.
  auto apart = [&](std::initializer_list<int> p, std::initializer_list<int> q) {
    return !fabrication_internal::boxes_meet(fabrication_internal::box_of_vertices(mesh, p),
                                            fabrication_internal::box_of_vertices(mesh, q));
  };
  const Kernel::Triangle_3 tf(point(f[0]), point(f[1]), point(f[2]));
  const Kernel::Triangle_3 tg(point(g[0]), point(g[1]), point(g[2]));
  switch (shared) {
    case 0: return !apart({f[0], f[1], f[2]}, {g[0], g[1], g[2]}) && CGAL::do_intersect(tf, tg);
    case 1: {  // only the common vertex may be common: test the opposite edges against the other face
      const int f1 = f[(kf + 1) % 3], f2 = f[(kf + 2) % 3], g1 = g[(kg + 1) % 3], g2 = g[(kg + 2) % 3];
      const bool f_edge_meets = !apart({f1, f2}, {g[0], g[1], g[2]}) && CGAL::do_intersect(Kernel::Segment_3(point(f1), point(f2)), tg);
      return f_edge_meets || (!apart({g1, g2}, {f[0], f[1], f[2]}) && CGAL::do_intersect(Kernel::Segment_3(point(g1), point(g2)), tf));
    }
    case 2: {  // folded onto each other: coplanar, apexes on the same side of the common edge
      int apex_f = -1, apex_g = -1;
      for (int v : f)
        if (std::find(g.begin(), g.end(), v) == g.end()) apex_f = v;
      for (int v : g)
        if (std::find(f.begin(), f.end(), v) == f.end()) apex_g = v;
      int u = -1, w = -1;
      for (int k = 0; k < 3; ++k)
        if (f[k] == apex_f) u = f[(k + 1) % 3], w = f[(k + 2) % 3];
      const auto pu = point(u), pw = point(w), pf = point(apex_f), pg = point(apex_g);
      return CGAL::orientation(pu, pw, pf, pg) == CGAL::COPLANAR && CGAL::coplanar_orientation(pu, pw, pf, pg) == CGAL::POSITIVE;
    }
    default: return true;  // the same triangle twice
  }
}

// Faces that take part in a defect of the rounded mesh: a degenerate face, a crossing with
// another face, or a vertex that landed on another one. Only the faces with an edge or an
// altitude below `small`, and those around the `mended` points (sorted), are tested, each against
// the faces within two rings of it: rounding by a float step cannot make faces cross away from
// such features. (Two sheets of the surface nanometres apart would cross too, but the plan's
// clearances and walls never bring sheets that close without cutting them into small features;
// the real-model regression checks every file whole.)
std::vector<char> rounding_defects(const Mesh& mesh, double small, const std::vector<Vec3>& mended = {}) {
  const int n = mesh.num_faces();
  std::vector<char> defect(n, 0);
  // Vertices on the same point: the STL cannot tell them apart.
  std::vector<int> order(mesh.num_vertices());
  std::iota(order.begin(), order.end(), 0);
  auto position_less = [&](int a, int b) { return fabrication_internal::position_before(mesh.vertices[a], mesh.vertices[b]); };
  std::sort(order.begin(), order.end(), position_less);
  std::vector<char> shared_point(mesh.num_vertices(), 0);
  for (std::size_t i = 1; i < order.size(); ++i)
    if (mesh.vertices[order[i]] == mesh.vertices[order[i - 1]]) shared_point[order[i]] = shared_point[order[i - 1]] = 1;
  std::vector<char> risky(n, 0), degenerate(n, 0);
  for (int f = 0; f < n; ++f) {
    const Face& t = mesh.faces[f];
    const FaceShape s = face_shape(mesh, t);
    const bool coincident = shared_point[t[0]] || shared_point[t[1]] || shared_point[t[2]];
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3& b = mesh.vertices[t[1]];
    const Vec3& c = mesh.vertices[t[2]];
    degenerate[f] = CGAL::collinear(cgal::Kernel::Point_3(a.x(), a.y(), a.z()), cgal::Kernel::Point_3(b.x(), b.y(), b.z()),
                                    cgal::Kernel::Point_3(c.x(), c.y(), c.z()));
    if (coincident || degenerate[f]) defect[f] = 1;
    risky[f] = defect[f] || s.shortest < small || s.altitude < small;
    for (int k = 0; k < 3 && !risky[f] && !mended.empty(); ++k)
      risky[f] = std::binary_search(mended.begin(), mended.end(), mesh.vertices[t[k]], fabrication_internal::position_before);
  }
  if (std::find(risky.begin(), risky.end(), 1) == risky.end()) return defect;
  // Each small face against every face within two rings of it.
  // Faces around each vertex, compressed: faces_of[first[v]] .. faces_of[first[v + 1] - 1].
  std::vector<int> first(mesh.num_vertices() + 1, 0), faces_of(3 * static_cast<std::size_t>(n));
  for (const Face& t : mesh.faces)
    for (int v : t) ++first[v + 1];
  for (int v = 0; v < mesh.num_vertices(); ++v) first[v + 1] += first[v];
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (int f = 0; f < n; ++f)
      for (int v : mesh.faces[f]) faces_of[fill[v]++] = f;
  }
  auto around = [&](int v) { return std::span<const int>(faces_of.data() + first[v], first[v + 1] - first[v]); };
  std::vector<int> mark(n, -1);  // the small face whose neighbourhood last visited it
  std::vector<int> ring1, ring2;
  for (int f = 0; f < n; ++f) {
    if (!risky[f]) continue;
    const Face& t = mesh.faces[f];
    ring1.clear();
    ring2.clear();
    mark[f] = f;
    for (int v : t)
      for (int g : around(v))
        if (mark[g] != f) mark[g] = f, ring1.push_back(g);
    for (int g : ring1) {
      ring2.push_back(g);
      for (int v : mesh.faces[g])
        for (int h : around(v))
          if (mark[h] != f) mark[h] = f, ring2.push_back(h);
    }
    for (int g : ring2)
      if (faces_cross(mesh, f, g, degenerate)) defect[f] = defect[g] = 1;
  }
  return defect;
}

}  // namespace

Mesh round_to_float_solid(Mesh solid, FloatRounding* report) {
  FloatRounding r;
  for (Vec3& p : solid.vertices) p = Vec3(to_float(p.x()), to_float(p.y()), to_float(p.z()));
  const double float_step = float_spacing(solid);
  // Features below this many float steps are tested; edges below a micrometre may be collapsed
  // (the surface moves by the edge's length, far below any milling tolerance), longer ones are
  // the long edges of caps, which are flipped instead.
  const double small = kSmallFloatSteps * float_step;
  const double collapsible = 1e-3;
  constexpr int kRounds = 8;
  for (int round = 0;; ++round) {
    const std::vector<char> defect = rounding_defects(solid, small);
    r.defective_faces = static_cast<int>(std::count(defect.begin(), defect.end(), 1));
    if (r.defective_faces == 0 || round == kRounds) break;
    std::vector<std::array<int, 2>> edges;
    std::vector<char> caps(defect.size(), 0);
    for (int f = 0; f < solid.num_faces(); ++f) {
      if (!defect[f]) continue;
      const Face& t = solid.faces[f];
      const FaceShape s = face_shape(solid, t);
      if (s.shortest < collapsible)
        edges.push_back({t[s.shortest_edge], t[(s.shortest_edge + 1) % 3]});
      else
        caps[f] = 1;
    }
    // Flips first: they keep the face indices, which the collapses renumber.
    const int flipped = flip_caps(solid, collapsible, &caps);
    const int collapsed = collapse_marked_edges(solid, std::move(edges));
    r.flipped += flipped;
    r.collapsed += collapsed;
    if (flipped + collapsed == 0) break;
  }
  if (report) *report = r;
  return solid;
}

namespace fabrication_internal {

bool is_valid_after_rounding(const Mesh& solid, const std::vector<Vec3>& mended) {
  const std::vector<char> defect = rounding_defects(solid, kSmallFloatSteps * float_spacing(solid), mended);
  return std::find(defect.begin(), defect.end(), 1) == defect.end();
}

}  // namespace fabrication_internal
}  // namespace rotomill
