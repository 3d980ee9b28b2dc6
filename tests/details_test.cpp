// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/boundary_smoothing.h"
#include "rotomill/details.h"
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"
#include "rotomill/segmentation.h"
#include "support/models.h"
#include "support/shapes.h"
#include "details/block_ldlt.h"
#include "details/coupled_blocks.h"
#include "details/nearest_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

using namespace rotomill;

namespace {

// Identity origins: vertex v lies on a face containing it, with the matching unit weight.
std::vector<SurfacePoint> identity_origins(const Mesh& m) {
  std::vector<SurfacePoint> out(m.num_vertices());
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      SurfacePoint& sp = out[m.faces[f][k]];
      sp.face = f;
      sp.barycentric = Vec3::Zero();
      sp.barycentric[k] = 1.0;
    }
  return out;
}

// Labels 0 (+Z) / 1 (-Z) by the sign of each face normal's z.
std::vector<int> z_labels(const Mesh& m) {
  std::vector<int> labels;
  for (const Vec3& n : face_normals(m)) labels.push_back(n.z() >= 0.0 ? 0 : 1);
  return labels;
}
const std::vector<Vec3> kZDirs = {Vec3(0, 0, 1), Vec3(0, 0, -1)};

// Each face on the direction its normal is best aligned with (the lowest label on ties).
std::vector<int> best_aligned_labels(const Mesh& m, const std::vector<Vec3>& dirs) {
  std::vector<int> labels;
  for (const Vec3& n : face_normals(m)) {
    int best = 0;
    for (int k = 1; k < static_cast<int>(dirs.size()); ++k)
      if (n.dot(dirs[k]) > n.dot(dirs[best])) best = k;
    labels.push_back(best);
  }
  return labels;
}

// Unit sphere-like bumps: radius * (1 + amp * sin(9 lat + 0.3) cos(7 lon)).
Mesh bumpy_sphere(double radius, double amp) {
  Mesh m = test::make_sphere(Vec3::Zero(), radius, 96, 48);
  for (Vec3& p : m.vertices) {
    const double lat = std::asin(std::clamp(p.z() / p.norm(), -1.0, 1.0));
    const double lon = std::atan2(p.y(), p.x());
    p *= 1.0 + amp * std::sin(9.0 * lat + 0.3) * std::cos(7.0 * lon);
  }
  return m;
}

// Every face is either millable for its label or reported.
void expect_consistent_report(const DetailResult& r, const std::vector<int>& labels, const std::vector<Vec3>& dirs,
                              double draft = 0.0) {
  EXPECT_EQ(r.unfixable_faces, height_field_violations(r.restored, labels, dirs, draft));
  EXPECT_EQ(r.violating_faces, static_cast<int>(r.unfixable_faces.size()));
}

}  // namespace

TEST(Details, TargetsInterpolateTheModel) {
  const Mesh m = test::make_sphere(Vec3::Zero(), 2.0, 12, 6);
  const std::vector<Vec3> t = detail_targets(m, identity_origins(m));
  ASSERT_EQ(t.size(), m.vertices.size());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LT((t[v] - m.vertices[v]).norm(), 1e-12);
  // A midpoint origin.
  const std::vector<SurfacePoint> mid = {{0, Vec3(0.5, 0.5, 0.0)}};
  const Face& f = m.faces[0];
  EXPECT_LT((detail_targets(m, mid)[0] - 0.5 * (m.vertices[f[0]] + m.vertices[f[1]])).norm(), 1e-12);
  EXPECT_THROW((void)detail_targets(m, {{m.num_faces(), Vec3(1, 0, 0)}}), Error);
}

TEST(Details, NoPrefilterChangesNothing) {
  const Mesh m = test::make_sphere(Vec3::Zero(), 5.0, 32, 16);
  const std::vector<int> labels = z_labels(m);
  const DetailResult r = recover_details(m, m.vertices, labels, kZDirs);
  ASSERT_EQ(r.restored.num_vertices(), m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LE((r.restored.vertices[v] - m.vertices[v]).norm(), 1e-9);
  EXPECT_EQ(r.restored.faces, m.faces);
  EXPECT_EQ(r.violating_faces_before, 0);
  EXPECT_EQ(r.violating_faces, 0);
  EXPECT_EQ(r.iterations, 0);
}

TEST(Details, BumpySphereGetsCloserAndStaysMillable) {
  const Mesh bumpy = bumpy_sphere(10.0, 0.05);
  const Mesh smooth = taubin_smooth(bumpy, PrefilterOptions{});
  const std::vector<int> labels = z_labels(smooth);
  ASSERT_TRUE(height_field_violations(smooth, labels, kZDirs).empty());
  const DetailResult r = recover_details(smooth, detail_targets(bumpy, identity_origins(bumpy)), labels, kZDirs);
  EXPECT_GT(r.violating_faces_before, 0);  // the bumps tilt faces near the equator past horizontal
  EXPECT_EQ(r.violating_faces, 0);
  expect_consistent_report(r, labels, kZDirs);
  const SurfaceDistance ds = surface_distance(smooth, bumpy, 20000);
  const SurfaceDistance dr = surface_distance(r.restored, bumpy, 20000);
  std::printf("bumpy sphere: before %d violating, smoothed H %.4f mean %.4f, restored H %.4f mean %.4f, %d it, %.3f s\n",
              r.violating_faces_before, ds.hausdorff, ds.mean, dr.hausdorff, dr.mean, r.iterations, r.seconds);
  EXPECT_LT(dr.hausdorff, 0.5 * ds.hausdorff);
  EXPECT_LT(dr.mean, 0.5 * ds.mean);
}

TEST(Details, DraftAngleIsEnforced) {
  const Mesh bumpy = bumpy_sphere(10.0, 0.05);
  const Mesh smooth = taubin_smooth(bumpy, PrefilterOptions{});
  // Faces steeper than 3 degrees keep their label; the draft constraint then needs 3 degrees.
  std::vector<int> labels = z_labels(smooth);
  const DetailResult r = recover_details(smooth, bumpy.vertices, labels, kZDirs, {.min_draft_angle_deg = 3.0});
  expect_consistent_report(r, labels, kZDirs, 3.0);
  // The smoothed faces within 3 degrees of vertical cannot be fixed by blending back; all others can.
  const std::vector<int> smooth_bad = height_field_violations(smooth, labels, kZDirs, 3.0);
  for (int f : r.unfixable_faces) EXPECT_TRUE(std::binary_search(smooth_bad.begin(), smooth_bad.end(), f)) << f;
}

TEST(Details, OverhangIsFixedOrReported) {
  const Mesh box = test::make_subdivided_box(Vec3(0, 0, 0), Vec3(10, 10, 10), 10);
  const std::vector<Vec3> dirs = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
  std::vector<int> labels = best_aligned_labels(box, dirs);
  // Targets: the top centre vertex raised and pushed sideways past its neighbours (an overhang).
  std::vector<Vec3> targets = box.vertices;
  int centre = -1;
  for (int v = 0; v < box.num_vertices(); ++v)
    if ((box.vertices[v] - Vec3(5, 5, 10)).norm() < 1e-9) centre = v;
  ASSERT_GE(centre, 0);
  targets[centre] += Vec3(2.5, 0.0, 1.0);
  ASSERT_FALSE(height_field_violations(Mesh{targets, box.faces}, labels, dirs).empty());
  const DetailResult r = recover_details(box, targets, labels, dirs);
  std::printf("overhang: %d violating before, %d after, %d it, fallback %d vertices, centre (%.3f %.3f %.3f)\n",
              r.violating_faces_before, r.violating_faces, r.iterations, r.fallback_vertices,
              r.restored.vertices[centre].x(), r.restored.vertices[centre].y(), r.restored.vertices[centre].z());
  EXPECT_GT(r.violating_faces_before, 0);
  expect_consistent_report(r, labels, dirs);
  EXPECT_EQ(r.violating_faces, 0);
  // The fix keeps some of the bump.
  EXPECT_GT(r.restored.vertices[centre].z(), 10.1);

  // A face whose label faces away from it even on the smoothed mesh cannot be fixed: reported.
  std::vector<int> wrong = labels;
  int top_face = -1;
  for (int f = 0; f < box.num_faces() && top_face < 0; ++f)
    if (labels[f] == 4) top_face = f;
  wrong[top_face] = 5;
  const DetailResult w = recover_details(box, box.vertices, wrong, dirs);
  std::printf("wrong label: %d violating before, %d after, %d it\n", w.violating_faces_before, w.violating_faces,
              w.iterations);
  expect_consistent_report(w, wrong, dirs);
  EXPECT_GE(w.violating_faces_before, 1);
}

// Faces that face away from their label on the smoothed mesh too are given up on, and their
// neighbours are not dragged off their targets trying to fix them.
TEST(Details, GivenUpFacesLeaveTheirNeighboursAlone) {
  const Mesh box = test::make_subdivided_box(Vec3(0, 0, 0), Vec3(10, 10, 10), 10);
  const std::vector<Vec3> dirs = {Vec3(1, 0, 0),  Vec3(-1, 0, 0), Vec3(0, 1, 0),
                                  Vec3(0, -1, 0), Vec3(0, 0, 1),  Vec3(0, 0, -1),
                                  Vec3(0.5, 0.0, std::sqrt(0.75))};  // 6: 30 degrees off +Z
  std::vector<int> labels;
  double bottom_area = 0.0;
  const std::vector<double> areas = face_areas(box);
  const std::vector<Vec3> normals = face_normals(box);
  std::vector<int> bottom;
  for (int f = 0; f < box.num_faces(); ++f) {
    const Vec3& n = normals[f];
    int best = 0;
    for (int k = 1; k < 6; ++k)
      if (n.dot(dirs[k]) > n.dot(dirs[best])) best = k;
    if (best == 5) {  // the whole bottom is labelled 30 degrees off +Z: it faces away on any nearby geometry
      best = 6;
      bottom.push_back(f);
      bottom_area += areas[f];
    }
    labels.push_back(best);
  }
  // Targets: the box with a small bump in the middle of one side wall (feasible, needs no fix).
  std::vector<Vec3> targets = box.vertices;
  for (Vec3& p : targets)
    if (p.x() > 10.0 - 1e-9 && std::abs(p.y() - 5.0) < 1e-9 && std::abs(p.z() - 5.0) < 1e-9) p.x() += 0.3;
  const DetailResult r = recover_details(box, targets, labels, dirs);
  expect_consistent_report(r, labels, dirs);
  EXPECT_EQ(r.unfixable_faces, bottom);
  EXPECT_NEAR(r.violating_area, bottom_area, 1e-9);
  double worst = 0.0;
  for (int v = 0; v < box.num_vertices(); ++v) worst = std::max(worst, (r.restored.vertices[v] - targets[v]).norm());
  std::printf("given up: %d faces, %d it, largest move off the targets %.3g\n", r.violating_faces, r.iterations, worst);
  EXPECT_LT(worst, 1e-12);
}

TEST(Details, RejectsBadInput) {
  const Mesh m = test::make_sphere(Vec3::Zero(), 1.0, 8, 4);
  const std::vector<int> labels = z_labels(m);
  EXPECT_THROW((void)recover_details(m, {}, labels, kZDirs), InputError);
  EXPECT_THROW((void)recover_details(m, m.vertices, {}, kZDirs), InputError);
  std::vector<int> bad = labels;
  bad[0] = 2;
  EXPECT_THROW((void)recover_details(m, m.vertices, bad, kZDirs), InputError);
  EXPECT_THROW((void)recover_details(m, m.vertices, labels, kZDirs, {.min_draft_angle_deg = 90.0}), InputError);
}

TEST(Details, SurfaceDistance) {
  const Mesh a = test::make_subdivided_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 4);
  EXPECT_NEAR(surface_distance(a, a, 1000).hausdorff, 0.0, 1e-12);
  Mesh b = a;
  for (Vec3& p : b.vertices) p *= 2.0;  // [0,2]^3: the far corner is sqrt(3) from [0,1]^3
  const SurfaceDistance d = surface_distance(a, b, 5000);
  EXPECT_NEAR(d.hausdorff, std::sqrt(3.0), 1e-9);
  EXPECT_GT(d.mean, 0.1);
  EXPECT_LT(d.mean, std::sqrt(3.0));
}

namespace {

// The bundled kitten scaled to a 100 mm bounding-box diagonal (like a machine-frame model) and its
// default Taubin-smoothed working copy.
struct KittenCase {
  Mesh model;
  Mesh working;
};

KittenCase scaled_kitten() {
  KittenCase k;
  k.model = read_mesh(test::bundled_kitten());
  std::vector<std::string> warnings;
  validate_solid(k.model, "kitten", {}, warnings);
  const double scale = 100.0 / bounding_box(k.model).diagonal();
  for (Vec3& p : k.model.vertices) p *= scale;
  k.working = taubin_smooth(k.model, PrefilterOptions{});
  return k;
}

}  // namespace

// Speed is measured by bench/ (rotomill_bench --pipeline), not here.
TEST(Details, KittenRestoredIsCloserThanSmoothed) {
  const auto [model, working] = scaled_kitten();
  const std::vector<int> labels = z_labels(working);
  const DetailResult r = recover_details(working, detail_targets(model, identity_origins(model)), labels, kZDirs);
  const SurfaceDistance ds = surface_distance(working, model, 100000);
  const SurfaceDistance dr = surface_distance(r.restored, model, 100000);
  const double diag = bounding_box(model).diagonal();
  std::printf("kitten: %d faces, %d violating before, %d after (area %.3g of %.3g), constrained %d, fallback %d verts, "
              "%d it, %.3f s\n",
              model.num_faces(), r.violating_faces_before, r.violating_faces, r.violating_area, surface_area(r.restored),
              r.constrained_faces, r.fallback_vertices, r.iterations, r.seconds);
  std::printf("kitten: smoothed H %.4f mm (%.3f%%) mean %.4f mm; restored H %.4f mm (%.3f%%) mean %.4f mm\n",
              ds.hausdorff, 100 * ds.hausdorff / diag, ds.mean, dr.hausdorff, 100 * dr.hausdorff / diag, dr.mean);
  expect_consistent_report(r, labels, kZDirs);
  EXPECT_LT(dr.hausdorff, ds.hausdorff);
  EXPECT_LT(dr.mean, ds.mean);
}

TEST(Details, KittenWithSideDirections) {
  const auto [model, working] = scaled_kitten();
  // Each face on the best-aligned of the 120 side directions and +X / -X.
  const std::vector<Vec3> dirs = label_directions(120);
  const std::vector<int> labels = best_aligned_labels(working, dirs);
  const DetailResult r = recover_details(working, detail_targets(model, identity_origins(model)), labels, dirs);
  const SurfaceDistance dr = surface_distance(r.restored, model, 100000);
  std::printf("kitten 122 labels: %d violating before, %d after, constrained %d, fallback %d, %d it, %.3f s, "
              "restored H %.4f mm mean %.4f mm\n",
              r.violating_faces_before, r.violating_faces, r.constrained_faces, r.fallback_vertices, r.iterations,
              r.seconds, dr.hausdorff, dr.mean);
  expect_consistent_report(r, labels, dirs);
  EXPECT_EQ(r.violating_faces, 0);
}

// A path 0-1-...-11 coupled like M = L^T L (vertices up to two apart): free vertices two apart
// share a block, three apart do not.
TEST(Details, CoupledBlocksFollowTheCoupling) {
  const int n = 12;
  Eigen::SparseMatrix<double> lap(n, n);
  std::vector<Eigen::Triplet<double>> trip;
  for (int v = 0; v < n; ++v) {
    trip.emplace_back(v, v, 1.0);
    const std::vector<int> nb = v == 0 ? std::vector<int>{1} : v == n - 1 ? std::vector<int>{n - 2} : std::vector<int>{v - 1, v + 1};
    for (int j : nb) trip.emplace_back(v, j, -1.0 / static_cast<double>(nb.size()));
  }
  lap.setFromTriplets(trip.begin(), trip.end());
  const Eigen::SparseMatrix<double> coupling = lap.transpose() * lap;
  auto split = [&](const std::vector<int>& region, std::vector<int>& local, std::vector<int>& block_of) {
    local.assign(n, -1);
    block_of.assign(n, -1);
    for (int v : region) local[v] = 0;
    return details_internal::coupled_blocks(coupling, region, local, block_of);
  };
  std::vector<int> local, block_of;
  // 9 and 10, then 0, 1 and 3 (1 and 3 are two apart), then 6 (three from 3 and from 9).
  const auto blocks = split({9, 0, 6, 1, 10, 3}, local, block_of);
  ASSERT_EQ(blocks.size(), 3u);
  auto sorted = [](std::vector<int> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(sorted(blocks[0]), (std::vector<int>{0, 1, 3}));  // largest first
  EXPECT_EQ(sorted(blocks[1]), (std::vector<int>{9, 10}));     // then in the order of their first vertex
  EXPECT_EQ(blocks[2], (std::vector<int>{6}));
  for (std::size_t b = 0; b < blocks.size(); ++b)
    for (std::size_t i = 0; i < blocks[b].size(); ++i) {
      EXPECT_EQ(local[blocks[b][i]], static_cast<int>(i));
      EXPECT_EQ(block_of[blocks[b][i]], static_cast<int>(b));
    }
  EXPECT_EQ(local[2], -1);
  EXPECT_EQ(block_of[2], -1);
  // A whole path is one block, every vertex once.
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  const auto whole = split(all, local, block_of);
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_EQ(sorted(whole[0]), all);
}

// The free vertices fall apart into blocks solved side by side: the result must not depend on the
// thread count, and a block must not see another. Kitten on 122 labels violates in many places.
TEST(Details, BlocksSolveTheSameOnAnyThreadCount) {
  const auto [model, working] = scaled_kitten();
  const std::vector<Vec3> dirs = label_directions(120);
  const std::vector<int> labels = best_aligned_labels(working, dirs);
  const std::vector<Vec3> targets = detail_targets(model, identity_origins(model));
  const DetailResult all = recover_details(working, targets, labels, dirs);
  DetailResult one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = recover_details(working, targets, labels, dirs);
  }
  EXPECT_GT(all.violating_faces_before, 0);
  EXPECT_EQ(all.iterations, one.iterations);
  EXPECT_EQ(all.unfixable_faces, one.unfixable_faces);
  EXPECT_EQ(all.restored.vertices, one.restored.vertices);  // bit for bit
}

TEST(Details, FarApartPartsRecoverAsIfAlone) {
  const Mesh bumpy = bumpy_sphere(10.0, 0.05);
  const Mesh smooth = taubin_smooth(bumpy, PrefilterOptions{});
  const std::vector<int> labels = z_labels(smooth);
  const std::vector<Vec3> targets = detail_targets(bumpy, identity_origins(bumpy));
  const DetailResult alone = recover_details(smooth, targets, labels, kZDirs);
  ASSERT_GT(alone.violating_faces_before, 0);
  // Two copies side by side, 50 mm apart: the same mesh twice, nothing in common.
  Mesh pair = smooth;
  std::vector<Vec3> pair_targets = targets;
  std::vector<int> pair_labels = labels;
  const int nv = smooth.num_vertices();
  const Vec3 offset(50.0, 0.0, 0.0);
  for (const Vec3& p : smooth.vertices) pair.vertices.push_back(p + offset);
  for (const Face& f : smooth.faces) pair.faces.push_back({f[0] + nv, f[1] + nv, f[2] + nv});
  for (const Vec3& t : targets) pair_targets.push_back(t + offset);
  pair_labels.insert(pair_labels.end(), labels.begin(), labels.end());
  const DetailResult both = recover_details(pair, pair_targets, pair_labels, kZDirs);
  EXPECT_EQ(both.violating_faces_before, 2 * alone.violating_faces_before);
  EXPECT_EQ(both.violating_faces, 2 * alone.violating_faces);
  for (int v = 0; v < nv; ++v) {
    EXPECT_NEAR((both.restored.vertices[v] - alone.restored.vertices[v]).norm(), 0.0, 1e-9) << v;
    EXPECT_NEAR((both.restored.vertices[v + nv] - offset - alone.restored.vertices[v]).norm(), 0.0, 1e-9) << v;
  }
}

namespace {

// A system shaped like detail recovery's: M = L^T L + w^2 I of a g x g grid's uniform Laplacian,
// three unknowns per vertex, plus a rank-one penalty on the nine unknowns of some triangles; the
// vertices in AMD order, as coupled_blocks gives them. `parts` copies side by side (no coupling).
Eigen::SparseMatrix<double> grid_system(int g, int parts) {
  const int nv = g * g;
  std::vector<Eigen::Triplet<double>> lap;
  for (int v = 0; v < nv; ++v) {
    const int r = v / g, c = v % g;
    std::vector<int> nb;
    if (r > 0) nb.push_back(v - g);
    if (r + 1 < g) nb.push_back(v + g);
    if (c > 0) nb.push_back(v - 1);
    if (c + 1 < g) nb.push_back(v + 1);
    if (r > 0 && c + 1 < g) nb.push_back(v - g + 1);  // the grid's triangulation diagonals
    if (r + 1 < g && c > 0) nb.push_back(v + g - 1);
    lap.emplace_back(v, v, 1.0);
    for (int j : nb) lap.emplace_back(v, j, -1.0 / static_cast<double>(nb.size()));
  }
  Eigen::SparseMatrix<double> l(nv, nv);
  l.setFromTriplets(lap.begin(), lap.end());
  Eigen::SparseMatrix<double> m = l.transpose() * l;
  for (int v = 0; v < nv; ++v) m.coeffRef(v, v) += 0.01;
  m.makeCompressed();
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
  Eigen::AMDOrdering<int>()(m, order);
  std::vector<int> position(nv);
  for (int k = 0; k < nv; ++k) position[order.indices()[k]] = k;

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const int n = 3 * nv;
  std::vector<Eigen::Triplet<double>> trip;
  for (int part = 0; part < parts; ++part) {
    const int base = part * n;
    for (int v = 0; v < nv; ++v)
      for (Eigen::SparseMatrix<double>::InnerIterator it(m, v); it; ++it)
        for (int c = 0; c < 3; ++c)
          trip.emplace_back(base + 3 * position[it.row()] + c, base + 3 * position[v] + c, it.value());
    for (int v = 0; v + g + 1 < nv; v += 5) {  // a penalty w g g^T on triangle (v, v+1, v+g)
      const int corner[3] = {v, v + 1, v + g};
      double grad[9];
      for (double& x : grad) x = uni(rng);
      for (int a = 0; a < 9; ++a)
        for (int b = 0; b < 9; ++b)
          trip.emplace_back(base + 3 * position[corner[a / 3]] + a % 3, base + 3 * position[corner[b / 3]] + b % 3,
                            0.5 * grad[a] * grad[b]);
    }
  }
  Eigen::SparseMatrix<double> a(parts * n, parts * n);
  a.setFromTriplets(trip.begin(), trip.end());
  return a;
}

Eigen::VectorXd random_vector(int n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = uni(rng);
  return b;
}

}  // namespace

TEST(BlockLdlt, SolvesLikeEigensLdlt) {
  const Eigen::SparseMatrix<double> a = grid_system(40, 2);
  const Eigen::VectorXd b = random_vector(static_cast<int>(a.rows()));
  details_internal::BlockLdlt ldlt;
  tbb::task_arena two(2);
  bool factored = false;
  two.execute([&] { factored = ldlt.factorize(a); });
  ASSERT_TRUE(factored);
  EXPECT_GT(ldlt.parallel_subtrees(), 1);  // the parallel path ran
  const Eigen::VectorXd x = ldlt.solve(b);
  EXPECT_LT((a * x - b).norm(), 1e-9 * b.norm());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> eigen(a);
  ASSERT_EQ(eigen.info(), Eigen::Success);
  EXPECT_LT((x - eigen.solve(b)).norm(), 1e-10 * x.norm());
}

TEST(BlockLdlt, SameFactorOnAnyThreadCount) {
  const Eigen::SparseMatrix<double> a = grid_system(50, 3);
  const Eigen::VectorXd b = random_vector(static_cast<int>(a.rows()));
  std::vector<Eigen::VectorXd> solutions;
  std::vector<int> subtrees;
  for (int threads : {1, 2, 3, 8}) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      details_internal::BlockLdlt ldlt;
      ASSERT_TRUE(ldlt.factorize(a));
      subtrees.push_back(ldlt.parallel_subtrees());
      solutions.push_back(ldlt.solve(b));
    });
  }
  ASSERT_EQ(solutions.size(), 4u);
  EXPECT_EQ(subtrees[0], 0);  // one thread: one sequence
  EXPECT_GT(subtrees[1], 1);  // two threads: the three parts at least, side by side
  for (std::size_t i = 1; i < solutions.size(); ++i)
    for (int k = 0; k < solutions[0].size(); ++k) ASSERT_EQ(solutions[i][k], solutions[0][k]) << "threads case " << i;
}

TEST(BlockLdlt, RefusesASingularMatrix) {
  // Two vertices with the same block B in every place: the second pivot block, B - B B^-1 B, is 0.
  const Eigen::Matrix3d b = (Eigen::Matrix3d() << 4, 1, 0, 1, 3, 1, 0, 1, 2).finished();
  std::vector<Eigen::Triplet<double>> trip;
  for (int bi = 0; bi < 2; ++bi)
    for (int bj = 0; bj < 2; ++bj)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) trip.emplace_back(3 * bi + r, 3 * bj + c, b(r, c));
  Eigen::SparseMatrix<double> a(6, 6);
  a.setFromTriplets(trip.begin(), trip.end());
  details_internal::BlockLdlt ldlt;
  EXPECT_FALSE(ldlt.factorize(a));
  EXPECT_EQ(ldlt.size(), 0);
  // Made definite (2 B in the second diagonal block), it factors and solves.
  for (auto& t : trip)
    if (t.row() >= 3 && t.col() >= 3) t = Eigen::Triplet<double>(t.row(), t.col(), 2.0 * t.value());
  a.setFromTriplets(trip.begin(), trip.end());
  ASSERT_TRUE(ldlt.factorize(a));
  EXPECT_EQ(ldlt.factor_blocks(), 1);
  const Eigen::VectorXd rhs = random_vector(6);
  EXPECT_LT((a * ldlt.solve(rhs) - rhs).norm(), 1e-13 * rhs.norm());
}

TEST(Details, BumpySphereThroughBoundarySmoothing) {
  const Mesh bumpy = bumpy_sphere(10.0, 0.05);
  const Mesh smooth = taubin_smooth(bumpy, PrefilterOptions{});
  const SmoothedCharts charted = smooth_chart_boundaries(smooth, z_labels(smooth));
  const std::vector<int>& labels = charted.face_chart;  // chart 0 -> +Z, chart 1 -> -Z
  const std::vector<Vec3> targets = detail_targets(bumpy, charted.vertex_origin);
  for (int v = 0; v < smooth.num_vertices(); ++v) EXPECT_LT((targets[v] - bumpy.vertices[v]).norm(), 1e-12);
  const DetailResult r = recover_details(charted.mesh, targets, labels, kZDirs);
  const int smooth_bad = static_cast<int>(height_field_violations(charted.mesh, labels, kZDirs).size());
  const SurfaceDistance ds = surface_distance(charted.mesh, bumpy, 20000);
  const SurfaceDistance dr = surface_distance(r.restored, bumpy, 20000);
  std::printf("charted bumpy sphere: %d faces (%d violating when smoothed), %d violating before, %d after, %d it, "
              "smoothed H %.4f, restored H %.4f mean %.4f\n",
              charted.mesh.num_faces(), smooth_bad, r.violating_faces_before, r.violating_faces, r.iterations,
              ds.hausdorff, dr.hausdorff, dr.mean);
  expect_consistent_report(r, labels, kZDirs);
  EXPECT_LE(r.violating_faces, smooth_bad);
  EXPECT_LT(dr.hausdorff, 0.5 * ds.hausdorff);
}

// Nearest points on a mesh (src/details/distance_embree.cpp): exact answers in every Voronoi
// region of a triangle, ties to the lowest face, degenerate faces left out, and agreement with
// CGAL's AABB tree on kitten.
TEST(NearestPoints, EveryRegionOfATriangle) {
  Mesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)};
  m.faces = {{0, 1, 2}, {1, 3, 2}};
  const std::vector<Vec3> queries = {
      Vec3(0.2, 0.2, 1.0),    // above face 0's interior
      Vec3(0.7, 0.7, -2.0),   // below face 1's interior
      Vec3(-1.0, -1.0, 0.0),  // beyond vertex 0
      Vec3(0.5, -1.0, 0.5),   // beyond edge 0-1
      Vec3(2.0, 2.0, 0.0),    // beyond vertex 3
      Vec3(0.5, 0.5, 3.0),    // above the shared diagonal: both faces, the lower index wins
  };
  const std::vector<Vec3> expected_points = {Vec3(0.2, 0.2, 0), Vec3(0.7, 0.7, 0), Vec3(0, 0, 0),
                                             Vec3(0.5, 0, 0),   Vec3(1, 1, 0),     Vec3(0.5, 0.5, 0)};
  const std::vector<double> expected_distances = {1.0, 2.0, std::sqrt(2.0), std::sqrt(1.25), std::sqrt(2.0), 3.0};
  const std::vector<int> expected_faces = {0, 1, 0, 0, 1, 0};
  const std::vector<Vec3> points = details_internal::nearest_points(m, queries);
  const std::vector<double> distances = details_internal::nearest_distances(m, queries);
  const std::vector<int> faces = details_internal::nearest_faces(m, queries);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    EXPECT_LT((points[i] - expected_points[i]).norm(), 1e-15) << "query " << i;
    EXPECT_NEAR(distances[i], expected_distances[i], 1e-15) << "query " << i;
    EXPECT_EQ(faces[i], expected_faces[i]) << "query " << i;
  }
  // A degenerate face is never the answer; a mesh of degenerate faces only has none.
  Mesh flat = m;
  flat.vertices.push_back(Vec3(5, 5, 5));
  flat.faces.push_back({4, 4, 4});
  EXPECT_EQ(details_internal::nearest_faces(flat, {Vec3(5, 5, 5)}).front(), 1);
  Mesh degenerate;
  degenerate.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  degenerate.faces = {{0, 1, 2}};
  EXPECT_EQ(details_internal::nearest_faces(degenerate, {Vec3(1, 1, 0)}).front(), -1);
}

TEST(NearestPoints, KittenAgreesWithCgal) {
  const Mesh kitten = read_mesh(test::bundled_kitten());
  const BoundingBox box = bounding_box(kitten);
  const double diagonal = box.diagonal();
  // Points around and inside the model, and the model's own vertices moved off the surface.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-0.2, 1.2);
  std::vector<Vec3> queries;
  for (int i = 0; i < 20000; ++i)
    queries.push_back(box.min + Vec3(unit(rng), unit(rng), unit(rng)).cwiseProduct(box.extent()));
  for (std::size_t v = 0; v < kitten.vertices.size(); v += 7)
    queries.push_back(kitten.vertices[v] + 0.003 * diagonal * Vec3(unit(rng), unit(rng), unit(rng)));
  const std::vector<double> distances = details_internal::nearest_distances(kitten, queries);
  const std::vector<Vec3> points = details_internal::nearest_points(kitten, queries);

  using Kernel = CGAL::Simple_cartesian<double>;
  using Triangle = Kernel::Triangle_3;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>>>;
  auto point = [](const Vec3& p) { return Kernel::Point_3(p.x(), p.y(), p.z()); };
  std::vector<Triangle> triangles;
  for (const Face& f : kitten.faces)
    triangles.emplace_back(point(kitten.vertices[f[0]]), point(kitten.vertices[f[1]]), point(kitten.vertices[f[2]]));
  const Tree tree(triangles.cbegin(), triangles.cend());
  double worst = 0.0, worst_point = 0.0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const double reference = std::sqrt(tree.squared_distance(point(queries[i])));
    worst = std::max(worst, std::abs(distances[i] - reference));
    // The nearest point is on the surface at the nearest distance.
    worst_point = std::max(worst_point, std::abs((points[i] - queries[i]).norm() - reference));
  }
  EXPECT_LT(worst, 1e-12 * diagonal);
  EXPECT_LT(worst_point, 1e-12 * diagonal);
}
