// Boundary smoothing: the cut. Places one crossing on every edge whose end labels differ (the
// zero of the difference of the two charts' interpolated scores), snaps crossings near a vertex,
// enforces the quality bound by further snapping, and splits each face into at most three
// triangles. Method: docs/boundary_smoothing.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "boundary_detail.h"

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <deque>

namespace rotomill::boundary_detail {
namespace {

enum class Kind : std::uint8_t { none, at_a, at_b, inside };

struct Crossing {
  Kind kind = Kind::none;
  double t = 0.0;  // position along ends (a -> b) when inside
};

// One output triangle of a face: point keys (< #V: input vertex; #V + e: crossing on edge e).
struct Piece {
  std::array<int, 3> key;
  int label;
};

// The pieces of one face: either the whole face (whole = true, one label) or 2..3 triangles.
struct FacePieces {
  bool whole = true;
  int label = -1;
  int count = 0;
  std::array<Piece, 3> piece;
};

class Cutter {
 public:
  Cutter(const InputModel& in, const std::vector<char>& pinned, const std::vector<int>& label,
         const ScoreField& scores, const BoundarySmoothingOptions& options)
      : in_(in), mesh_(*in.mesh), pinned_(pinned), label_(label), scores_(scores), options_(options),
        nv_(mesh_.num_vertices()) {}

  CutResult run() {
    CutResult result;
    const int nf = mesh_.num_faces();
    for (int f = 0; f < nf; ++f) {
      const int l0 = corner_label(f, 0), l1 = corner_label(f, 1), l2 = corner_label(f, 2);
      if (l0 != l1 && l1 != l2 && l0 != l2) result.three_label_faces.push_back(f);
    }
    if (!result.three_label_faces.empty()) return result;
    place_crossings(result.crossings_snapped);
    enforce_quality(result.crossings_snapped);
    assemble(result);
    return result;
  }

 private:
  [[nodiscard]] int corner_label(int f, int slot) const {
    const int v = mesh_.faces[f][slot];
    return pinned_[v] ? in_.chart[f] : label_[v];
  }
  [[nodiscard]] double corner_score(int f, int v, int c) const {
    if (pinned_[v]) return c == in_.chart[f] ? 1.0 : 0.0;
    return scores_.get(v, c);
  }
  [[nodiscard]] static int slot_of(const Face& t, int v) { return t[0] == v ? 0 : (t[1] == v ? 1 : 2); }

  void place_crossings(int& snapped) {
    const int ne = in_.edges.num_edges();
    const double tau = options_.snap_threshold;
    cross_.assign(ne, Crossing{});
    for (int e = 0; e < ne; ++e) {
      const int a = in_.edges.ends[e][0], b = in_.edges.ends[e][1];
      const int f0 = in_.edges.sides[e][0], f1 = in_.edges.sides[e][1];
      const Face& t0 = mesh_.faces[f0];
      const Face& t1 = mesh_.faces[f1];
      const int la0 = corner_label(f0, slot_of(t0, a)), lb0 = corner_label(f0, slot_of(t0, b));
      const int la1 = corner_label(f1, slot_of(t1, a)), lb1 = corner_label(f1, slot_of(t1, b));
      Crossing& x = cross_[e];
      if (la0 != la1 || lb0 != lb1) {
        // The faces disagree at a pinned end: the edge is an input boundary edge there. Its
        // crossing (if any side needs one) is at the free end, so that the pinned vertex keeps
        // its charts along this edge; two pinned ends keep the edge as it is.
        if (pinned_[a] && pinned_[b]) x.kind = Kind::none;
        else x.kind = pinned_[a] ? Kind::at_b : Kind::at_a;
        continue;
      }
      if (la0 == lb0) continue;
      // Zero of d = s_P - s_Q along the edge (d(a) >= 0 >= d(b) since P, Q are the argmaxes).
      const int p = la0, q = lb0;
      const double da = corner_score(f0, a, p) - corner_score(f0, a, q);
      const double db = corner_score(f0, b, p) - corner_score(f0, b, q);
      double t = (da - db) > 0.0 ? da / (da - db) : 0.5;
      t = std::clamp(t, 0.0, 1.0);
      x.t = t;
      if (t <= tau) x.kind = Kind::at_a;
      else if (t >= 1.0 - tau) x.kind = Kind::at_b;
      else x.kind = Kind::inside;
      if (x.kind != Kind::inside && t > 0.0 && t < 1.0) ++snapped;
    }
  }

  [[nodiscard]] int point_key(int e) const {
    switch (cross_[e].kind) {
      case Kind::at_a: return in_.edges.ends[e][0];
      case Kind::at_b: return in_.edges.ends[e][1];
      case Kind::inside: return nv_ + e;
      case Kind::none: break;
    }
    assert(false && "a face sees different end labels on an edge without crossing");
    return in_.edges.ends[e][0];
  }

  [[nodiscard]] Vec3 position(int key) const {
    if (key < nv_) return mesh_.vertices[key];
    const int e = key - nv_;
    const double t = cross_[e].t;
    return (1.0 - t) * mesh_.vertices[in_.edges.ends[e][0]] + t * mesh_.vertices[in_.edges.ends[e][1]];
  }

  [[nodiscard]] double tri_min_angle(const std::array<int, 3>& k) const {
    return min_angle_deg(position(k[0]), position(k[1]), position(k[2]));
  }

  // Splits face f by its corner labels (at most two distinct here).
  [[nodiscard]] FacePieces pieces(int f) const {
    FacePieces out;
    const Face& t = mesh_.faces[f];
    const std::array<int, 3> l = {corner_label(f, 0), corner_label(f, 1), corner_label(f, 2)};
    if (l[0] == l[1] && l[1] == l[2]) {
      out.label = l[0];
      return out;
    }
    const int k = l[0] == l[1] ? 2 : (l[0] == l[2] ? 1 : 0);  // the odd corner
    const int p = l[k], q = l[(k + 1) % 3];
    const int vk = t[k], vk1 = t[(k + 1) % 3], vk2 = t[(k + 2) % 3];
    const int p1 = point_key(in_.edges.face_edge[f][k]);            // on vk -> vk1
    const int p2 = point_key(in_.edges.face_edge[f][(k + 2) % 3]);  // on vk2 -> vk
    // Corner polygon [vk, p1, p2] (label p) and the rest [p1, vk1, vk2, p2] (label q).
    const bool corner_gone = p1 == vk || p2 == vk;
    if (!corner_gone && p1 == vk1 && p2 == vk2) {
      out.label = p;  // the crossings sit on the far vertices: the whole face is p
      return out;
    }
    if (corner_gone) {
      out.label = q;  // a degenerate corner: the whole face is q ...
      if (p1 == vk && p2 == vk) return out;
      // ... split only by the one crossing that is not at vk, which lies on the far part.
      if (p1 == vk && p2 == vk2) return out;
      if (p2 == vk && p1 == vk1) return out;
      out.whole = false;
      if (p1 == vk) {
        // [vk, vk1, vk2, p2] with p2 inside edge vk2 -> vk.
        add_quad(out, {vk, vk1, vk2, p2}, q);
      } else {
        // [p1, vk1, vk2, vk] with p1 inside edge vk -> vk1.
        add_quad(out, {p1, vk1, vk2, vk}, q);
      }
      return out;
    }
    out.whole = false;
    out.piece[out.count++] = Piece{{vk, p1, p2}, p};
    if (p1 == vk1) {
      out.piece[out.count++] = Piece{{vk1, vk2, p2}, q};
    } else if (p2 == vk2) {
      out.piece[out.count++] = Piece{{p1, vk1, vk2}, q};
    } else {
      add_quad(out, {p1, vk1, vk2, p2}, q);
    }
    return out;
  }

  // Appends the better (larger smallest angle) of the two triangulations of a convex quad.
  void add_quad(FacePieces& out, const std::array<int, 4>& q, int label) const {
    const std::array<int, 3> a0 = {q[0], q[1], q[2]}, a1 = {q[0], q[2], q[3]};
    const std::array<int, 3> b0 = {q[1], q[2], q[3]}, b1 = {q[1], q[3], q[0]};
    const double a = std::min(tri_min_angle(a0), tri_min_angle(a1));
    const double b = std::min(tri_min_angle(b0), tri_min_angle(b1));
    if (a >= b) {
      out.piece[out.count++] = Piece{a0, label};
      out.piece[out.count++] = Piece{a1, label};
    } else {
      out.piece[out.count++] = Piece{b0, label};
      out.piece[out.count++] = Piece{b1, label};
    }
  }

  [[nodiscard]] bool acceptable(int f, const FacePieces& fp) const {
    if (fp.whole) return true;
    const double angle_bound = std::min(options_.min_angle_deg, in_.face_min_angle[f]) - 1e-9;
    // The area floor of 1e-9 of the parent holds even when the caller sets the fraction to 0.
    const double area_bound = std::max(options_.min_area_fraction, 1e-9) * in_.face_area[f] * (1.0 - 1e-12);
    for (int i = 0; i < fp.count; ++i) {
      const Vec3 a = position(fp.piece[i].key[0]), b = position(fp.piece[i].key[1]), c = position(fp.piece[i].key[2]);
      if (min_angle_deg(a, b, c) < angle_bound) return false;
      if (0.5 * (b - a).cross(c - a).norm() < area_bound) return false;
    }
    return true;
  }

  // Snaps crossings (the one that moves least first) until every split face meets the bound.
  // Each crossing snaps at most once and a face with all its crossings on vertices is whole, so
  // this terminates.
  void enforce_quality(int& snapped) {
    const int nf = mesh_.num_faces();
    std::deque<int> queue;
    std::vector<char> queued(nf, 0);
    for (int f = 0; f < nf; ++f)
      if (corner_label(f, 0) != corner_label(f, 1) || corner_label(f, 1) != corner_label(f, 2)) {
        queue.push_back(f);
        queued[f] = 1;
      }
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      queued[f] = 0;
      if (acceptable(f, pieces(f))) continue;
      int best = -1;
      double best_move = 0.0;
      for (int slot = 0; slot < 3; ++slot) {
        const int e = in_.edges.face_edge[f][slot];
        if (cross_[e].kind != Kind::inside) continue;
        const double len = (mesh_.vertices[in_.edges.ends[e][1]] - mesh_.vertices[in_.edges.ends[e][0]]).norm();
        const double move = std::min(cross_[e].t, 1.0 - cross_[e].t) * len;
        if (best < 0 || move < best_move) {
          best = e;
          best_move = move;
        }
      }
      if (best < 0) continue;  // nothing left to snap (a degenerate parent face)
      cross_[best].kind = cross_[best].t <= 0.5 ? Kind::at_a : Kind::at_b;
      ++snapped;
      for (int side : in_.edges.sides[best])
        if (!queued[side]) {
          queued[side] = 1;
          queue.push_back(side);
        }
    }
  }

  void assemble(CutResult& result) const {
    SmoothedCharts& out = result.out;
    const int nf = mesh_.num_faces(), ne = in_.edges.num_edges();
    std::vector<int> new_id(ne, -1);
    out.mesh.vertices = mesh_.vertices;
    out.vertex_origin.resize(nv_);
    for (int v = 0; v < nv_; ++v) {
      if (in_.vertex_faces.size(v) == 0) continue;
      const int f = in_.vertex_faces.items[in_.vertex_faces.begin(v)];
      out.vertex_origin[v].face = f;
      out.vertex_origin[v].barycentric[slot_of(mesh_.faces[f], v)] = 1.0;
    }
    for (int e = 0; e < ne; ++e) {
      if (cross_[e].kind != Kind::inside) continue;
      new_id[e] = out.mesh.num_vertices();
      out.mesh.vertices.push_back(position(nv_ + e));
      result.new_vertex_edge.push_back(e);
      SurfacePoint sp;
      sp.face = in_.edges.sides[e][0];
      const Face& t = mesh_.faces[sp.face];
      sp.barycentric[slot_of(t, in_.edges.ends[e][0])] = 1.0 - cross_[e].t;
      sp.barycentric[slot_of(t, in_.edges.ends[e][1])] = cross_[e].t;
      out.vertex_origin.push_back(sp);
    }
    auto id = [&](int key) { return key < nv_ ? key : new_id[key - nv_]; };
    out.mesh.faces.reserve(nf + nf / 8);
    out.face_chart.reserve(nf + nf / 8);
    out.parent_face.reserve(nf + nf / 8);
    for (int f = 0; f < nf; ++f) {
      const FacePieces fp = pieces(f);
      if (fp.whole) {
        out.mesh.faces.push_back(mesh_.faces[f]);
        out.face_chart.push_back(fp.label);
        out.parent_face.push_back(f);
        continue;
      }
      ++result.faces_split;
      for (int i = 0; i < fp.count; ++i) {
        const Piece& pc = fp.piece[i];
        out.mesh.faces.push_back({id(pc.key[0]), id(pc.key[1]), id(pc.key[2])});
        out.face_chart.push_back(pc.label);
        out.parent_face.push_back(f);
      }
    }
  }

  const InputModel& in_;
  const Mesh& mesh_;
  const std::vector<char>& pinned_;
  const std::vector<int>& label_;
  const ScoreField& scores_;
  const BoundarySmoothingOptions& options_;
  const int nv_;
  std::vector<Crossing> cross_;
};

}  // namespace

CutResult cut_along_labels(const InputModel& in, const std::vector<char>& pinned, const std::vector<int>& label,
                           const ScoreField& scores, const BoundarySmoothingOptions& options) {
  return Cutter(in, pinned, label, scores, options).run();
}

}  // namespace rotomill::boundary_detail
