// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/placement.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <numbers>

using namespace rotomill;

namespace {

double max_radius(const Mesh& m) {
  double r = 0.0;
  for (const Vec3& p : m.vertices) r = std::max(r, std::hypot(p.y(), p.z()));
  return r;
}

}  // namespace

TEST(Placement, RotationToXIsProper) {
  for (const Vec3& d : {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 0, 1), Vec3(0.3, -0.4, 0.866).normalized()}) {
    const Mat3 r = rotation_to_x(d);
    EXPECT_NEAR((r * d - Vec3::UnitX()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_NEAR((r * r.transpose() - Mat3::Identity()).norm(), 0.0, 1e-12);
  }
}

TEST(Placement, SmallestEnclosingCircle) {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 100; ++i) {
    const double a = 2 * std::numbers::pi * i / 100;
    pts.emplace_back(3 + 2 * std::cos(a) * (i % 3 == 0 ? 1.0 : 0.5), -1 + 2 * std::sin(a) * (i % 3 == 0 ? 1.0 : 0.5));
  }
  const Circle c = smallest_enclosing_circle(pts);
  EXPECT_NEAR(c.radius, 2.0, 1e-3);
  EXPECT_NEAR(c.center.x(), 3.0, 1e-3);
  EXPECT_NEAR(c.center.y(), -1.0, 1e-3);
  for (const auto& p : pts) EXPECT_LE((p - c.center).norm(), c.radius + 1e-9);
}

TEST(Placement, FitScalesToTheTighterOfRadiusAndLength) {
  // Cylinder of radius 1 and length 10 along (0,1,0) placed off-centre.
  const Mesh cyl = rotomill::test::make_cylinder(Vec3(5, 7, -3), Vec3::UnitY(), 1.0, 10.0, 64, 4);
  const StockFitter fitter(cyl, {.diameter = 60, .length = 100, .margin = 1}, {});
  const Placement p = fitter.place(Vec3::UnitY());
  // Radius allows 29, length allows 98/10 = 9.8: the length binds.
  EXPECT_NEAR(p.scale, 9.8, 1e-9);
  EXPECT_TRUE(p.fits);
  const Mesh placed = transformed(cyl, p.transform);
  const BoundingBox box = bounding_box(placed);
  EXPECT_NEAR(box.min.x(), -49.0, 1e-6);
  EXPECT_NEAR(box.max.x(), 49.0, 1e-6);
  EXPECT_NEAR(max_radius(placed), 9.8, 1e-6);  // centred on the axis
}

TEST(Placement, ModelLengthAndNoScale) {
  const Mesh cyl = rotomill::test::make_cylinder(Vec3::Zero(), Vec3::UnitZ(), 5.0, 20.0, 64, 4);
  const StockOptions stock{.diameter = 30, .length = 50, .margin = 1};
  {
    const StockFitter fitter(cyl, stock, {.mode = ScaleMode::model_length, .model_length = 40});
    const Placement p = fitter.place(Vec3::UnitZ());
    EXPECT_NEAR(p.scale, 2.0, 1e-12);
    EXPECT_NEAR(p.model_length, 40.0, 1e-9);
    EXPECT_TRUE(p.fits);  // radius 10 <= 15 - 1
  }
  {
    const StockFitter fitter(cyl, stock, {.mode = ScaleMode::model_length, .model_length = 60});
    EXPECT_FALSE(fitter.fits(Vec3::UnitZ()));  // longer than the stock
    EXPECT_NEAR(fitter.max_model_length(Vec3::UnitZ()), 48.0, 1e-9);  // 50 - 2 margins (radius allows 56)
  }
  {
    const StockFitter fitter(cyl, stock, {.mode = ScaleMode::none});
    const Placement p = fitter.place(Vec3::UnitZ());
    EXPECT_DOUBLE_EQ(p.scale, 1.0);
    EXPECT_TRUE(p.fits);
    // Across the cylinder the silhouette's enclosing radius is sqrt(10^2 + 5^2) = 11.2 <= 14.
    EXPECT_TRUE(fitter.fits(Vec3::UnitX()));
    const StockFitter narrow(cyl, {.diameter = 20, .length = 50, .margin = 1}, {.mode = ScaleMode::none});
    EXPECT_TRUE(narrow.fits(Vec3::UnitZ()));   // radius 5 <= 9
    EXPECT_FALSE(narrow.fits(Vec3::UnitX()));  // radius 11.2 > 9
    EXPECT_NEAR(narrow.extent(Vec3::UnitX()).radius, std::sqrt(125.0), 1e-9);
  }
}

TEST(Placement, KittenFitsInsideStockWithMargin) {
  const Mesh kitten = read_mesh(rotomill::test::bundled_kitten());
  const StockOptions stock{.diameter = 72, .length = 88, .margin = 1};
  const StockFitter fitter(kitten, stock, {.mode = ScaleMode::model_length, .model_length = 70});
  for (const Vec3& d : {Vec3(0, 0, 1), Vec3(0.6, 0, 0.8), Vec3(0, 1, 0)}) {
    const Placement p = fitter.place(d);
    const Mesh placed = transformed(kitten, p.transform);
    const BoundingBox box = bounding_box(placed);
    EXPECT_NEAR(box.extent().x(), 70.0, 1e-6);
    EXPECT_NEAR(box.min.x(), -box.max.x(), 1e-6);
    EXPECT_NEAR(max_radius(placed), p.model_radius, 1e-6);
    EXPECT_EQ(p.fits, p.model_radius <= 35.0 + 1e-9);
  }
}

TEST(Placement, RejectsImpossibleStock) {
  const Mesh cube = rotomill::test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(StockFitter(cube, {.diameter = 4, .length = 10, .margin = 1}, {}), InputError);
  EXPECT_THROW(StockFitter(cube, {.diameter = -1, .length = 10, .margin = 0}, {}), InputError);
}
