// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/visibility.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <numbers>

using namespace rotomill;
using rotomill::test::make_box;
using rotomill::test::make_subdivided_box;

TEST(Visibility, BackFacesAreNeverVisible) {
  const Mesh box = make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 4);
  const VisibilityScene scene(box);
  const FaceBitset up = scene.visible_faces(Vec3::UnitZ());
  const auto normals = face_normals(box);
  int expected = 0;
  for (int f = 0; f < box.num_faces(); ++f) {
    const bool top = normals[f].z() > 0.5;
    expected += top;
    EXPECT_EQ(up.test(f), top) << "face " << f;
  }
  EXPECT_EQ(up.count(), expected);
  EXPECT_EQ(expected, 2 * 16);
}

TEST(Visibility, FaceUnderASlabIsOccluded) {
  // A floor box and a slab hovering over its left half: from +Z the floor's top faces under the
  // slab are hidden, the others are seen; from -Z nothing of the floor's top is seen.
  const Mesh floor = make_subdivided_box(Vec3(-2, -1, -1), Vec3(2, 1, 0), 8);
  const Mesh slab = make_box(Vec3(-3, -2, 1), Vec3(0, 2, 1.5));
  const Mesh scene_mesh = concatenated(floor, slab);
  const VisibilityScene scene(scene_mesh);
  const FaceBitset up = scene.visible_faces(Vec3::UnitZ());
  const auto normals = face_normals(scene_mesh);
  const auto centroids = face_centroids(scene_mesh);
  int hidden = 0, seen = 0;
  for (int f = 0; f < floor.num_faces(); ++f) {
    if (normals[f].z() < 0.5) continue;
    if (centroids[f].x() < 0.0) {
      EXPECT_FALSE(up.test(f)) << "floor face under the slab must be occluded";
      ++hidden;
    } else {
      EXPECT_TRUE(up.test(f));
      ++seen;
    }
  }
  EXPECT_GT(hidden, 0);
  EXPECT_GT(seen, 0);
  // The slab's own top faces are visible.
  for (int f = floor.num_faces(); f < scene_mesh.num_faces(); ++f)
    if (normals[f].z() > 0.5) {
      EXPECT_TRUE(up.test(f));
    }
}

TEST(Visibility, AngleMarginRejectsGrazingFaces) {
  // A tilted plane (as a thin box) facing mostly sideways: visible from +Z with margin 0, not with 60 degrees.
  Mesh box = make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const double a = 20.0 * std::numbers::pi / 180.0;  // top face normal tilted 70 degrees from +Z
  Mat4 t = Mat4::Identity();
  t.topLeftCorner<3, 3>() = Eigen::AngleAxisd(std::numbers::pi / 2 - a, Vec3::UnitX()).toRotationMatrix();
  box = transformed(box, t);
  const VisibilityScene scene(box);
  EXPECT_GT(scene.visible_faces(Vec3::UnitZ(), {.min_angle_deg = 0.0}).count(), 0);
  const int steep = scene.visible_faces(Vec3::UnitZ(), {.min_angle_deg = 30.0}).count();
  const int loose = scene.visible_faces(Vec3::UnitZ(), {.min_angle_deg = 10.0}).count();
  EXPECT_LT(steep, loose);
}

TEST(Visibility, CornerSamplesCatchPartialOcclusion) {
  // A slab covering only a strip of one big floor triangle pair, away from the centroids.
  const Mesh floor = make_box(Vec3(-2, -2, -1), Vec3(2, 2, 0));
  const Mesh strip = make_box(Vec3(1.4, -3, 1), Vec3(3, 3, 2));
  const Mesh m = concatenated(floor, strip);
  const VisibilityScene scene(m);
  const auto normals = face_normals(m);
  int centroid_only = 0, with_corners = 0;
  const FaceBitset a = scene.visible_faces(Vec3::UnitZ());
  const FaceBitset b = scene.visible_faces(Vec3::UnitZ(), {.corner_samples = true, .corner_weight = 0.95});
  for (int f = 0; f < floor.num_faces(); ++f)
    if (normals[f].z() > 0.5) {
      centroid_only += a.test(f);
      with_corners += b.test(f);
    }
  EXPECT_EQ(centroid_only, 2);
  EXPECT_LT(with_corners, 2);
}

TEST(Visibility, BatchedEqualsSingleAndIsDeterministic) {
  const Mesh kitten = read_mesh(rotomill::test::bundled_kitten());
  const VisibilityScene scene(kitten);
  std::vector<Vec3> dirs;
  for (int k = 0; k < 12; ++k) dirs.emplace_back(0.0, std::sin(k * 0.5236), std::cos(k * 0.5236));
  const auto batched = scene.visible_faces(dirs);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    EXPECT_EQ(batched[i], scene.visible_faces(dirs[i]));
    // A closed solid: some but not all faces are visible, and never more than face it.
    const int count = batched[i].count();
    EXPECT_GT(count, kitten.num_faces() / 10);
    EXPECT_LT(count, kitten.num_faces() / 2 + kitten.num_faces() / 10);
  }
  std::vector<std::uint8_t> free_flags;
  std::vector<int> faces(100);
  for (int i = 0; i < 100; ++i) faces[i] = i * 37;
  scene.unoccluded(dirs[0], faces, {}, free_flags);
  const auto& normals = scene.normals();
  for (int i = 0; i < 100; ++i)
    if (normals[faces[i]].dot(dirs[0]) > 0.0) {
      EXPECT_EQ(free_flags[i] != 0, batched[0].test(faces[i]));
    }
}

// visible_among is visible_faces restricted to the given faces, in their order, with the
// options' angle margin and corner samples too.
TEST(Visibility, VisibleAmongIsTheFullTestOnTheGivenFaces) {
  const Mesh kitten = read_mesh(rotomill::test::bundled_kitten());
  const VisibilityScene scene(kitten);
  std::vector<int> faces;
  for (int f = kitten.num_faces() - 1; f >= 0; f -= 7) faces.push_back(f);  // descending, not the scene's order
  VisibilityOptions strict;
  strict.min_angle_deg = 10.0;
  strict.corner_samples = true;
  for (const VisibilityOptions& options : {VisibilityOptions{}, strict})
    for (int k = 0; k < 8; ++k) {
      const Vec3 d(std::cos(k * 0.785), std::sin(k * 0.785) * 0.6, std::sin(k * 0.785) * 0.8);
      const FaceBitset all = scene.visible_faces(d.normalized(), options);
      std::vector<std::uint8_t> seen;
      scene.visible_among(d.normalized(), faces, options, seen);
      ASSERT_EQ(seen.size(), faces.size());
      int visible = 0;
      for (std::size_t i = 0; i < faces.size(); ++i) {
        EXPECT_EQ(seen[i] != 0, all.test(faces[i])) << "face " << faces[i] << " direction " << k;
        visible += seen[i];
      }
      EXPECT_GT(visible, 0);
      EXPECT_LT(visible, static_cast<int>(faces.size()));
    }
}
