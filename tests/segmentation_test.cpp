// Tests of the segmentation stage: label directions, the costs, and the alpha-expansion optimiser
// on shapes with known answers (box, cylinder, cup) and on the bundled kitten.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/segmentation.h"

#include "rotomill/axis.h"
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "rotomill/visibility.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <set>
#include <vector>

namespace rotomill {
namespace {

constexpr int kSides = 120;

EndRegions end_regions_of(const Mesh& mesh, const VisibilityScene& scene) {
  return grow_end_regions(make_region_growth_context(mesh), scene, Vec3::UnitX(), end_min_cos(AxisOptions{}));
}

// Faces of `seg` outside the end regions must carry a side label that sees them, unless unseen.
void expect_visible_assignment(const Mesh& mesh, const EndRegions& ends, const Segmentation& seg) {
  std::vector<int> fixed(mesh.num_faces(), -1);
  for (int f : ends.top) fixed[f] = top_label(kSides);
  for (int f : ends.bottom) fixed[f] = bottom_label(kSides);
  const std::set<int> unseen(seg.unseen_faces.begin(), seg.unseen_faces.end());
  int bad = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int l = seg.labels[f];
    if (fixed[f] >= 0) {
      EXPECT_EQ(l, fixed[f]) << "end face " << f;
      continue;
    }
    ASSERT_TRUE(is_side_label(l, kSides)) << "face " << f << " label " << l;
    if (!unseen.count(f) && !seg.side_visibility[l].test(f)) ++bad;
  }
  EXPECT_EQ(bad, 0) << "faces assigned to a direction that does not see them";
}

// Appends an n x n grid quad with corner o and edges u, v, oriented so its normal is `outward`.
void add_quad(Mesh& mesh, const Vec3& o, Vec3 u, Vec3 v, const Vec3& outward, int n) {
  if (u.cross(v).dot(outward) < 0.0) std::swap(u, v);
  const int base = mesh.num_vertices();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) mesh.vertices.push_back(o + u * (double(i) / n) + v * (double(j) / n));
  auto id = [&](int i, int j) { return base + i * (n + 1) + j; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
}

// A closed cup: the box [-1,1]^3 with a cavity [b,1] x [-a,a]^2 open towards +X. Returns the mesh;
// `inner_area` receives the area of the cavity surface (its 4 walls and its floor).
Mesh make_cup(double a, double b, int n, double& inner_area) {
  Mesh mesh;
  const double cuts[4] = {-1.0, -a, a, 1.0};
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY(), ez = Vec3::UnitZ();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3 o(0.0, cuts[i], cuts[j]);
      const Vec3 u = ey * (cuts[i + 1] - cuts[i]), v = ez * (cuts[j + 1] - cuts[j]);
      add_quad(mesh, o - ex, u, v, -ex, n);                   // outer floor at x = -1
      if (i != 1 || j != 1) add_quad(mesh, o + ex, u, v, ex, n);  // rim at x = +1
    }
  for (int i = 0; i < 3; ++i) {
    const double lo = cuts[i], len = cuts[i + 1] - cuts[i];
    add_quad(mesh, Vec3(-1, lo, 1), ex * 2, ey * len, ez, n);    // outer walls, split in 3 like the rim
    add_quad(mesh, Vec3(-1, lo, -1), ex * 2, ey * len, -ez, n);
    add_quad(mesh, Vec3(-1, 1, lo), ex * 2, ez * len, ey, n);
    add_quad(mesh, Vec3(-1, -1, lo), ex * 2, ez * len, -ey, n);
  }
  const double depth = 1.0 - b;
  add_quad(mesh, Vec3(b, -a, a), ex * depth, ey * 2 * a, -ez, n);  // cavity walls face inwards
  add_quad(mesh, Vec3(b, -a, -a), ex * depth, ey * 2 * a, ez, n);
  add_quad(mesh, Vec3(b, a, -a), ex * depth, ez * 2 * a, -ey, n);
  add_quad(mesh, Vec3(b, -a, -a), ex * depth, ez * 2 * a, ey, n);
  add_quad(mesh, Vec3(b, -a, -a), ey * 2 * a, ez * 2 * a, ex, n);  // cavity floor
  weld_vertices(mesh, 1e-9);
  inner_area = 4.0 * depth * 2.0 * a + 4.0 * a * a;
  return mesh;
}

std::set<int> labels_outside_ends(const Segmentation& seg) {
  std::set<int> used;
  for (int l : seg.labels)
    if (is_side_label(l, kSides)) used.insert(l);
  return used;
}

TEST(LabelDirections, ConventionAndAngles) {
  const std::vector<Vec3> d = label_directions(kSides);
  ASSERT_EQ(d.size(), static_cast<std::size_t>(kSides + 2));
  EXPECT_LT((d[0] - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((d[30] - Vec3::UnitY()).norm(), 1e-12);
  EXPECT_LT((d[60] + Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((d[90] + Vec3::UnitY()).norm(), 1e-12);
  EXPECT_EQ(d[top_label(kSides)], Vec3::UnitX());
  EXPECT_EQ(d[bottom_label(kSides)], -Vec3::UnitX());
  for (int k = 0; k < kSides; ++k) {
    EXPECT_NEAR(d[k].norm(), 1.0, 1e-12);
    EXPECT_DOUBLE_EQ(label_angle_deg(k, kSides), 3.0 * k);
    // The rotation about +X by A_k turns d_k into +Z.
    const double a = label_angle_deg(k, kSides) * std::numbers::pi / 180.0;
    Mat3 rx;
    rx << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
    EXPECT_LT((rx * d[k] - Vec3::UnitZ()).norm(), 1e-12) << k;
  }
  EXPECT_TRUE(std::isnan(label_angle_deg(top_label(kSides), kSides)));
  EXPECT_TRUE(std::isnan(label_angle_deg(bottom_label(kSides), kSides)));
}

TEST(Segmentation, RejectsBadOptions) {
  const Mesh box = test::make_box(Vec3::Constant(-1), Vec3::Constant(1));
  const VisibilityScene scene(box);
  const EndRegions ends = end_regions_of(box, scene);
  SegmentationOptions options;
  options.side_directions = 1;
  EXPECT_THROW((void)segment(box, scene, ends, {}, options), InputError);
  options = {};
  options.compactness = -1.0;
  EXPECT_THROW((void)segment(box, scene, ends, {}, options), InputError);
  options = {};
  options.max_cycles = 0;
  EXPECT_THROW((void)segment(box, scene, ends, {}, options), InputError);
  EXPECT_THROW((void)segment(box, scene, ends, std::vector<double>(3, 0.0), {}), Error);
  EXPECT_THROW((void)segment(box, scene, ends, std::vector<double>(box.num_faces(), 1.5), {}), Error);
}

// A box along X: the four sides each take the exactly aligned direction (0, 90, 180, 270 degrees)
// and the two ends are the top and bottom. With 32 x 32 cells per side the data cost of merging
// two sides under a 45-degree label exceeds the boundary it saves.
TEST(Segmentation, BoxGivesFourSideLabels) {
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 32);
  const VisibilityScene scene(box);
  const EndRegions ends = end_regions_of(box, scene);
  ASSERT_EQ(ends.top.size(), 2u * 32 * 32);
  ASSERT_EQ(ends.bottom.size(), 2u * 32 * 32);
  const Segmentation seg = segment(box, scene, ends, {}, {});
  EXPECT_EQ(labels_outside_ends(seg), (std::set<int>{0, 30, 60, 90}));
  expect_visible_assignment(box, ends, seg);
  EXPECT_TRUE(seg.unseen_faces.empty());
  EXPECT_EQ(seg.unseen_area, 0.0);
  EXPECT_NEAR(seg.data_energy, 0.0, 1e-9);
  EXPECT_NEAR(seg.total_area, 24.0, 1e-9);
  // Smoothness: 4 side-side boundaries of length 2 and 4 side-end loops of length 8, at
  // c / mean edge length per unit length.
  const double per_length = 30.0 / mean_edge_length(box);
  EXPECT_NEAR(seg.smoothness_energy, per_length * (4 * 2.0 + 2 * 8.0), 1e-6 * seg.energy);
  EXPECT_EQ(seg.directions.size(), static_cast<std::size_t>(kSides + 2));
  EXPECT_GE(seg.cycles, 1);
}

// A cylinder along X: the flat ends are the top and bottom, the side is covered by side labels
// (at least 3, as a direction sees less than half the circumference), every face visible.
TEST(Segmentation, CylinderSideIsCoveredBySideLabels) {
  const Mesh cylinder = test::make_cylinder(Vec3::Zero(), Vec3::UnitX(), 1.0, 3.0, 96, 24);
  const VisibilityScene scene(cylinder);
  const EndRegions ends = end_regions_of(cylinder, scene);
  const std::vector<Vec3> normals = face_normals(cylinder);
  int caps = 0;
  for (int f = 0; f < cylinder.num_faces(); ++f) caps += std::abs(normals[f].x()) > 0.99 ? 1 : 0;
  EXPECT_EQ(static_cast<int>(ends.top.size() + ends.bottom.size()), caps);
  const Segmentation seg = segment(cylinder, scene, ends, {}, {});
  expect_visible_assignment(cylinder, ends, seg);
  EXPECT_TRUE(seg.unseen_faces.empty());
  for (int f = 0; f < cylinder.num_faces(); ++f)
    if (std::abs(normals[f].x()) < 0.5) {
      EXPECT_TRUE(is_side_label(seg.labels[f], kSides)) << f;
    }
  EXPECT_GE(labels_outside_ends(seg).size(), 3u);
  EXPECT_LE(labels_outside_ends(seg).size(), 6u);
}

// A cup open towards +X: no side direction sees into the cavity and the top region (grown from
// the rim) stops at the cavity walls, so the cavity is reported as unseen and still labelled.
TEST(Segmentation, CupReportsTheCavityAsUnseen) {
  double inner_area = 0.0;
  const Mesh cup = make_cup(0.6, -0.2, 8, inner_area);
  const MeshReport report = inspect_mesh(cup);
  ASSERT_TRUE(report.closed() && report.manifold() && report.oriented());
  ASSERT_GT(signed_volume(cup), 0.0);
  const VisibilityScene scene(cup);
  const EndRegions ends = end_regions_of(cup, scene);
  const Segmentation seg = segment(cup, scene, ends, {}, {});
  EXPECT_NEAR(seg.unseen_area, inner_area, 1e-9);
  const std::vector<Vec3> centroids = face_centroids(cup);
  for (int f : seg.unseen_faces) {
    EXPECT_GT(centroids[f].x(), -0.2 - 1e-9);
    EXPECT_LT(std::abs(centroids[f].y()), 0.6 + 1e-9);
    EXPECT_LT(std::abs(centroids[f].z()), 0.6 + 1e-9);
  }
  expect_visible_assignment(cup, ends, seg);
}

// Energy bookkeeping: never increasing over cycles, at most the start labelling's, equal to the
// energy recomputed from the labels, and the same labels on a second run.
TEST(Segmentation, ExpansionEnergyDecreasesAndIsDeterministic) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 64, 32);
  const VisibilityScene scene(sphere);
  const EndRegions ends = end_regions_of(sphere, scene);
  std::vector<double> saliency(sphere.num_faces());
  const std::vector<Vec3> centroids = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f) saliency[f] = 0.5 + 0.5 * std::sin(5.0 * centroids[f].y());
  const Segmentation seg = segment(sphere, scene, ends, saliency, {});
  ASSERT_FALSE(seg.cycle_energy.empty());
  EXPECT_EQ(static_cast<int>(seg.cycle_energy.size()), seg.cycles);
  EXPECT_LE(seg.cycle_energy.front(), seg.initial_energy);
  for (std::size_t i = 1; i < seg.cycle_energy.size(); ++i)
    EXPECT_LE(seg.cycle_energy[i], seg.cycle_energy[i - 1] + 1e-9 * seg.initial_energy);
  EXPECT_NEAR(seg.energy, seg.cycle_energy.back(), 1e-9 * seg.energy);
  const SegmentationEnergy recomputed =
      segmentation_energy(sphere, ends, saliency, seg.side_visibility, seg.labels, {});
  EXPECT_NEAR(recomputed.data, seg.data_energy, 1e-9 * seg.energy);
  EXPECT_NEAR(recomputed.smoothness, seg.smoothness_energy, 1e-9 * seg.energy);
  EXPECT_LT(seg.energy, kInfeasibleCost);
  expect_visible_assignment(sphere, ends, seg);

  const Segmentation again = segment(sphere, scene, ends, saliency, {});
  EXPECT_EQ(again.labels, seg.labels);
  EXPECT_EQ(again.energy, seg.energy);

  // The cycles stop after one that applied no move, or that gained less than cycle_tolerance of
  // the energy; with a zero tolerance only after one that applied no move.
  auto last_gain = [](const Segmentation& s) {
    const std::size_t n = s.cycle_energy.size();
    return (n >= 2 ? s.cycle_energy[n - 2] : s.initial_energy) - s.cycle_energy.back();
  };
  const SegmentationOptions defaults;
  EXPECT_LT(last_gain(seg), defaults.cycle_tolerance * seg.energy);
  SegmentationOptions to_the_end;
  to_the_end.cycle_tolerance = 0.0;
  const Segmentation converged = segment(sphere, scene, ends, saliency, to_the_end);
  EXPECT_GE(converged.cycles, seg.cycles);
  EXPECT_LE(std::abs(last_gain(converged)), 1e-9 * converged.initial_energy);

  // A labelling that breaks the visibility constraint costs the infeasible constant.
  std::vector<int> wrong = seg.labels;
  for (int f = 0; f < sphere.num_faces(); ++f)
    if (is_side_label(wrong[f], kSides)) {
      wrong[f] = (wrong[f] + kSides / 2) % kSides;  // the opposite direction never sees it
      break;
    }
  EXPECT_GE(segmentation_energy(sphere, ends, saliency, seg.side_visibility, wrong, {}).total(), kInfeasibleCost);
}

// Saliency moves the boundaries: making the faces next to the boundaries salient makes the
// optimiser cut elsewhere (through less salient faces).
TEST(Segmentation, SaliencyMovesBoundaries) {
  const Mesh cylinder = test::make_cylinder(Vec3::Zero(), Vec3::UnitX(), 1.0, 3.0, 120, 24);
  const VisibilityScene scene(cylinder);
  const EndRegions ends = end_regions_of(cylinder, scene);
  const Segmentation plain = segment(cylinder, scene, ends, {}, {});
  const auto adjacency = face_adjacency(cylinder);
  std::vector<double> saliency(cylinder.num_faces(), 0.0);
  for (int f = 0; f < cylinder.num_faces(); ++f)
    for (int g : adjacency[f])
      if (g >= 0 && is_side_label(plain.labels[f], kSides) && is_side_label(plain.labels[g], kSides) &&
          plain.labels[f] != plain.labels[g])
        saliency[f] = 1.0;
  // Spread the salient band over 3 face rings so the boundary has to move off it.
  for (int step = 0; step < 3; ++step) {
    std::vector<double> next = saliency;
    for (int f = 0; f < cylinder.num_faces(); ++f)
      for (int g : adjacency[f])
        if (g >= 0 && saliency[g] > 0.0) next[f] = 1.0;
    saliency = next;
  }
  const Segmentation salient = segment(cylinder, scene, ends, saliency, {});
  auto salient_cut_edges = [&](const Segmentation& seg) {
    int count = 0;
    for (int f = 0; f < cylinder.num_faces(); ++f)
      for (int g : adjacency[f])
        if (g > f && seg.labels[f] != seg.labels[g] && is_side_label(seg.labels[f], kSides) &&
            is_side_label(seg.labels[g], kSides) && saliency[f] > 0.0 && saliency[g] > 0.0)
          ++count;
    return count;
  };
  EXPECT_GT(salient_cut_edges(plain), 0);
  EXPECT_LT(salient_cut_edges(salient), salient_cut_edges(plain) / 4);
}

// The bundled kitten through the pipeline: partition, visibility and energy invariants of the
// pipeline's segmentation, and the same labels again from the same inputs.
TEST(Segmentation, BundledKitten) {
  Progress quiet(true);
  PlanOptions options;
  options.smooth_boundaries = false;
  const PlanResult plan = run_plan(test::bundled_kitten(), options, quiet);
  const Segmentation& seg = plan.segmentation;
  ASSERT_EQ(seg.labels.size(), plan.working.faces.size());
  expect_visible_assignment(plan.working, plan.regions, seg);
  EXPECT_LE(seg.energy, seg.initial_energy);
  EXPECT_LE(seg.unseen_area, seg.total_area);
  const VisibilityScene scene(plan.working);
  const Segmentation again = segment(plan.working, scene, plan.regions, plan.face_saliency, options.segmentation);
  EXPECT_EQ(again.labels, seg.labels);
  // Two moves at once give exactly the labels of one move at a time (the second move is solved
  // again whenever the first one touched its subproblem), on one thread as on all of them.
  SegmentationOptions one_at_a_time = options.segmentation;
  one_at_a_time.paired_moves = false;
  const Segmentation sequential = segment(plan.working, scene, plan.regions, plan.face_saliency, one_at_a_time);
  EXPECT_EQ(sequential.labels, seg.labels);
  EXPECT_EQ(sequential.energy, seg.energy);
  EXPECT_EQ(sequential.cycles, seg.cycles);
  {
    const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    const Segmentation single = segment(plan.working, scene, plan.regions, plan.face_saliency, options.segmentation);
    EXPECT_EQ(single.labels, seg.labels);
  }
  // The revisits limited to rings around the changed faces: the later cycles win at least half of
  // what revisiting every touched component wins after the first cycle.
  SegmentationOptions whole_components = options.segmentation;
  whole_components.revisit_radius = 0.0;
  const Segmentation exact = segment(plan.working, scene, plan.regions, plan.face_saliency, whole_components);
  ASSERT_GE(exact.cycle_energy.size(), 2u);
  const double later_gain = exact.cycle_energy[0] - exact.energy;
  ASSERT_GT(later_gain, 0.0);
  EXPECT_EQ(seg.cycle_energy[0], exact.cycle_energy[0]);  // the first cycle is the same
  EXPECT_LE(seg.energy - exact.energy, 0.5 * later_gain);  // kitten: 2.31 of 2.77
  std::cout << "kitten: energy " << seg.energy << " with revisits within " << options.segmentation.revisit_radius
            << " of the diagonal, " << exact.energy << " with whole components, after the first cycle " << exact.cycle_energy[0]
            << "\n";
  // On kitten the cycle the tolerance saves would have applied no move.
  SegmentationOptions to_the_end = options.segmentation;
  to_the_end.cycle_tolerance = 0.0;
  const Segmentation converged = segment(plan.working, scene, plan.regions, plan.face_saliency, to_the_end);
  EXPECT_EQ(converged.labels, seg.labels);
  EXPECT_GE(converged.cycles, seg.cycles);
  std::cout << "kitten: " << labels_outside_ends(seg).size() << " side labels, energy " << seg.energy << " (data "
            << seg.data_energy << ", smoothness " << seg.smoothness_energy << "), " << seg.cycles << " cycles, "
            << seg.expansions << " max-flows, unseen " << 100.0 * seg.unseen_area / seg.total_area << "%\n";
}

}  // namespace
}  // namespace rotomill
