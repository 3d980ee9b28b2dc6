// SPDX-License-Identifier: GPL-3.0-or-later
// The fabrication stage's local Booleans (src/fabrication/booleans.h): the faces that meet,
// corefined whole or cluster by cluster with a cache, against CGAL's whole corefinement.
#include "fabrication/booleans.h"
#include "rotomill/fabrication.h"
#include "rotomill/mesh.h"
#include "support/shapes.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>

namespace rotomill {
namespace {

// The local Boolean must give exactly the whole corefinement's mesh, and decide by itself on
// generic overlaps (otherwise the comparison would only test the fallback).
void expect_local_matches_whole(const Mesh& a, const Mesh& b, const char* name) {
  for (const bool unite : {true, false}) {
    SCOPED_TRACE(std::string(name) + (unite ? " union" : " intersection"));
    ASSERT_TRUE(fabrication_internal::local_boolean(a, b, unite).has_value());
    const Mesh local = unite ? fabrication_internal::rounded_union(a, b, name, nullptr, true)
                             : fabrication_internal::rounded_intersection(a, b, name, nullptr, true);
    const Mesh whole = unite ? fabrication_internal::rounded_union(a, b, name, nullptr, false)
                             : fabrication_internal::rounded_intersection(a, b, name, nullptr, false);
    EXPECT_EQ(local.vertices, whole.vertices);
    EXPECT_EQ(local.faces, whole.faces);
    if (!local.empty()) {
      std::string problem;
      EXPECT_TRUE(is_valid_solid(local, &problem)) << problem;
    }
  }
  // Inclusion-exclusion: |a ∪ b| + |a ∩ b| = |a| + |b|.
  const double both = signed_volume(fabrication_internal::rounded_union(a, b, name)) +
                      signed_volume(fabrication_internal::rounded_intersection(a, b, name));
  EXPECT_NEAR(both, signed_volume(a) + signed_volume(b), 1e-9 * (signed_volume(a) + signed_volume(b))) << name;
}

TEST(LocalBoolean, GivesTheWholeCorefinementsMeshOnCrossingShapes) {
  const Mesh sphere = test::make_sphere(Vec3(0.3, 0.1, -0.2), 5.0, 48, 24);
  expect_local_matches_whole(sphere, test::make_subdivided_box(Vec3(1, -2, -3), Vec3(9, 4, 3), 12), "sphere and box");
  // A torus through a cylinder: two intersection curves, reflex and convex edges at both.
  expect_local_matches_whole(test::make_torus(6.0, 2.0, 64, 24),
                             test::make_cylinder(Vec3(6.0, 0.0, 0.0), Vec3(0, 0, 1), 1.0, 10.0, 40, 6), "torus and cylinder");
  // Most of each operand far from the other: only a cap of the sphere is corefined.
  expect_local_matches_whole(test::make_sphere(Vec3(0, 0, 0), 10.0, 96, 48), test::make_subdivided_box(Vec3(8, -2, -2), Vec3(14, 2, 2), 6),
                             "sphere cap");
}

TEST(LocalBoolean, FindsWhereLargeSlantedFacesCrossSmallOnes) {
  // A box of twelve triangles turned about a skew axis, through a finely tessellated sphere: the
  // grid's cells follow the sphere's small faces, so each of the box's faces spans thousands of
  // cells of its bounding box and passes through few of them (the cells a face is listed in are
  // those its plane passes through, which must still hold every point where it meets a face).
  Mesh box = test::make_box(Vec3(-3, -3, -3), Vec3(3, 3, 3));
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (Vec3& p : box.vertices) p = turn * p + Vec3(0.4, -0.3, 0.2);
  expect_local_matches_whole(test::make_sphere(Vec3(0, 0, 0), 4.0, 160, 80), box, "sphere and turned box");
}

TEST(LocalBoolean, SplitsAVertexWhereNearFacesMeetInTwoFans) {
  // Two small cubes through the top of a slab, in diagonally adjacent squares of its 1 mm grid:
  // the slab's near faces are those two squares' triangles, which share only the corner between
  // them.
  const Mesh slab = test::make_subdivided_box(Vec3(0, 0, 0), Vec3(4, 4, 1), 4);
  const Mesh cubes = concatenated(test::make_box(Vec3(0.3, 0.3, 0.8), Vec3(0.7, 0.7, 1.2)),
                                  test::make_box(Vec3(1.3, 1.3, 0.8), Vec3(1.7, 1.7, 1.2)));
  expect_local_matches_whole(slab, cubes, "slab and two cubes");
}

TEST(LocalBoolean, DecidesShellsThatDoNotCrossByAPointTest) {
  const Mesh box = test::make_subdivided_box(Vec3(-5, -5, -5), Vec3(5, 5, 5), 4);
  const Mesh inner = test::make_sphere(Vec3(0.5, 0, 0), 2.0, 24, 12);
  const Mesh apart = test::make_sphere(Vec3(20, 0, 0), 2.0, 24, 12);
  const std::optional<Mesh> nested_union = fabrication_internal::local_boolean(box, inner, true);
  const std::optional<Mesh> nested_intersection = fabrication_internal::local_boolean(box, inner, false);
  const std::optional<Mesh> apart_union = fabrication_internal::local_boolean(box, apart, true);
  const std::optional<Mesh> apart_intersection = fabrication_internal::local_boolean(box, apart, false);
  ASSERT_TRUE(nested_union && nested_intersection && apart_union && apart_intersection);
  EXPECT_EQ(nested_union->num_faces(), box.num_faces());
  EXPECT_NEAR(signed_volume(*nested_union), 1000.0, 1e-9);
  EXPECT_EQ(nested_intersection->num_faces(), inner.num_faces());
  EXPECT_NEAR(signed_volume(*nested_intersection), signed_volume(inner), 1e-12);
  EXPECT_EQ(apart_union->num_faces(), box.num_faces() + apart.num_faces());
  EXPECT_TRUE(apart_intersection->empty());
}

TEST(LocalBoolean, LeavesCoplanarOverlapsToTheWholeBoolean) {
  // Two boxes sharing parts of three face planes: the local probes cannot tell which copy stays.
  const Mesh a = test::make_box(Vec3(0, 0, 0), Vec3(2, 2, 2));
  const Mesh b = test::make_box(Vec3(1, 0, 0), Vec3(3, 2, 2));
  EXPECT_FALSE(fabrication_internal::local_boolean(a, b, true).has_value());
  const Mesh joined = fabrication_internal::rounded_union(a, b, "boxes");
  EXPECT_TRUE(is_valid_solid(joined));
  EXPECT_NEAR(signed_volume(joined), 12.0, 1e-12);
}

// Two balls through the top of a slab, 12 mm apart: their unions with the slab meet it along two
// curves that no face joins, two clusters. The slab (b) stays; the balls (a) change, as E_i does.
Mesh two_balls(const Vec3& first, const Vec3& second) {
  return concatenated(test::make_sphere(first, 2.0, 32, 16), test::make_sphere(second, 2.0, 32, 16));
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.faces, b.faces);
}

// Shells of `a` that meet nothing of b ask a point-in-solid test of b, which the Booleans that share
// a cache build once: a ball inside the slab goes, a ball far above it stays, the same as the whole
// corefinement decides, for the first union (which builds the test) and the next (which reuses it).
TEST(LocalBoolean, SharesTheSecondOperandsPointInSolidTest) {
  const Mesh slab = test::make_subdivided_box(Vec3(-10, -10, -4), Vec3(22, 10, 1), 16);
  auto balls = [](const Vec3& far) {
    return concatenated(concatenated(test::make_sphere(Vec3(0.1, 0.2, 0.7), 2.0, 32, 16),
                                     test::make_sphere(Vec3(5.3, 0.4, -1.6), 2.0, 32, 16)),  // inside the slab
                        test::make_sphere(far, 2.0, 32, 16));
  };
  fabrication_internal::CorefinementCache cache;
  for (const Vec3& far : {Vec3(5.2, 0.3, 8.1), Vec3(-4.1, 2.2, 9.3)}) {
    const Mesh a = balls(far);
    const Mesh cached = fabrication_internal::rounded_union(a, slab, "balls", nullptr, true, &cache);
    expect_same_mesh(cached, fabrication_internal::rounded_union(a, slab, "balls", nullptr, false));
    std::string problem;
    EXPECT_TRUE(is_valid_solid(cached, &problem)) << problem;
    // The inside ball adds nothing; the far one all of its volume.
    const double crossing = signed_volume(fabrication_internal::rounded_union(test::make_sphere(Vec3(0.1, 0.2, 0.7), 2.0, 32, 16),
                                                                              slab, "ball"));
    EXPECT_NEAR(signed_volume(cached), crossing + signed_volume(test::make_sphere(far, 2.0, 32, 16)), 1e-9 * crossing);
  }
}

TEST(LocalBoolean, TakesClustersMetBeforeFromTheCacheAndGivesTheSameMesh) {
  const Mesh slab = test::make_subdivided_box(Vec3(-10, -10, -4), Vec3(22, 10, 1), 16);
  const Mesh before = two_balls(Vec3(0.1, 0.2, 0.7), Vec3(12.3, -0.4, 0.9));
  // Only the second ball moved: the first one's cluster is the same as before.
  const Mesh after = two_balls(Vec3(0.1, 0.2, 0.7), Vec3(12.6, -0.1, 0.5));
  fabrication_internal::CorefinementCache cache;
  auto cached = [&](const Mesh& balls) { return fabrication_internal::rounded_union(balls, slab, "balls", nullptr, true, &cache); };
  auto whole = [&](const Mesh& balls) { return fabrication_internal::rounded_union(balls, slab, "balls", nullptr, false); };

  // The rounded unions put the faces in one canonical order: the meshes compare as they are.
  const Mesh first = cached(before);
  EXPECT_EQ(cache.clusters_computed(), 2);
  EXPECT_EQ(cache.clusters_reused(), 0);
  expect_same_mesh(first, whole(before));
  expect_same_mesh(cached(before), first);
  EXPECT_EQ(cache.clusters_computed(), 2);
  EXPECT_EQ(cache.clusters_reused(), 2);

  const Mesh moved = cached(after);
  EXPECT_EQ(cache.clusters_computed(), 3);  // the moved ball's
  EXPECT_EQ(cache.clusters_reused(), 3);    // the ball that stayed
  expect_same_mesh(moved, whole(after));
  std::string problem;
  EXPECT_TRUE(is_valid_solid(moved, &problem)) << problem;
  // Inclusion-exclusion against the intersection (not cached): |a ∪ b| + |a ∩ b| = |a| + |b|.
  const double both = signed_volume(moved) + signed_volume(fabrication_internal::rounded_intersection(after, slab, "balls"));
  EXPECT_NEAR(both, signed_volume(after) + signed_volume(slab), 1e-9 * signed_volume(slab));
}

TEST(LocalBoolean, FindsFacesThatOnlyTouchOrBarelyCross) {
  // A four-sided pyramid standing in a slab, its apex on the slab's top face, then 1 um through
  // it, then 1 um below it: the faces about the apex touch or cross the top face's triangles, or
  // come within 1 um of them, where the cheap plane test must leave the decision to the exact one.
  const Mesh slab = test::make_subdivided_box(Vec3(-4, -4, -2), Vec3(4, 4, 1), 8);
  for (const double apex_z : {1.0, 1.0 + 1e-6, 1.0 - 1e-6}) {
    Mesh pyramid;
    pyramid.vertices = {Vec3(-1.3, -1.1, -1), Vec3(1.2, -1.3, -1), Vec3(1.1, 1.2, -1), Vec3(-1.2, 1.3, -1), Vec3(0.1, 0.05, apex_z)};
    pyramid.faces = {{0, 2, 1}, {0, 3, 2}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
    std::string problem;
    ASSERT_TRUE(is_valid_solid(pyramid, &problem)) << problem;
    SCOPED_TRACE("apex at z = " + std::to_string(apex_z));
    for (const bool unite : {true, false}) {
      const Mesh local = unite ? fabrication_internal::rounded_union(slab, pyramid, "slab and pyramid", nullptr, true)
                               : fabrication_internal::rounded_intersection(slab, pyramid, "slab and pyramid", nullptr, true);
      const Mesh whole = unite ? fabrication_internal::rounded_union(slab, pyramid, "slab and pyramid", nullptr, false)
                               : fabrication_internal::rounded_intersection(slab, pyramid, "slab and pyramid", nullptr, false);
      EXPECT_EQ(local.vertices, whole.vertices);
      EXPECT_EQ(local.faces, whole.faces);
    }
  }
}

TEST(LocalBoolean, DecidesFacesWhoseBoxesMeetButThatMeetNothingAsFarFaces) {
  // Two balls 0.05 mm apart along a diagonal: the boxes of the faces facing each other meet, the
  // faces do not. No cluster is corefined; the union is both balls, the intersection nothing.
  const Mesh ball = test::make_sphere(Vec3(0, 0, 0), 2.0, 32, 16);
  const double apart = 4.05 / std::sqrt(2.0);
  const Mesh other = test::make_sphere(Vec3(apart, apart, 0.01), 2.0, 32, 16);
  fabrication_internal::CorefinementCache cache;
  const std::optional<Mesh> joined = fabrication_internal::local_boolean(ball, other, true, &cache);
  ASSERT_TRUE(joined.has_value());
  EXPECT_EQ(joined->num_faces(), ball.num_faces() + other.num_faces());
  EXPECT_NEAR(signed_volume(*joined), signed_volume(ball) + signed_volume(other), 1e-9);
  EXPECT_EQ(cache.clusters_computed(), 0);
  const std::optional<Mesh> common = fabrication_internal::local_boolean(ball, other, false);
  ASSERT_TRUE(common.has_value());
  EXPECT_TRUE(common->empty());
}

}  // namespace
}  // namespace rotomill
