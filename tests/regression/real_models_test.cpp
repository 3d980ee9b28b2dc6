// SPDX-License-Identifier: GPL-3.0-or-later
// Long real-model regression (ctest label "regression"): the whole pipeline with default options
// on every shared model, checked by invariants rather than golden numbers.
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "rotomill/visibility.h"
#include "support/models.h"

#include <gtest/gtest.h>

#include <set>

using namespace rotomill;

class RealModel : public ::testing::TestWithParam<std::string> {};

TEST_P(RealModel, PlanRespectsStockRegionsAndVisibility) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  const auto path = rotomill::test::shared_models_dir() / (GetParam() + ".obj");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " missing";
  PlanOptions options;
  Progress quiet(true);
  const PlanResult plan = run_plan(path, options, quiet);

  // The model lies in the stock with the margin.
  for (const Vec3& p : plan.model.vertices) {
    ASSERT_LE(std::hypot(p.y(), p.z()), options.stock.diameter / 2 - options.stock.margin + 1e-6);
    ASSERT_LE(std::abs(p.x()), options.stock.length / 2 - options.stock.margin + 1e-6);
  }
  EXPECT_TRUE(plan.placement.fits);
  // Regions: non-empty, disjoint, visible along +X / -X on the working mesh, one label per face.
  ASSERT_FALSE(plan.regions.top.empty());
  ASSERT_FALSE(plan.regions.bottom.empty());
  std::set<int> top(plan.regions.top.begin(), plan.regions.top.end());
  for (int f : plan.regions.bottom) EXPECT_FALSE(top.count(f));
  const VisibilityScene scene(plan.working);
  const FaceBitset plus = scene.visible_faces(Vec3::UnitX()), minus = scene.visible_faces(-Vec3::UnitX());
  for (int f : plan.regions.top) EXPECT_TRUE(plus.test(f));
  for (int f : plan.regions.bottom) EXPECT_TRUE(minus.test(f));
  EXPECT_EQ(static_cast<int>(plan.face_region.size()), plan.working.num_faces());
  // The working mesh is still a closed solid of about the model's volume.
  const MeshReport report = inspect_mesh(plan.working);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented());
  EXPECT_NEAR(report.signed_volume, signed_volume(plan.model), 0.01 * signed_volume(plan.model));
  // Outputs are written and readable.
  const auto dir = rotomill::test::fresh_temp_dir("regression-" + GetParam());
  write_plan(plan, options, dir);
  EXPECT_EQ(read_ply_face_int_property(dir / "segmentation.ply", "label").size(), plan.face_region.size());
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(SharedModels, RealModel, ::testing::Values("kitten", "moai", "3holes", "david", "BU"));
