// SPDX-License-Identifier: GPL-3.0-or-later
// Edge collapses and flips for features too small to survive a file format's precision (binary
// STL stores floats): needles lose their short edge, caps their long one, so that a closed
// manifold solid stays closed, manifold and free of self-intersections once written and read back.
#include "rotomill/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

namespace rotomill {

namespace {

// The collapses of collapse_edges and collapse_marked_edges; `collapse(keep, gone)` on indices.
int collapse_where(Mesh& mesh, const std::function<bool(int, int)>& collapse, const CollapseLimits& limits = {}) {
  const int n = mesh.num_vertices();
  std::vector<std::vector<int>> faces_of(n);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int v : mesh.faces[f]) faces_of[v].push_back(f);
  std::vector<char> face_alive(mesh.faces.size(), 1);
  auto ring = [&](int v) {  // vertices sharing a live face with v, sorted
    std::vector<int> r;
    for (int f : faces_of[v])
      if (face_alive[f])
        for (int w : mesh.faces[f])
          if (w != v) r.push_back(w);
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    return r;
  };
  auto normal = [&](const Face& t) {
    return (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
  };
  int collapsed = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int f = 0; f < mesh.num_faces(); ++f) {
      if (!face_alive[f]) continue;
      for (int k = 0; k < 3 && face_alive[f]; ++k) {
        const int keep = mesh.faces[f][k], gone = mesh.faces[f][(k + 1) % 3];
        if (!collapse(keep, gone)) continue;
        // Link condition: the two vertices share exactly the two apexes of the edge's faces, so
        // the collapse keeps the surface a manifold.
        std::vector<int> shared_faces;
        for (int g : faces_of[gone])
          if (face_alive[g] && std::find(mesh.faces[g].begin(), mesh.faces[g].end(), keep) != mesh.faces[g].end())
            shared_faces.push_back(g);
        if (shared_faces.size() != 2) continue;
        const std::vector<int> a = ring(keep), b = ring(gone);
        std::vector<int> common;
        std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
        if (common.size() != 2) continue;
        // No edge that `gone` leaves to `keep` may come out longer than limits.max_edge.
        bool long_edge = false;
        for (const int w : b) long_edge = long_edge || (mesh.vertices[w] - mesh.vertices[keep]).norm() > limits.max_edge;
        if (long_edge) continue;
        // No remaining face of `gone` may turn over or collapse when it moves onto `keep`.
        bool flips = false;
        for (int g : faces_of[gone]) {
          if (!face_alive[g] || g == shared_faces[0] || g == shared_faces[1]) continue;
          Face moved = mesh.faces[g];
          for (int& v : moved)
            if (v == gone) v = keep;
          const Vec3 after = normal(moved), before = normal(mesh.faces[g]);
          // turned over (dot <= 0), or further than the limits allow
          if (after.dot(before) <= std::max(0.0, limits.min_cos) * after.norm() * before.norm()) flips = true;
          if (limits.min_altitude_ratio > 0.0) {
            const Vec3 &p = mesh.vertices[moved[0]], &q = mesh.vertices[moved[1]], &r = mesh.vertices[moved[2]];
            const double longest = std::max({(q - p).norm(), (r - q).norm(), (p - r).norm()});
            if (cap_altitude(p, q, r) < limits.min_altitude_ratio * longest) flips = true;
          }
        }
        if (flips) continue;
        for (int g : shared_faces) face_alive[g] = 0;
        for (int g : faces_of[gone]) {
          if (!face_alive[g]) continue;
          for (int& v : mesh.faces[g])
            if (v == gone) v = keep;
          faces_of[keep].push_back(g);
        }
        faces_of[gone].clear();
        ++collapsed;
        changed = true;
      }
    }
  }
  if (collapsed == 0) return 0;
  std::vector<Face> kept;
  kept.reserve(mesh.faces.size());
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (face_alive[f]) kept.push_back(mesh.faces[f]);
  mesh.faces = std::move(kept);
  remove_unreferenced_vertices(mesh);
  return collapsed;
}

}  // namespace

int collapse_edges(Mesh& mesh, const std::function<bool(const Vec3&, const Vec3&)>& collapse, const CollapseLimits& limits) {
  return collapse_where(
      mesh, [&](int keep, int gone) { return collapse(mesh.vertices[keep], mesh.vertices[gone]); }, limits);
}

int collapse_marked_edges(Mesh& mesh, std::vector<std::array<int, 2>> edges) {
  for (auto& e : edges)
    if (e[0] > e[1]) std::swap(e[0], e[1]);
  std::sort(edges.begin(), edges.end());
  return collapse_where(mesh, [&](int keep, int gone) {
    return std::binary_search(edges.begin(), edges.end(), std::array<int, 2>{std::min(keep, gone), std::max(keep, gone)});
  });
}

double cap_altitude(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  return longest > 0.0 ? (b - a).cross(c - a).norm() / longest : 0.0;
}

double float_spacing(const Mesh& mesh) {
  double largest = 1.0;
  for (const Vec3& p : mesh.vertices) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  return std::ldexp(1.0, std::ilogb(largest) - 23);  // floats carry 24 significant bits
}

int flip_caps(Mesh& mesh, double min_altitude, const std::vector<char>* only) {
  auto normal = [&](int a, int b, int c) {
    return (mesh.vertices[b] - mesh.vertices[a]).cross(mesh.vertices[c] - mesh.vertices[a]);
  };
  auto altitude = [&](int a, int b, int c) { return cap_altitude(mesh.vertices[a], mesh.vertices[b], mesh.vertices[c]); };
  auto is_cap = [&](int f) {
    if (only && !(*only)[f]) return false;
    const Face& t = mesh.faces[f];
    return altitude(t[0], t[1], t[2]) < min_altitude;
  };
  // Caps are rare, and only they ever flip (a flip never makes a new cap, below): the faces
  // around their vertices are all the adjacency needed, kept up to date through the flips.
  std::vector<int> caps;
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (is_cap(f)) caps.push_back(f);
  if (caps.empty()) return 0;
  std::vector<int> slot(mesh.vertices.size(), -1);  // tracked vertex -> its entry in faces_at
  std::vector<std::vector<int>> faces_at;
  for (int f : caps)
    for (int v : mesh.faces[f])
      if (slot[v] < 0) slot[v] = static_cast<int>(faces_at.size()), faces_at.emplace_back();
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int v : mesh.faces[f])
      if (slot[v] >= 0) faces_at[slot[v]].push_back(f);
  auto has_directed = [&](int f, int a, int b) {
    const Face& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] == a && t[(k + 1) % 3] == b) return true;
    return false;
  };
  auto face_with_edge = [&](int a, int b) {  // the face with directed edge a -> b (a tracked), or -1
    for (int f : faces_at[slot[a]])
      if (has_directed(f, a, b)) return f;
    return -1;
  };
  auto has_edge = [&](int a, int b) {  // a tracked
    for (int f : faces_at[slot[a]])
      if (has_directed(f, a, b) || has_directed(f, b, a)) return true;
    return false;
  };
  auto move_face = [&](int f, int from, int to) {  // face f lost vertex `from` and gained `to`
    if (slot[from] >= 0) {
      std::vector<int>& list = faces_at[slot[from]];
      list.erase(std::find(list.begin(), list.end(), f));
    }
    if (slot[to] >= 0) faces_at[slot[to]].push_back(f);
  };
  int flips = 0;
  // Passes over the caps; within one pass a face takes part in one flip at most.
  for (int pass = 0; pass < 8; ++pass) {
    std::vector<char> touched(mesh.faces.size(), 0);
    int flipped = 0;
    for (int f : caps) {
      if (touched[f] || !is_cap(f)) continue;
      // The longest edge (u, v) and the apex p, in the face's own order u -> v -> p.
      int k_long = 0;
      double longest = -1.0;
      for (int k = 0; k < 3; ++k) {
        const double length = (mesh.vertices[mesh.faces[f][(k + 1) % 3]] - mesh.vertices[mesh.faces[f][k]]).norm();
        if (length > longest) longest = length, k_long = k;
      }
      const int u = mesh.faces[f][k_long], v = mesh.faces[f][(k_long + 1) % 3], p = mesh.faces[f][(k_long + 2) % 3];
      const int g = face_with_edge(v, u);
      if (g < 0 || touched[g]) continue;
      int w = -1;
      for (int x : mesh.faces[g])
        if (x != u && x != v) w = x;
      if (w < 0 || w == p || has_edge(p, w)) continue;
      // The apex must lie over the inside of the edge: both new faces keep the neighbour's side.
      const Vec3 n = normal(v, u, w);
      if (normal(u, w, p).dot(n) <= 0.0 || normal(w, v, p).dot(n) <= 0.0) continue;
      // Nor may a new face be a cap itself: flips would then chase each other around.
      if (std::min(altitude(u, w, p), altitude(w, v, p)) < min_altitude) continue;
      mesh.faces[f] = {u, w, p};
      mesh.faces[g] = {w, v, p};
      move_face(f, v, w);
      move_face(g, u, p);
      touched[f] = touched[g] = 1;
      ++flipped;
    }
    flips += flipped;
    if (flipped == 0) break;
  }
  return flips;
}

}  // namespace rotomill
