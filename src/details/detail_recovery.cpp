// SPDX-License-Identifier: GPL-3.0-or-later
// Detail recovery (paper section 3.4): Laplacian surface reconstruction (O. Sorkine, "Differential
// representations for mesh processing", 2006) on the refined connectivity, constrained to keep
// every face a height field for its label direction (A. Muntoni et al., "Axis-aligned
// height-field block decomposition of 3D shapes", 2018). See docs/details.md.
#include "rotomill/details.h"
#include "details/block_ldlt.h"
#include "details/coupled_blocks.h"
#include "details/nearest_distance.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>

namespace rotomill {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Height-field value of one face: unit normal . d, and its gradient with respect to the three
// vertex positions (9 values, vertex-major). `ref_area2` (twice a reference area) replaces |n|
// for a (near) degenerate face so that it still gets a usable direction to move.
struct FaceConstraint {
  double h = 0.0;
  bool degenerate = false;
  std::array<Vec3, 3> grad;
};

FaceConstraint face_constraint(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double ref_area2) {
  FaceConstraint out;
  const Vec3 u = b - a, v = c - a;
  const Vec3 n = u.cross(v);
  const double len = n.norm();
  Vec3 e;
  if (len > 1e-12 * std::max(ref_area2, 1e-300) && len > 0.0) {
    const Vec3 nh = n / len;
    out.h = nh.dot(d);
    e = (d - out.h * nh) / len;  // d(n^ . d) = e . dn
  } else {
    out.degenerate = true;
    const double scale = std::max(ref_area2, 1e-300);
    out.h = n.dot(d) / scale;
    e = d / scale;
  }
  out.grad[1] = v.cross(e);  // d/db of e.(u x v)
  out.grad[2] = e.cross(u);  // d/dc
  out.grad[0] = -(out.grad[1] + out.grad[2]);
  return out;
}

double face_area2(const Mesh& m, const std::vector<Vec3>& x, int f) {
  const Face& fc = m.faces[f];
  return (x[fc[1]] - x[fc[0]]).cross(x[fc[2]] - x[fc[0]]).norm();
}

using SparseMatrix = Eigen::SparseMatrix<double>;

}  // namespace

namespace details_internal {

// M = L^T L links vertices up to two rings apart and a constraint the three vertices of its face,
// so the blocks of M's pattern are independent systems. Ordering each block's vertex graph keeps a
// vertex's three unknowns together; AMD on the 3n unknowns fills a little less but costs more to
// order than that saves (docs/details.md).
std::vector<std::vector<int>> coupled_blocks(const Eigen::SparseMatrix<double>& coupling, const std::vector<int>& region,
                                             std::vector<int>& local, std::vector<int>& block_of) {
  std::vector<std::vector<int>> blocks;
  for (int seed : region) {
    if (block_of[seed] >= 0) continue;
    const int id = static_cast<int>(blocks.size());
    std::vector<int> members{seed};
    block_of[seed] = id;
    for (std::size_t i = 0; i < members.size(); ++i)
      for (Eigen::SparseMatrix<double>::InnerIterator it(coupling, members[i]); it; ++it) {
        const int j = static_cast<int>(it.row());
        if (local[j] >= 0 && block_of[j] < 0) {
          block_of[j] = id;
          members.push_back(j);
        }
      }
    blocks.push_back(std::move(members));
  }
  std::stable_sort(blocks.begin(), blocks.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    std::vector<int>& members = blocks[b];
    const int n = static_cast<int>(members.size());
    for (int i = 0; i < n; ++i) {
      local[members[i]] = i;
      block_of[members[i]] = static_cast<int>(b);
    }
    if (n < 3) continue;
    std::vector<Eigen::Triplet<double>> pattern;
    for (int i = 0; i < n; ++i)
      for (Eigen::SparseMatrix<double>::InnerIterator it(coupling, members[i]); it; ++it)
        if (local[it.row()] >= 0) pattern.emplace_back(local[it.row()], i, 1.0);
    SparseMatrix graph(n, n);
    graph.setFromTriplets(pattern.begin(), pattern.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
    Eigen::AMDOrdering<int>()(graph, order);  // order.indices()[k]: the k-th vertex to eliminate
    std::vector<int> sorted(n);
    for (int k = 0; k < n; ++k) sorted[k] = members[order.indices()[k]];
    members = std::move(sorted);
    for (int i = 0; i < n; ++i) local[members[i]] = i;
  }
  return blocks;
}

}  // namespace details_internal

std::vector<Vec3> detail_targets(const Mesh& model, const std::vector<SurfacePoint>& vertex_origin) {
  std::vector<Vec3> out(vertex_origin.size());
  for (std::size_t v = 0; v < vertex_origin.size(); ++v) {
    const SurfacePoint& sp = vertex_origin[v];
    if (sp.face < 0 || sp.face >= model.num_faces())
      throw Error("detail_targets: vertex " + std::to_string(v) + " has origin face " + std::to_string(sp.face) +
                  " outside the model's " + std::to_string(model.num_faces()) + " faces");
    const Face& f = model.faces[sp.face];
    out[v] = sp.barycentric[0] * model.vertices[f[0]] + sp.barycentric[1] * model.vertices[f[1]] +
             sp.barycentric[2] * model.vertices[f[2]];
  }
  return out;
}

std::vector<int> height_field_violations(const Mesh& mesh, const std::vector<int>& face_label,
                                         const std::vector<Vec3>& label_dirs, double min_draft_angle_deg) {
  const double s0 = std::sin(min_draft_angle_deg * kDegToRad);
  std::vector<int> out;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& fc = mesh.faces[f];
    const Vec3 n = (mesh.vertices[fc[1]] - mesh.vertices[fc[0]]).cross(mesh.vertices[fc[2]] - mesh.vertices[fc[0]]);
    const double len = n.norm();
    const Vec3 d = label_dirs.at(face_label.at(f)).normalized();
    if (!(len > 0.0) || n.dot(d) / len < s0) out.push_back(f);
  }
  return out;
}

DetailResult recover_details(const Mesh& refined, const std::vector<Vec3>& targets, const std::vector<int>& face_label,
                             const std::vector<Vec3>& label_dirs, const DetailOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int nv = refined.num_vertices(), nf = refined.num_faces();
  if (static_cast<int>(targets.size()) != nv)
    throw InputError("recover_details: " + std::to_string(targets.size()) + " detail targets for " +
                     std::to_string(nv) + " vertices");
  if (static_cast<int>(face_label.size()) != nf)
    throw InputError("recover_details: " + std::to_string(face_label.size()) + " face labels for " +
                     std::to_string(nf) + " faces");
  std::vector<Vec3> dirs(label_dirs.size());
  for (std::size_t k = 0; k < label_dirs.size(); ++k) {
    const double len = label_dirs[k].norm();
    if (!(len > 0.0) || !std::isfinite(len)) throw InputError("recover_details: label direction " + std::to_string(k) + " is not a valid vector");
    dirs[k] = label_dirs[k] / len;
  }
  for (int f = 0; f < nf; ++f)
    if (face_label[f] < 0 || face_label[f] >= static_cast<int>(dirs.size()))
      throw InputError("recover_details: face " + std::to_string(f) + " has label " + std::to_string(face_label[f]) +
                       " outside the " + std::to_string(dirs.size()) + " label directions");
  if (!(options.min_draft_angle_deg >= 0.0 && options.min_draft_angle_deg < 90.0))
    throw InputError("recover_details: min_draft_angle_deg must be in [0, 90)");
  if (!(options.margin_deg >= 0.0 && options.min_draft_angle_deg + options.margin_deg < 90.0))
    throw InputError("recover_details: margin_deg must be >= 0 with min_draft + margin < 90");
  if (!(options.anchor_weight > 0.0) || !(options.penalty_weight > 0.0) || !(options.penalty_growth >= 1.0) ||
      options.support_rings < 1 || options.max_iterations < 0 || options.fallback_rounds < 0)
    throw InputError("recover_details: option out of range");

  const double s0 = std::sin(options.min_draft_angle_deg * kDegToRad);
  const double s1 = std::sin((options.min_draft_angle_deg + options.margin_deg) * kDegToRad);
  const double band = std::max(s1 - s0, 1e-3);  // constrained faces stay in the active set below s1 + band

  DetailResult result;
  result.restored.faces = refined.faces;
  std::vector<Vec3> x = targets;
  const std::vector<Vec3>& smooth = refined.vertices;

  std::vector<double> ref_area2(nf);
  for (int f = 0; f < nf; ++f) ref_area2[f] = face_area2(refined, smooth, f);
  const double edge = std::max(mean_edge_length(refined), 1e-300);

  auto constraint = [&](int f) {
    const Face& fc = refined.faces[f];
    return face_constraint(x[fc[0]], x[fc[1]], x[fc[2]], dirs[face_label[f]], ref_area2[f]);
  };
  auto violating = [&](const FaceConstraint& c) { return c.degenerate || c.h < s0; };

  std::vector<char> ever_active(nf, 0);
  std::vector<char> excluded(nf, 0);  // faces given up on: left unconstrained (see the second pass below)
  std::vector<double> mu(nf, 0.0);
  std::vector<FaceConstraint> fcs(nf);
  auto evaluate = [&]() {
    return tbb::parallel_reduce(
        tbb::blocked_range<int>(0, nf, 4096), 0,
        [&](const tbb::blocked_range<int>& range, int count) {
          for (int f = range.begin(); f < range.end(); ++f) {
            fcs[f] = constraint(f);
            if (violating(fcs[f])) ++count;
          }
          return count;
        },
        std::plus<>());
  };
  result.violating_faces_before = evaluate();

  if (result.violating_faces_before > 0) {
    const auto rings = vertex_neighbors(refined);
    std::vector<std::vector<int>> vertex_faces(nv);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vertex_faces[refined.faces[f][k]].push_back(f);

    // M = L^T L + w_a^2 I with the uniform Laplacian L = I - D^-1 A of the refined connectivity.
    Eigen::SparseMatrix<double> lap(nv, nv);
    {
      std::vector<Eigen::Triplet<double>> trip;
      for (int v = 0; v < nv; ++v) {
        trip.emplace_back(v, v, 1.0);
        const double w = rings[v].empty() ? 0.0 : 1.0 / static_cast<double>(rings[v].size());
        for (int j : rings[v]) trip.emplace_back(v, j, -w);
      }
      lap.setFromTriplets(trip.begin(), trip.end());
    }
    Eigen::SparseMatrix<double> mmat = lap.transpose() * lap;
    {
      Eigen::SparseMatrix<double> id(nv, nv);
      id.setIdentity();
      mmat += (options.anchor_weight * options.anchor_weight) * id;
    }
    mmat.makeCompressed();

    std::vector<int> local(nv, -1), block_of(nv, -1);
    std::vector<int> region;
    auto penalty_iterations = [&]() {
    for (int it = 0; it < options.max_iterations; ++it) {
      // Active set: the faces violating now, plus the earlier ones still close to the bound.
      std::vector<int> active, violators;
      for (int f = 0; f < nf; ++f) {
        if (excluded[f]) continue;
        const bool viol = violating(fcs[f]);
        if (viol) {
          violators.push_back(f);
          mu[f] = ever_active[f] ? mu[f] * options.penalty_growth : options.penalty_weight;
          ever_active[f] = 1;
        }
        if (ever_active[f] && (viol || fcs[f].h < s1 + band)) active.push_back(f);
      }
      if (violators.empty()) break;
      ++result.iterations;

      // Free vertices: support_rings rings around the faces violating now (later iterations are
      // local corrections); the other vertices stay where they are.
      for (int v : region) local[v] = block_of[v] = -1;
      region.clear();
      for (int f : violators)
        for (int k = 0; k < 3; ++k) {
          const int v = refined.faces[f][k];
          if (local[v] < 0) {
            local[v] = static_cast<int>(region.size());
            region.push_back(v);
          }
        }
      std::size_t ring_begin = 0;
      for (int r = 0; r < options.support_rings; ++r) {
        const std::size_t ring_end = region.size();
        for (std::size_t i = ring_begin; i < ring_end; ++i)
          for (int j : rings[region[i]])
            if (local[j] < 0) {
              local[j] = static_cast<int>(region.size());
              region.push_back(j);
            }
        ring_begin = ring_end;
      }
      const std::vector<std::vector<int>> blocks = details_internal::coupled_blocks(mmat, region, local, block_of);
      std::vector<std::vector<int>> block_faces(blocks.size());
      for (int f : active) {
        const Face& fc = refined.faces[f];
        for (int v : fc)
          if (local[v] >= 0) {
            block_faces[block_of[v]].push_back(f);
            break;
          }
      }

      // Normal equations in u = x - t over each block's free vertices (3 unknowns per vertex, in
      // the block's order), solved block by block on all cores. Blocks share no vertex and read
      // only fixed vertices, so the result is the same whatever the thread count.
      std::vector<Eigen::VectorXd> shift(blocks.size());
      std::atomic<bool> failed{false};
      tbb::parallel_for(std::size_t{0}, blocks.size(), std::size_t{1}, [&](std::size_t b) {
        const std::vector<int>& members = blocks[b];
        const int nr = static_cast<int>(members.size());
        std::vector<Eigen::Triplet<double>> trip;
        trip.reserve(static_cast<std::size_t>(nr) * 3 * 20 + block_faces[b].size() * 81);
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(3 * nr);
        for (int i = 0; i < nr; ++i) {
          const int v = members[i];
          for (SparseMatrix::InnerIterator itm(mmat, v); itm; ++itm) {
            const int j = static_cast<int>(itm.row());
            const double m = itm.value();
            if (local[j] >= 0) {
              for (int c = 0; c < 3; ++c) trip.emplace_back(3 * i + c, 3 * local[j] + c, m);
            } else {
              const Vec3 uj = x[j] - targets[j];
              for (int c = 0; c < 3; ++c) rhs[3 * i + c] -= m * uj[c];
            }
          }
        }
        for (int f : block_faces[b]) {
          const Face& fc = refined.faces[f];
          const FaceConstraint& con = fcs[f];
          // Want sum_k J_k . u_new_k = s1 - h + J . u_cur; fixed vertices keep u_new = u_cur.
          double goal = s1 - con.h;
          for (int k = 0; k < 3; ++k)
            if (local[fc[k]] >= 0) goal += con.grad[k].dot(x[fc[k]] - targets[fc[k]]);
          const double w = mu[f] * edge * edge;
          for (int a = 0; a < 3; ++a) {
            const int ia = local[fc[a]];
            if (ia < 0) continue;
            for (int ca = 0; ca < 3; ++ca) {
              const double ga = con.grad[a][ca];
              rhs[3 * ia + ca] += w * ga * goal;
              for (int bb = 0; bb < 3; ++bb) {
                const int ib = local[fc[bb]];
                if (ib < 0) continue;
                for (int cb = 0; cb < 3; ++cb) trip.emplace_back(3 * ia + ca, 3 * ib + cb, w * ga * con.grad[bb][cb]);
              }
            }
          }
        }
        SparseMatrix a(3 * nr, 3 * nr);
        a.setFromTriplets(trip.begin(), trip.end());
        details_internal::BlockLdlt solver;
        const bool factored = solver.factorize(a);
        if (!factored) {
          failed = true;
          return;
        }
        shift[b] = solver.solve(rhs);
        if (!shift[b].allFinite()) failed = true;
      });
      if (failed) break;
      for (std::size_t b = 0; b < blocks.size(); ++b)
        for (std::size_t i = 0; i < blocks[b].size(); ++i) {
          const int v = blocks[b][i];
          x[v] = targets[v] + Vec3(shift[b][3 * i], shift[b][3 * i + 1], shift[b][3 * i + 2]);
        }
      result.violating_faces = evaluate();
    }
    };
    penalty_iterations();

    // A face that violates on the smoothed mesh too (the segmentation gave it a direction it faces
    // away from) and that the first pass left violating, or fixed only by moving a vertex farther
    // from its target than the prefilter had, cannot be made millable by a small displacement.
    // Pushing on it flattens whole folds and drags feasible neighbours off their targets, so it is
    // given up: the solve is redone around it, and it keeps the detail geometry and is reported.
    int given_up = 0;
    for (int f = 0; f < nf; ++f) {
      const Face& fc = refined.faces[f];
      if (!violating(face_constraint(smooth[fc[0]], smooth[fc[1]], smooth[fc[2]], dirs[face_label[f]], ref_area2[f])))
        continue;
      double moved = 0.0, smoothing = 0.0;
      for (int k = 0; k < 3; ++k) {
        moved = std::max(moved, (x[fc[k]] - targets[fc[k]]).norm());
        smoothing = std::max(smoothing, (smooth[fc[k]] - targets[fc[k]]).norm());
      }
      if (violating(fcs[f]) || moved > smoothing) {
        excluded[f] = 1;
        ++given_up;
      }
    }
    if (given_up > 0) {
      // What the first pass moved around the given-up faces (the moved vertices connected to them)
      // starts over from the targets; elsewhere the first pass stands.
      for (int v : region) local[v] = block_of[v] = -1;
      region.clear();
      std::vector<char> reset(nv, 0);
      std::vector<int> stack;
      for (int f = 0; f < nf; ++f)
        if (excluded[f])
          for (int k = 0; k < 3; ++k)
            if (!reset[refined.faces[f][k]]) {
              reset[refined.faces[f][k]] = 1;
              stack.push_back(refined.faces[f][k]);
            }
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        for (int j : rings[v])
          if (!reset[j] && x[j] != targets[j]) {
            reset[j] = 1;
            stack.push_back(j);
          }
      }
      for (int v = 0; v < nv; ++v)
        if (reset[v]) x[v] = targets[v];
      for (int f = 0; f < nf; ++f) {
        const Face& fc = refined.faces[f];
        if (reset[fc[0]] || reset[fc[1]] || reset[fc[2]]) {
          ever_active[f] = 0;
          mu[f] = 0.0;
        }
      }
      evaluate();
      penalty_iterations();
    }
    for (int f = 0; f < nf; ++f) result.constrained_faces += ever_active[f];
    for (int f = 0; f < nf; ++f) fcs[f] = constraint(f);

    // Fallback: blend the vertices of faces still violating toward the smoothed positions; the
    // second half of the rounds puts them exactly on the smoothed positions, spreading outward.
    std::vector<char> moved(nv, 0);
    const int half = std::max(1, options.fallback_rounds / 2);
    for (int r = 1; r <= options.fallback_rounds; ++r) {
      std::vector<int> verts;
      for (int f = 0; f < nf; ++f)
        if (!excluded[f] && violating(fcs[f]))
          for (int k = 0; k < 3; ++k) verts.push_back(refined.faces[f][k]);
      if (verts.empty()) break;
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      const double beta = std::min(1.0, static_cast<double>(r) / half);
      std::vector<int> touched;
      for (int v : verts) {
        if (x[v] != smooth[v]) moved[v] = 1;
        x[v] += beta * (smooth[v] - x[v]);
        for (int f : vertex_faces[v]) touched.push_back(f);
      }
      for (int f : touched) fcs[f] = constraint(f);
    }
    for (int v = 0; v < nv; ++v) result.fallback_vertices += moved[v];
  }

  result.restored.vertices = x;
  for (int f = 0; f < nf; ++f) {
    if (violating(fcs[f])) {
      result.unfixable_faces.push_back(f);
      result.violating_area += 0.5 * face_area2(refined, x, f);
    }
  }
  result.violating_faces = static_cast<int>(result.unfixable_faces.size());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

SurfaceDistance surface_distance(const Mesh& a, const Mesh& b, int samples) {
  SurfaceDistance out;
  if (a.empty() || b.empty()) return out;
  auto sample = [samples](const Mesh& m) {
    std::vector<Vec3> pts = m.vertices;
    const std::vector<double> areas = face_areas(m);
    std::vector<double> cdf(areas.size());
    double total = 0.0;
    for (std::size_t f = 0; f < areas.size(); ++f) cdf[f] = (total += areas[f]);
    if (total <= 0.0 || samples <= 0) return pts;
    std::mt19937_64 rng(20240521u);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int s = 0; s < samples; ++s) {
      const double pick = uni(rng) * total;
      const std::size_t f = std::min<std::size_t>(
          static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin()), cdf.size() - 1);
      double r1 = uni(rng), r2 = uni(rng);
      if (r1 + r2 > 1.0) {
        r1 = 1.0 - r1;
        r2 = 1.0 - r2;
      }
      const Face& fc = m.faces[f];
      pts.push_back(m.vertices[fc[0]] + r1 * (m.vertices[fc[1]] - m.vertices[fc[0]]) +
                    r2 * (m.vertices[fc[2]] - m.vertices[fc[0]]));
    }
    return pts;
  };
  double mean_sum = 0.0;
  for (int dir = 0; dir < 2; ++dir) {
    const Mesh& from = dir == 0 ? a : b;
    const Mesh& to = dir == 0 ? b : a;
    const std::vector<double> d = details_internal::nearest_distances(to, sample(from));
    double sum = 0.0;
    for (double v : d) {
      sum += v;
      out.hausdorff = std::max(out.hausdorff, v);
    }
    mean_sum += d.empty() ? 0.0 : sum / static_cast<double>(d.size());
  }
  out.mean = 0.5 * mean_sum;
  return out;
}

}  // namespace rotomill
