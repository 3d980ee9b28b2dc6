// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace rotomill;

namespace {

// Mean squared deviation of the vertices from the sphere of radius r at the origin.
double sphere_roughness(const Mesh& mesh, double r) {
  double sum = 0.0;
  for (const Vec3& p : mesh.vertices) sum += (p.norm() - r) * (p.norm() - r);
  return sum / mesh.num_vertices();
}

}  // namespace

TEST(Prefilter, ZeroIterationsIsIdentity) {
  const Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 24, 12);
  const Mesh out = taubin_smooth(sphere, {.smooth_iterations = 0});
  EXPECT_EQ(out.vertices, sphere.vertices);
}

TEST(Prefilter, RemovesNoiseWithoutShrinking) {
  Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 64, 32);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> noise(-0.03, 0.03);
  for (Vec3& p : sphere.vertices) p *= 1.0 + noise(random);
  const double volume = signed_volume(sphere);
  const Mesh out = taubin_smooth(sphere, {.smooth_iterations = 100});
  EXPECT_LT(sphere_roughness(out, 1.0), 0.2 * sphere_roughness(sphere, 1.0));
  EXPECT_NEAR(signed_volume(out), volume, 1e-9 * volume);
  EXPECT_EQ(out.faces, sphere.faces);
}

TEST(Prefilter, WithoutVolumeCorrectionTaubinShrinksLittle) {
  // lambda/mu with a positive pass band barely shrink low frequencies (unlike plain Laplacian).
  const Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 48, 24);
  const Mesh taubin = taubin_smooth(sphere, {.smooth_iterations = 200, .preserve_volume = false});
  const Mesh laplace = taubin_smooth(sphere, {.smooth_iterations = 200, .mu = 0.0, .preserve_volume = false});
  const double v0 = signed_volume(sphere);
  EXPECT_GT(signed_volume(taubin), 0.97 * v0);
  EXPECT_LT(signed_volume(laplace), 0.9 * v0);
}

TEST(Prefilter, RemeshReachesTargetEdgeAndStaysClosed) {
  const Mesh box = rotomill::test::make_subdivided_box(Vec3(-10, -10, -10), Vec3(10, 10, 10), 2);
  const Mesh out = isotropic_remesh(box, 2.0);
  const MeshReport r = inspect_mesh(out);
  EXPECT_TRUE(r.closed() && r.manifold() && r.oriented());
  EXPECT_NEAR(mean_edge_length(out), 2.0, 0.5);
  EXPECT_NEAR(signed_volume(out), 8000.0, 80.0);  // sharp edges kept
}

TEST(Prefilter, KittenSmoothedKeepsVolumeAndShape) {
  const Mesh kitten = read_mesh(rotomill::test::bundled_kitten());
  const Mesh out = taubin_smooth(kitten, {});
  EXPECT_NEAR(signed_volume(out), signed_volume(kitten), 1e-6 * signed_volume(kitten));
  // Low-pass: area drops (bumps removed) but not by much, and the box stays.
  EXPECT_LT(surface_area(out), surface_area(kitten));
  EXPECT_GT(surface_area(out), 0.9 * surface_area(kitten));
  EXPECT_LT((bounding_box(out).extent() - bounding_box(kitten).extent()).norm(), 0.03 * bounding_box(kitten).diagonal());
}

// ---- simplify_for_planning ------------------------------------------------------------------

TEST(SimplifyForPlanning, AFineTorusComesDownToTheBudgetAsAValidSolidOnItsOwnVertices) {
  const Mesh fine = rotomill::test::make_torus(10.0, 3.0, 400, 120);  // 96 000 faces
  ASSERT_GT(fine.num_faces(), 90000);
  const SimplifiedMesh copy = simplify_for_planning(fine, 10000, 0.002);
  ASSERT_TRUE(copy.simplified);
  EXPECT_LE(copy.mesh.num_faces(), 10000);
  EXPECT_GT(copy.mesh.num_faces(), 2500);  // not far below the budget either
  const MeshReport report = inspect_mesh(copy.mesh);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented());
  EXPECT_EQ(report.components, 1);
  EXPECT_EQ(count_self_intersections(copy.mesh), 0);
  // Every vertex is the input's own, found again by its index.
  ASSERT_EQ(copy.input_vertex.size(), copy.mesh.vertices.size());
  for (std::size_t v = 0; v < copy.mesh.vertices.size(); ++v) EXPECT_EQ(copy.mesh.vertices[v], fine.vertices[copy.input_vertex[v]]);
  // The surface stays on the torus: the input's vertices lie within the reported error of the
  // copy, and that is within the bound (0.2% of the 27.8 mm diagonal).
  EXPECT_GT(copy.error, 0.0);
  EXPECT_LE(copy.error, 0.002 * bounding_box(fine).diagonal());
  EXPECT_NEAR(signed_volume(copy.mesh), signed_volume(fine), 0.01 * signed_volume(fine));
}

TEST(SimplifyForPlanning, ACoarseEnoughMeshOrNoBudgetIsTheInputItself) {
  const Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 32, 16);
  for (const int budget : {0, sphere.num_faces(), sphere.num_faces() + 1}) {
    const SimplifiedMesh same = simplify_for_planning(sphere, budget, 0.002);
    EXPECT_FALSE(same.simplified);
    EXPECT_EQ(same.mesh.num_faces(), sphere.num_faces());
    EXPECT_EQ(same.error, 0.0);
  }
}

TEST(SimplifyForPlanning, AnErrorBoundTooTightForTheBudgetKeepsTheInput) {
  // A coarse-ish sphere cannot lose nine faces in ten without moving its surface by far more than
  // a micrometre in a thousand: the input is planned as it is.
  const Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 10.0, 64, 32);
  const SimplifiedMesh same = simplify_for_planning(sphere, sphere.num_faces() / 10, 1e-7);
  EXPECT_FALSE(same.simplified);
  EXPECT_EQ(same.mesh.num_faces(), sphere.num_faces());
}

// The statistics on shapes whose answer is known: a subdivided box is all right isosceles
// triangles (aspect sqrt(3): hypotenuse squared over the equilateral's for the same area).
TEST(RegularizeForPlanning, TessellationStatsOfABoxAreExact) {
  const Mesh box = rotomill::test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 8);
  const TessellationStats stats = tessellation_stats(box);
  EXPECT_NEAR(stats.diagonal, 2.0 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(stats.sliver_p99, std::sqrt(3.0), 1e-9);
  // A third of the edges are hypotenuses (0.25 sqrt 2), the 95th percentile among them.
  EXPECT_NEAR(stats.edge_p95, 0.25 * std::sqrt(2.0) / stats.diagonal, 1e-12);
}

// A regular mesh is planned as it is; a cylinder of long slivers (one ring of faces along its
// length, 30 of them around) on a regular remesh of the same solid, whose faces each name the
// input face nearest to them.
TEST(RegularizeForPlanning, OnlySliversOrLongEdgesAreRemeshed) {
  const PrefilterOptions options;
  const Mesh regular = rotomill::test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 16);
  const SimplifiedMesh same = regularize_for_planning(regular, options);
  EXPECT_FALSE(same.remeshed);
  EXPECT_FALSE(same.simplified);
  EXPECT_EQ(same.mesh.vertices, regular.vertices);

  const Mesh slivers = rotomill::test::make_cylinder(Vec3::Zero(), Vec3::UnitX(), 1.0, 20.0, 30, 1);
  const TessellationStats stats = tessellation_stats(slivers);
  ASSERT_GT(stats.sliver_p99, options.max_sliver_aspect);
  const SimplifiedMesh copy = regularize_for_planning(slivers, options);
  ASSERT_TRUE(copy.remeshed);
  EXPECT_TRUE(copy.simplified);
  const MeshReport report = inspect_mesh(copy.mesh);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented());
  EXPECT_EQ(report.components, 1);
  EXPECT_EQ(count_self_intersections(copy.mesh), 0);
  EXPECT_NEAR(signed_volume(copy.mesh), signed_volume(slivers), 0.02 * signed_volume(slivers));
  const TessellationStats after = tessellation_stats(copy.mesh);
  EXPECT_LT(after.sliver_p99, options.max_sliver_aspect);
  EXPECT_LT(after.edge_p95, 2.0 * options.regular_edge);
  EXPECT_GT(copy.mesh.num_faces(), 10 * slivers.num_faces());
  // Each face names the input face nearest to its centroid: on an end, a face of that end; on
  // the side, the sliver around its own angle.
  EXPECT_TRUE(copy.input_vertex.empty());
  ASSERT_EQ(copy.input_face.size(), copy.mesh.faces.size());
  const std::vector<Vec3> input_normals = face_normals(slivers), normals = face_normals(copy.mesh);
  for (int f = 0; f < copy.mesh.num_faces(); ++f) {
    const int g = copy.input_face[f];
    ASSERT_GE(g, 0);
    ASSERT_LT(g, slivers.num_faces());
    if (std::abs(normals[f].x()) > 0.99) {
      EXPECT_GT(input_normals[g].dot(normals[f]), 0.99) << f;
    } else if (std::abs(normals[f].x()) < 0.01) {
      EXPECT_GT(input_normals[g].dot(normals[f]), std::cos(0.2)) << f;  // a sliver spans 0.21 rad
    }
  }
  // Off: the input itself.
  PrefilterOptions off = options;
  off.regular_edge = 0.0;
  EXPECT_FALSE(regularize_for_planning(slivers, off).remeshed);
}
