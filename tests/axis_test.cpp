// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/axis.h"
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <numbers>
#include <queue>
#include <set>

using namespace rotomill;

namespace {

double axis_angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / std::numbers::pi;
}

// Checks disjoint, connected, visible along their direction.
void expect_valid_regions(const Mesh& mesh, const VisibilityScene& scene, const Vec3& d, const EndRegions& r) {
  std::set<int> top(r.top.begin(), r.top.end()), bottom(r.bottom.begin(), r.bottom.end());
  ASSERT_FALSE(top.empty());
  ASSERT_FALSE(bottom.empty());
  for (int f : top) EXPECT_FALSE(bottom.count(f)) << "regions must be disjoint";
  const FaceBitset plus = scene.visible_faces(d), minus = scene.visible_faces(Vec3(-d));
  for (int f : top) EXPECT_TRUE(plus.test(f));
  for (int f : bottom) EXPECT_TRUE(minus.test(f));
  const auto adjacency = face_adjacency(mesh);
  for (const std::set<int>* region : {&top, &bottom}) {
    std::set<int> reached{*region->begin()};
    std::queue<int> queue;
    queue.push(*region->begin());
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop();
      for (int g : adjacency[f])
        if (g >= 0 && region->count(g) && reached.insert(g).second) queue.push(g);
    }
    EXPECT_EQ(reached.size(), region->size()) << "region must be edge-connected";
  }
}

AxisResult search(const Mesh& mesh, AxisOptions options = {}) {
  const VisibilityScene scene(mesh);
  return search_rotation_axis(mesh, scene, options);
}

}  // namespace

TEST(AxisCandidates, FibonacciHemisphereIsUniformAndUnit) {
  const auto dirs = fibonacci_hemisphere(2000);
  ASSERT_EQ(dirs.size(), 2000u);
  int upper_half = 0;
  for (const Vec3& d : dirs) {
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    EXPECT_GE(d.z(), 0.0);
    upper_half += d.z() > 0.5;
  }
  // Area of the cap z > 0.5 is half of the hemisphere's.
  EXPECT_NEAR(upper_half, 1000, 5);
}

TEST(AxisSearch, CylinderLongAxis) {
  const Vec3 axis = Vec3(1, 2, 0.5).normalized();
  const Mesh cylinder = rotomill::test::make_cylinder(Vec3(0.3, -0.2, 0.1), axis, 1.0, 6.0, 48, 24);
  const AxisResult r = search(cylinder);
  EXPECT_LT(axis_angle_deg(r.best.direction, axis), 2.0);
  const VisibilityScene scene(cylinder);
  expect_valid_regions(cylinder, scene, r.best.direction, r.regions);
  EXPECT_EQ(static_cast<int>(r.ranking.size()), 5);
  for (std::size_t k = 1; k < r.ranking.size(); ++k)
    EXPECT_LE(r.ranking[k].score.total(), r.ranking[k - 1].score.total());
}

TEST(AxisSearch, CapsuleLongAxis) {
  const Vec3 axis = Vec3(-0.3, 0.2, 1.0).normalized();
  const Mesh capsule = rotomill::test::make_capsule(axis, 1.0, 5.0, 48, 12);
  const AxisResult r = search(capsule);
  EXPECT_LT(axis_angle_deg(r.best.direction, axis), 2.0);
}

TEST(AxisSearch, ElongatedBoxLongAxis) {
  // Box elongated along a rotated X. Its flat ends give the best top/bottom score.
  Mesh box = rotomill::test::make_subdivided_box(Vec3(-4, -1, -0.7), Vec3(4, 1, 0.7), 6);
  const Mat3 rot = Eigen::AngleAxisd(0.4, Vec3(0.2, 0.9, 0.4).normalized()).toRotationMatrix();
  Mat4 t = Mat4::Identity();
  t.topLeftCorner<3, 3>() = rot;
  box = transformed(box, t);
  const AxisResult r = search(box);
  EXPECT_LT(axis_angle_deg(r.best.direction, rot * Vec3::UnitX()), 2.0);
  const VisibilityScene scene(box);
  expect_valid_regions(box, scene, r.best.direction, r.regions);
  // The ends are exactly the two square caps (2 * 6^2 triangles each).
  EXPECT_EQ(r.regions.top.size(), 72u);
  EXPECT_EQ(r.regions.bottom.size(), 72u);
}

TEST(AxisSearch, ScoreMatchesEquationsOnABox) {
  // Axis +X of a unit cube: ends are the two x-faces (score a*1 each), sides have n.d = 0 (score a).
  const Mesh cube = rotomill::test::make_subdivided_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 2);
  const VisibilityScene scene(cube);
  const EndRegions r = grow_end_regions(make_region_growth_context(cube), scene, Vec3::UnitX(), 0.05);
  const AxisScore s = score_axis(face_normals(cube), face_areas(cube), Vec3::UnitX(), r);
  EXPECT_NEAR(s.top, 1.0, 1e-12);
  EXPECT_NEAR(s.bottom, 1.0, 1e-12);
  EXPECT_NEAR(s.side, 4.0, 1e-12);
}

TEST(AxisSearch, FastSearchEqualsBruteForce) {
  Mesh kitten = read_mesh(rotomill::test::bundled_kitten());
  kitten = taubin_smooth(kitten, {.smooth_iterations = 100});
  const VisibilityScene scene(kitten);
  AxisOptions options;
  options.candidates = 200;
  const AxisResult fast = search_rotation_axis(kitten, scene, options);
  const AxisResult slow = search_rotation_axis_brute_force(kitten, scene, options);
  EXPECT_LT(axis_angle_deg(fast.best.direction, slow.best.direction), 2.0);
  options.coarse_stride = 1;
  const AxisResult exhaustive = search_rotation_axis(kitten, scene, options);
  // Lazy growth gives exactly the brute-force regions, so exhaustive lazy == brute force.
  EXPECT_EQ(exhaustive.best.direction, slow.best.direction);
  EXPECT_DOUBLE_EQ(exhaustive.best.score.total(), slow.best.score.total());
  EXPECT_EQ(exhaustive.regions.top, slow.regions.top);
  EXPECT_EQ(exhaustive.regions.bottom, slow.regions.bottom);
  expect_valid_regions(kitten, scene, fast.best.direction, fast.regions);
}

TEST(AxisSearch, RejectingEveryCandidateIsInfeasible) {
  const Mesh cube = rotomill::test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const VisibilityScene scene(cube);
  EXPECT_THROW((void)search_rotation_axis(cube, scene, {}, [](const Vec3&) { return false; }), InfeasibleError);
}

TEST(AxisSearch, Deterministic) {
  const Mesh kitten = taubin_smooth(read_mesh(rotomill::test::bundled_kitten()), {.smooth_iterations = 50});
  AxisOptions options;
  options.candidates = 300;
  const AxisResult a = search(kitten, options), b = search(kitten, options);
  EXPECT_EQ(a.best.direction, b.best.direction);
  EXPECT_EQ(a.regions.top, b.regions.top);
  EXPECT_EQ(a.best.score.total(), b.best.score.total());
}
