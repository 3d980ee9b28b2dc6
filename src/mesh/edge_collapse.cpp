// SPDX-License-Identifier: GPL-3.0-or-later
// Edge collapse for edges too short to survive a file format's precision (binary STL stores
// floats), so that a closed manifold mesh stays closed and manifold once written and read back.
#include "rotomill/mesh.h"

#include <algorithm>
#include <functional>
#include <vector>

namespace rotomill {

int collapse_edges(Mesh& mesh, const std::function<bool(const Vec3&, const Vec3&)>& collapse) {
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
        if (!collapse(mesh.vertices[keep], mesh.vertices[gone])) continue;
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
        // No remaining face of `gone` may turn over or collapse when it moves onto `keep`.
        bool flips = false;
        for (int g : faces_of[gone]) {
          if (!face_alive[g] || g == shared_faces[0] || g == shared_faces[1]) continue;
          Face moved = mesh.faces[g];
          for (int& v : moved)
            if (v == gone) v = keep;
          if (normal(moved).dot(normal(mesh.faces[g])) <= 0.0) flips = true;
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

}  // namespace rotomill
