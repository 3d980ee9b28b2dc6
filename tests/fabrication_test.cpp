// SPDX-License-Identifier: GPL-3.0-or-later
// Fabrication sequence (paper 3.5): frames, the stock, removal solids, ordering, and whole plans
// on a box whose answer is known.
#include "fabrication/booleans.h"
#include "fabrication/stock_chain.h"
#include "rotomill/charts.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <string>
#include <cmath>

namespace rotomill {
namespace {

TEST(StepTransform, TurnsEveryLabelDirectionToPlusZ) {
  const int n = 12;
  const std::vector<Vec3> dirs = label_directions(n);
  for (int label = 0; label < n + 2; ++label) {
    const Mat4 t = step_transform(label, n);
    const Mat3 r = t.block<3, 3>(0, 0);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_LT((r * r.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((r * dirs[label] - Vec3::UnitZ()).norm(), 1e-12) << "label " << label;
    if (label < n) {
      EXPECT_LT((r * Vec3::UnitX() - Vec3::UnitX()).norm(), 1e-12) << "side steps keep the rotary axis";
    }
  }
}

TEST(Stock, CylinderIsAValidSolidOfTheRightVolume) {
  StockOptions stock;
  stock.diameter = 50.0;
  stock.length = 80.0;
  const int segments = 64;
  const Mesh m = stock_cylinder(stock, segments);
  std::string problem;
  EXPECT_TRUE(is_valid_solid(m, &problem)) << problem;
  const double polygon_area = 0.5 * segments * std::sin(2.0 * M_PI / segments) * 25.0 * 25.0;
  EXPECT_NEAR(signed_volume(m), polygon_area * 80.0, 1e-6);
  // Rings along the length: no side face more than ten times longer than a segment is wide.
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = m.vertices[f[(k + 1) % 3]] - m.vertices[f[k]];
      EXPECT_LE(std::abs(e.x()), 10.0 * 2.0 * M_PI * 25.0 / segments + 1e-9);
    }
}

// A square grid of 2^k + 1 points a side with heights f(x, y).
template <class F>
HeightGrid square_grid(int cells, double spacing, F f) {
  HeightGrid grid;
  grid.x0 = -0.5 * cells * spacing;
  grid.y0 = -0.5 * cells * spacing + 0.1;
  grid.spacing = spacing;
  grid.nx = grid.ny = cells + 1;
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) grid.z.push_back(f(grid.x0 + spacing * i, grid.y0 + spacing * j));
  return grid;
}

TEST(HeightGridSolid, APlaneTakesTwoTrianglesAndHasTheExactVolume) {
  const HeightGrid grid = square_grid(32, 0.5, [](double x, double y) { return 1.0 + 0.1 * x + 0.05 * y; });
  const HeightSolid k = height_grid_solid(grid, -2.0);
  std::string problem;
  ASSERT_TRUE(is_valid_solid(k.solid, &problem)) << problem;
  // Two top triangles, the four corners dropped to the bottom plus its centre: 4 walls of two
  // triangles and a bottom fan of four.
  EXPECT_EQ(k.solid.num_faces(), 2 + 8 + 4);
  const double side = 32 * 0.5;
  const double cx = grid.x0 + 0.5 * side, cy = grid.y0 + 0.5 * side;
  EXPECT_NEAR(signed_volume(k.solid), (1.0 + 0.1 * cx + 0.05 * cy + 2.0) * side * side, 1e-9);
  for (std::size_t p = 0; p < grid.z.size(); ++p) EXPECT_NEAR(k.surface.z[p], grid.z[p], 1e-12);
}

TEST(HeightGridSolid, StaysInItsBandsAndCoarsensWhereTheyAreWide) {
  // A bump with a sharp crease in a flat plain; exact on the left half, a 0.3 band on the right.
  auto bump = [](double x, double y) { return std::max(0.0, 3.0 - std::hypot(x - 2.0, y) - 0.2 * std::abs(x - 2.0)); };
  HeightGrid grid = square_grid(64, 0.25, bump);
  const HeightSolid exact = height_grid_solid(grid, -1.0);
  grid.z_low = grid.z;
  grid.z_high = grid.z;
  for (int j = 0; j < grid.ny; ++j)
    for (int i = grid.nx / 2; i < grid.nx; ++i) grid.z_high[i + grid.nx * j] += 0.3;
  const HeightSolid banded = height_grid_solid(grid, -1.0);
  for (const HeightSolid* k : {&exact, &banded}) {
    std::string problem;
    ASSERT_TRUE(is_valid_solid(k->solid, &problem)) << problem;
  }
  for (std::size_t p = 0; p < grid.z.size(); ++p) {
    EXPECT_NEAR(exact.surface.z[p], grid.z[p], 1e-9);
    EXPECT_GE(banded.surface.z[p], grid.z_low[p] - 1e-9);
    EXPECT_LE(banded.surface.z[p], grid.z_high[p] + 1e-9);
  }
  // The flat plain needs few triangles: far fewer than the 2 * 64^2 of the full grid.
  EXPECT_LT(exact.solid.num_faces(), 2 * 64 * 64 / 2);
  EXPECT_LT(banded.solid.num_faces(), exact.solid.num_faces());
  EXPECT_GT(signed_volume(banded.solid), signed_volume(exact.solid));
}

TEST(HeightGridSolid, JittersFlatBandedRegionsWithinTheirBands) {
  // A flat plane with a +-0.04 band: its vertices leave the plane by at most 0.1 um, and no two
  // neighbouring top triangles are coplanar (coplanar neighbours make corefinement slow).
  HeightGrid grid = square_grid(16, 0.5, [](double, double) { return 1.0; });
  grid.z_low.assign(grid.z.size(), 0.96);
  grid.z_high.assign(grid.z.size(), 1.04);
  const HeightSolid k = height_grid_solid(grid, -1.0);
  std::string problem;
  ASSERT_TRUE(is_valid_solid(k.solid, &problem)) << problem;
  double largest = 0.0;
  int off_plane = 0;
  for (const Vec3& p : k.solid.vertices)
    if (p.z() > 0.0) {
      largest = std::max(largest, std::abs(p.z() - 1.0));
      off_plane += p.z() != 1.0;
    }
  EXPECT_LE(largest, 1e-4 + 1e-12);
  EXPECT_GT(off_plane, 0);
  std::vector<Vec3> normals;
  for (const Face& f : k.solid.faces) {
    const Vec3& a = k.solid.vertices[f[0]];
    const Vec3& b = k.solid.vertices[f[1]];
    const Vec3& c = k.solid.vertices[f[2]];
    if (a.z() > 0.0 && b.z() > 0.0 && c.z() > 0.0) normals.push_back((b - a).cross(c - a).normalized());
  }
  ASSERT_EQ(normals.size(), 2u) << "a band this wide takes the two coarsest triangles";
  EXPECT_LT(normals[0].dot(normals[1]), 1.0 - 1e-15);
}

TEST(HeightGridSolid, RejectsGridsItCannotTriangulate) {
  HeightGrid grid = square_grid(32, 0.5, [](double, double) { return 1.0; });
  EXPECT_THROW((void)height_grid_solid(grid, 2.0), Error) << "heights below the bottom";
  grid.nx = 31;
  EXPECT_THROW((void)height_grid_solid(grid, -2.0), Error) << "not square";
}

// A removal domain [-half, half]^2 x [z_bottom, z_top] that clears everywhere down to `clear_floor`.
RemovalDomain open_domain(double half, double z_bottom, double z_top, double clear_floor) {
  RemovalDomain domain;
  domain.x_min = domain.y_min = -half;
  domain.x_max = domain.y_max = half;
  domain.z_bottom = z_bottom;
  domain.z_top = z_top;
  domain.clear_x_min = -100;
  domain.clear_x_max = 100;
  domain.clear_floor = clear_floor;
  domain.phase_x = 0.3819;  // grid points off the box's round coordinates
  domain.phase_y = 0.2361;
  return domain;
}

TEST(RemovalHeights, FloorWallsAndClearanceOnABox) {
  // A box whose top (z = 5) is the floor.
  const Mesh box = test::make_subdivided_box(Vec3(-10, -10, -5), Vec3(10, 10, 5), 8);
  const std::vector<Vec3> normals = face_normals(box);
  std::vector<int> floor;
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() > 0.9) floor.push_back(f);
  RemovalDomain domain = open_domain(30, -30, 30, -2);
  FabricationOptions options;
  options.grid_spacing = 0.1;
  const double rise = 1.0 / std::tan(options.wall_angle_deg * M_PI / 180.0);
  {
    const HeightGrid h = removal_heights(box, floor, {}, domain, options);
    EXPECT_NEAR(h.height(0.0, 0.0), 5.0 - options.floor_offset, 1e-9) << "the floor sits just inside the part";
    EXPECT_NEAR(h.height(3.0, -4.0), 5.0 - options.floor_offset, 1e-9);
    // Just outside the border the wall rises at the wall angle; the clearance caps it: the centre
    // of a ball of the clearance radius resting on the box's edge.
    EXPECT_NEAR(h.height(10.1, 0.0), 5.0 + 0.1 * rise, 0.02);
    const double c = options.clearance;
    // (within the error of linear interpolation over 0.1 mm cells of a curvature of 9 per mm)
    EXPECT_NEAR(h.height(10.4, 0.0), 5.0 + std::sqrt(c * c - 0.4 * 0.4), 0.02);
    // Farther out nothing of the part is near: the column is cleared down to the floor of clearing.
    EXPECT_NEAR(h.height(15.0, 0.0), -2.0, 1e-9);
    EXPECT_NEAR(h.height(0.0, 25.0), -2.0, 1e-9);
  }
  {
    // Outside the clearing range only the walls remove stock.
    domain.clear_x_min = -10;
    domain.clear_x_max = 10;
    const HeightGrid h = removal_heights(box, floor, {}, domain, options);
    EXPECT_NEAR(h.height(14.0, 0.0), 5.0 + 4.0 * rise, 0.05);
    EXPECT_NEAR(h.height(25.0, 0.0), 30.0, 1e-9) << "far from the floor the walls are above the stock";
  }
}

// Faces of `mesh` whose normal points up: the floor of a step milling from +Z.
std::vector<int> upward_faces(const Mesh& mesh) {
  const std::vector<Vec3> normals = face_normals(mesh);
  std::vector<int> up;
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (normals[f].z() > 0.9) up.push_back(f);
  return up;
}

TEST(RemovalHeights, ClearanceIsTheBallOffsetAndGrowsWithTheExtra) {
  // A wide plate whose top (z = 2) belongs to another step: over it the clearance is the plate
  // plus the clearance radius (plus the step's extra), everywhere within the plate.
  const Mesh plate = test::make_subdivided_box(Vec3(-10, -10, -2), Vec3(10, 10, 2), 6);
  RemovalDomain domain = open_domain(15, -20, 20, -10);
  FabricationOptions options;
  options.grid_spacing = 0.2;
  const HeightGrid base = removal_heights(plate, {}, {}, domain, options);
  domain.clearance_extra = 0.3;
  const HeightGrid more = removal_heights(plate, {}, {}, domain, options);
  for (double x : {-8.0, 0.0, 5.5}) {
    EXPECT_NEAR(base.height(x, 1.0), 2.0 + options.clearance, 1e-9);
    EXPECT_NEAR(more.height(x, 1.0), 2.0 + options.clearance + 0.3, 1e-9);
  }
  // Beside the plate the ball rests on its edge: sqrt(r^2 - d^2) above the edge at distance d.
  const double r = options.clearance + 0.3;
  EXPECT_NEAR(more.height(10.3, 1.0), 2.0 + std::sqrt(r * r - 0.3 * 0.3), 0.02);
  EXPECT_NEAR(more.height(12.0, 1.0), -10.0, 1e-9) << "out of reach of the ball: cleared to the floor";
}

TEST(RemovalHeights, BandsSinkIntoThickFloorsOnlyAndFreeTheSpaceAboveTheStock) {
  FabricationOptions options;
  options.grid_spacing = 0.2;
  const RemovalDomain domain = open_domain(15, -20, 20, -10);
  // A thick slab: under its floor the band reaches floor_sink down at the border and
  // floor_sink_slope deeper per mm away from it; a thin one: half its thickness at most.
  const Mesh thick = test::make_subdivided_box(Vec3(-5, -5, -3), Vec3(5, 5, 3), 4);
  const Mesh thin = test::make_subdivided_box(Vec3(-5, -5, -0.1), Vec3(5, 5, 0.1), 4);
  const HeightGrid a = removal_heights(thick, upward_faces(thick), {}, domain, options);
  const HeightGrid b = removal_heights(thin, upward_faces(thin), {}, domain, options);
  FabricationOptions flat = options;
  flat.floor_sink_slope = 0.0;
  const HeightGrid a0 = removal_heights(thick, upward_faces(thick), {}, domain, flat);
  auto index_near = [](const HeightGrid& g, double x, double y) {
    const int i = static_cast<int>(std::lround((x - g.x0) / g.spacing)), j = static_cast<int>(std::lround((y - g.y0) / g.spacing));
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(g.nx) * j;
  };
  const std::size_t pa = index_near(a, 1.0, 1.0), pb = index_near(b, 1.0, 1.0), edge = index_near(a, 4.8, 1.0);
  EXPECT_NEAR(a.z[pa], 3.0 - options.floor_offset, 1e-9);
  EXPECT_NEAR(a0.z_low[pa], a0.z[pa] - options.floor_sink, 1e-9) << "without the slope, floor_sink everywhere";
  EXPECT_NEAR(a.z_low[pa], 0.0, 1e-9) << "4 mm from the border: down to the middle of the slab";
  const double from_border = 5.0 - (a.x0 + a.spacing * static_cast<double>(edge % a.nx));  // the border sample is at x = 5
  EXPECT_NEAR(a.z_low[edge], a.z[edge] - (options.floor_sink + options.floor_sink_slope * from_border), 0.02);
  EXPECT_NEAR(a.z_high[pa], a.z[pa] + options.surface_tolerance, 1e-9);
  EXPECT_NEAR(b.z_low[pb], 0.0, 1e-9) << "never past the middle of the slab";
  // With a stock, a column whose H lies above the stock may take any height above it, and a
  // column without stock any height at all. Clearing only over |x| <= 6, so that beyond it the
  // walls rise above the stock.
  RemovalDomain held = domain;
  held.clear_x_min = -6.0;
  held.clear_x_max = 6.0;
  const Mesh stock = test::make_subdivided_box(Vec3(-12, -12, -8), Vec3(12, 12, 4), 2);
  const HeightGrid c = removal_heights(thick, upward_faces(thick), {}, held, options, &stock);
  const std::size_t above = index_near(c, 9.0, 0.0), outside = index_near(c, 0.0, 13.5), beside = index_near(c, 0.0, 5.8);
  EXPECT_GT(c.z[above], 4.0);
  EXPECT_NEAR(c.z_high[above], held.z_top, 1e-9);
  EXPECT_GT(c.z_low[above], 4.0);
  EXPECT_LT(c.z_low[outside], held.clear_floor);
  EXPECT_NEAR(c.z_high[outside], held.z_top, 1e-9);
  EXPECT_NEAR(c.z_high[beside], c.z[beside] + options.clearance_tolerance, 1e-9) << "clearance decides beside the slab";
}

TEST(RemovalHeights, RefusesAGridTooFineForTheStock) {
  const Mesh box = test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 2);
  FabricationOptions options;
  options.grid_spacing = 0.04;  // 104 mm / 0.04 mm: 4097 points a side, over the 2049 allowed
  EXPECT_THROW((void)removal_heights(box, {}, {}, open_domain(52, -40, 40, -10), options), UsageError);
  options.grid_spacing = 0.0509;  // the spacing the message suggests
  EXPECT_NO_THROW((void)removal_field(box, {}, {}, open_domain(52, -40, 40, -10), options));
}

TEST(RemovalHeights, CoverKeepsOtherChartsUnderStock) {
  // A valley along y: the floor is the gentle +x face (rising 0.4 per mm); the -x face belongs to
  // another chart and rises 3 per mm, steeper than the walls (1/tan 25 deg = 2.14 per mm), so the
  // walls alone would expose it; with cover it stays under protect_offset of stock.
  Mesh valley;
  valley.vertices = {{-10, -10, 30}, {0, -10, 0}, {10, -10, 4}, {-10, 10, 30}, {0, 10, 0}, {10, 10, 4}};
  valley.faces = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  const RemovalDomain domain = open_domain(20, -20, 40, -20);
  FabricationOptions options;
  options.grid_spacing = 0.1;
  options.clearance = 20.0;  // so large that only the walls and the cover decide
  const std::vector<int> floor{2, 3}, other{0, 1};
  const HeightGrid open = removal_heights(valley, floor, {}, domain, options);
  const HeightGrid covered = removal_heights(valley, floor, other, domain, options);
  EXPECT_NEAR(open.height(5.0, 0.0), 2.0 - options.floor_offset, 1e-6);
  EXPECT_NEAR(covered.height(5.0, 0.0), 2.0 - options.floor_offset, 1e-6);
  for (double x = -9.0; x <= -1.0; x += 1.0) {
    const double surface = -3.0 * x;
    EXPECT_LT(open.height(x, 1.0), surface - 0.5) << "walls alone expose the steep face at x = " << x;
    EXPECT_NEAR(covered.height(x, 1.0), surface + options.protect_offset, 1e-6) << x;
  }
}

// A steep protected face between the grid points (unit spacing): its cover reaches the points
// within a cell of its footprint, each raised to what the face reaches over the four cells around
// it (its top, 5, where the plane bound 25 (y - 1) + 25 allows; 0 at y = 0); not the points
// within a cell of the step's own faces, nor any point farther away.
TEST(RemovalHeights, CoverBetweenGridPointsRaisesThePointsAroundASteepFace) {
  Mesh part;
  part.vertices = {{1.4, 1.0, 0.0}, {1.6, 1.0, 0.0}, {1.5, 1.2, 5.0}, {2.5, 2.5, 0.0}, {3.0, 2.5, 0.0}, {2.5, 3.0, 0.0}};
  part.faces = {{0, 1, 2}, {3, 4, 5}};
  RemovalField field;
  field.walls = HeightGrid{0.0, 0.0, 1.0, 5, 5, std::vector<double>(25, 0.0), {}, {}};
  const double none = -std::numeric_limits<double>::infinity();
  field.cover.assign(25, none);
  field.floor.assign(25, none);
  cover_between_grid_points(field, part, {1}, {0});
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) {
      const double z = field.cover[i + 5 * j];
      const bool around = (i == 1 || i == 2) && j <= 2;
      const bool own = i >= 2 && j >= 2;
      if (!around || own) {
        EXPECT_EQ(z, none) << i << ", " << j;
      } else {
        EXPECT_NEAR(z, j == 0 ? 0.0 : 5.0, 1e-9) << i << ", " << j;
      }
    }
}

// A protected face whose centroid the grid triangle under it leaves in the removal region (unit
// cells, H = 0 with bands of +-0.01): grid point (1, 2) hangs on it by 0.1 only and is free, (2, 2)
// by 0.7 and also holds a face of the step's own (weight 0.1 there, 0.8 on (1, 1)). The free
// corner goes up to the cap (the face's top + protect_offset), (2, 2) as far as the rest asks, and
// (1, 1), where the own face hangs most, stays. Both faces end where they must be: the protected
// one out of reach whatever the solid does within its bands, the own one still reached.
TEST(RemovalHeights, KeepOffProtectedCentroidsRaisesFreeCornersAndKeepsOwnFaces) {
  Mesh part;
  part.vertices = {{1.0, 1.0, 0.05}, {1.6, 1.0, 0.05}, {1.0, 1.3, 0.05},  // own, centroid (1.2, 1.1, 0.05)
                   {1.4, 1.6, 0.0},  {2.0, 1.6, 0.0},  {1.7, 2.2, 0.6}};  // protected, centroid (1.7, 1.8, 0.2)
  part.faces = {{0, 1, 2}, {3, 4, 5}};
  std::vector<Vec3> centroids;
  for (const Face& t : part.faces) centroids.push_back((part.vertices[t[0]] + part.vertices[t[1]] + part.vertices[t[2]]) / 3.0);
  FabricationOptions options;
  RemovalDomain domain;
  domain.z_top = 10.0;
  auto flat = [] { return HeightGrid{0.0, 0.0, 1.0, 4, 4, std::vector<double>(16, 0.0), std::vector<double>(16, -0.01), std::vector<double>(16, 0.01)}; };
  auto at = [](int i, int j) { return static_cast<std::size_t>(i + 4 * j); };
  auto interpolate = [](const HeightGrid& g, const std::vector<double>& values, const Vec3& c) {
    HeightGrid copy = g;
    copy.z = values;
    return copy.height(c.x(), c.y());
  };

  HeightGrid heights = flat();
  ASSERT_GE(centroids[1].z(), heights.height(1.7, 1.8) - options.conflict_tolerance) << "reached before";
  EXPECT_EQ(keep_off_protected_centroids(heights, part, centroids, {1}, {0}, domain, options), 1);
  EXPECT_NEAR(heights.z[at(1, 2)], 0.6 + options.protect_offset, 1e-12) << "the free corner, up to the cap";
  // the rest, 0.26 - 0.1 * 0.65 = 0.195 of the bands' bottom at the centroid, from (2, 2) alone
  EXPECT_NEAR(heights.z[at(2, 2)], 0.195 / 0.7 + options.surface_tolerance - 0.01, 1e-9);
  EXPECT_EQ(heights.z[at(1, 1)], 0.0);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i)
      if (!((i == 1 && j == 2) || (i == 2 && j == 2))) {
        EXPECT_EQ(heights.z[at(i, j)], 0.0) << i << ", " << j;
      }
  // out of reach even where the solid runs along the bottoms of its bands; reached along the tops
  EXPECT_GE(interpolate(heights, heights.z_low, centroids[1]), centroids[1].z() + options.conflict_tolerance);
  EXPECT_LE(interpolate(heights, heights.z_high, centroids[0]), centroids[0].z() + options.conflict_tolerance + 1e-12);

  // With the own face lower, (2, 2) has no room for the rest: nothing is raised at all.
  Mesh lower = part;
  for (int v = 0; v < 3; ++v) lower.vertices[v].z() = -0.005;
  std::vector<Vec3> lower_centroids = centroids;
  lower_centroids[0].z() = -0.005;
  heights = flat();
  EXPECT_EQ(keep_off_protected_centroids(heights, lower, lower_centroids, {1}, {0}, domain, options), 0);
  EXPECT_EQ(heights.z, flat().z);
  EXPECT_EQ(heights.z_low, flat().z_low);
  EXPECT_EQ(heights.z_high, flat().z_high);
}

TEST(ConflictOrder, FollowsEquationEightAndItsTieBreak) {
  // Milling 0 before 1 would take 5 mm2 of chart 1; milling 1 first costs nothing.
  const std::vector<std::vector<double>> m = {{0, 5, 0}, {0, 0, 0}, {0, 0, 0}};
  const std::vector<int> order = conflict_order(m);
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0], 1) << "ties on cost go to the chart others conflict with most (gain 5)";
  EXPECT_DOUBLE_EQ(order_cost(m, order), 0.0);
  EXPECT_DOUBLE_EQ(order_cost(m, {0, 1, 2}), 5.0);
  // A cross-conflict cannot be avoided: the cheaper direction goes first.
  const std::vector<std::vector<double>> cross = {{0, 2}, {7, 0}};
  EXPECT_EQ(conflict_order(cross), (std::vector<int>{0, 1}));
}

// A part labelled by its face normals, N = 4: +Z, +Y, -Z, -Y are the side labels 0..3, +-X the ends.
struct LabelledPart {
  Mesh mesh;
  std::vector<int> labels;
  std::vector<Chart> charts;
};

LabelledPart labelled_by_normals(Mesh mesh) {
  LabelledPart part;
  part.mesh = std::move(mesh);
  const std::vector<Vec3> dirs = label_directions(4);
  for (const Vec3& n : face_normals(part.mesh)) {
    int best = 0;
    for (int l = 1; l < 6; ++l)
      if (n.dot(dirs[l]) > n.dot(dirs[best])) best = l;
    part.labels.push_back(best);
  }
  part.charts = charts_of(part.mesh, face_adjacency(part.mesh), part.labels, 4);
  return part;
}

LabelledPart labelled_box() { return labelled_by_normals(test::make_subdivided_box(Vec3(-20, -12, -12), Vec3(20, 12, 12), 6)); }

TEST(PlanFabrication, BoxGivesFourSidesTwoEndsAndAMold) {
  const LabelledPart box = labelled_box();
  StockOptions stock;  // 60 x 100 mm
  FabricationOptions options;
  options.grid_spacing = 0.5;
  const FabricationPlan plan = plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, options);
  ASSERT_EQ(plan.steps.size(), 7u);
  std::vector<double> angles;
  for (const FabricationStep& s : plan.steps)
    if (s.kind == StepKind::side) angles.push_back(s.a_deg);
  std::sort(angles.begin(), angles.end());
  EXPECT_EQ(angles, (std::vector<double>{0, 90, 180, 270}));
  EXPECT_EQ(plan.steps[4].kind, StepKind::top) << "equal end areas: the top goes first";
  EXPECT_EQ(plan.steps[5].kind, StepKind::mold);
  EXPECT_EQ(plan.steps[6].kind, StepKind::bottom);
  EXPECT_NEAR(plan.wrong_direction_area, 0.0, 1e-9);
  EXPECT_NEAR(plan.unmilled_area, 0.0, 1e-9);
  for (const FabricationStep& s : plan.steps) {
    std::string problem;
    EXPECT_TRUE(is_valid_solid(s.target, &problem)) << s.name << ": " << problem;
    if (s.kind == StepKind::mold) continue;
    EXPECT_TRUE(is_valid_solid(s.stock, &problem)) << s.name << ": " << problem;
    EXPECT_LE(signed_volume(s.target), signed_volume(s.stock) + 1e-6) << s.name;
    EXPECT_GT(s.volume_removed, 0.0) << s.name;
    EXPECT_GE(signed_volume(s.target), plan.model_volume - 1e-6) << s.name << " keeps the part";
  }
  // Nested clearances: each milling step keeps clearance_step more than the one before.
  int milled = 0;
  for (const FabricationStep& s : plan.steps)
    if (s.kind != StepKind::mold) {
      EXPECT_NEAR(s.clearance, options.clearance + options.clearance_step * milled++, 1e-12) << s.name;
    }
  // Consecutive steps hand over the same solid in two frames.
  for (std::size_t i = 0; i + 1 < plan.steps.size(); ++i) {
    const FabricationStep& a = plan.steps[i];
    const FabricationStep* b = &plan.steps[i + 1];
    if (a.kind == StepKind::mold) continue;
    if (b->kind == StepKind::mold) b = &plan.steps[i + 2];
    EXPECT_NEAR(signed_volume(a.target), signed_volume(b->stock), 1e-6);
  }
  // The box is what is left, up to the thin wedges along its edges.
  EXPECT_GE(plan.waste_volume, -1e-6);
  EXPECT_LT(plan.waste_volume, 0.01 * plan.model_volume);
}

// A side step clears around the part only along its length, so its clearance ends in a cliff
// across the stock at each end. Each later side step stops two grid cells further inside the
// part's ends (the cliffs never share a cell, which made corefinement slow), but never beyond
// the end regions' levels: the end steps clear everything beyond those, so the part comes out
// as clean as before. A capsule's round ends leave room for the stagger (a box's flat ends none).
TEST(PlanFabrication, SideStepsStopClearingStaggeredInsideTheEndRegions) {
  const LabelledPart capsule = labelled_by_normals(test::make_capsule(Vec3::UnitX(), 10.0, 30.0, 32, 8));
  const int top = 4, bottom = 5;  // labels of +X and -X
  StockOptions stock;
  FabricationOptions options;
  options.grid_spacing = 0.5;
  const FabricationPlan plan = plan_fabrication(capsule.mesh, capsule.labels, capsule.charts, 4, stock, options);
  // The end regions' levels: the innermost x on their borders.
  const BoundingBox box = bounding_box(capsule.mesh);
  const auto adjacency = face_adjacency(capsule.mesh);
  double top_level = box.max.x(), bottom_level = box.min.x();
  for (int f = 0; f < capsule.mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int g = adjacency[f][k];
      const int label = capsule.labels[f];
      if (g < 0 || capsule.labels[g] == label || (label != top && label != bottom)) continue;
      for (int v : {capsule.mesh.faces[f][k], capsule.mesh.faces[f][(k + 1) % 3]}) {
        const double x = capsule.mesh.vertices[v].x();
        if (label == top) top_level = std::min(top_level, x);
        else bottom_level = std::max(bottom_level, x);
      }
    }
  ASSERT_GT(box.max.x() - top_level, 2.0) << "the capsule's caps leave room";
  std::vector<const FabricationStep*> sides;
  for (const FabricationStep& s : plan.steps)
    if (s.kind == StepKind::side) sides.push_back(&s);
  ASSERT_EQ(sides.size(), 4u);
  const double positions = static_cast<double>(sides.size() - 1);
  const double top_stagger = std::min(2.0 * options.grid_spacing, (box.max.x() - top_level) / positions);
  const double bottom_stagger = std::min(2.0 * options.grid_spacing, (bottom_level - box.min.x()) / positions);
  for (std::size_t i = 0; i < sides.size(); ++i) {
    EXPECT_NEAR(sides[i]->clearing_x_min, box.min.x() + bottom_stagger * static_cast<double>(i), 1e-9) << sides[i]->name;
    EXPECT_NEAR(sides[i]->clearing_x_max, box.max.x() - top_stagger * static_cast<double>(i), 1e-9) << sides[i]->name;
  }
  EXPECT_GE(sides.back()->clearing_x_max, top_level - 1e-9);
  EXPECT_LE(sides.back()->clearing_x_min, bottom_level + 1e-9);
  for (const FabricationStep& s : plan.steps) {
    std::string problem;
    EXPECT_TRUE(is_valid_solid(s.target, &problem)) << s.name << ": " << problem;
    if (s.kind != StepKind::side) {
      EXPECT_EQ(s.clearing_x_min, s.clearing_x_max) << s.name;
    }
  }
  EXPECT_NEAR(plan.unmilled_area, 0.0, 1e-9);
  // Nothing more is left on the part than the wedges along the chart borders.
  EXPECT_GE(plan.waste_volume, -1e-6);
  EXPECT_LT(plan.waste_volume, 0.01 * plan.model_volume);
}

TEST(PlanFabrication, RoundedAndExactBooleansAgreeOnTheBox) {
  const LabelledPart box = labelled_box();
  StockOptions stock;
  FabricationOptions options;
  options.grid_spacing = 0.5;
  const FabricationPlan rounded = plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, options);
  options.exact_booleans = true;
  const FabricationPlan exact = plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, options);
  EXPECT_FALSE(rounded.exact_chain);
  EXPECT_TRUE(exact.exact_chain);
  ASSERT_EQ(rounded.steps.size(), exact.steps.size());
  for (std::size_t i = 0; i < exact.steps.size(); ++i) {
    const FabricationStep& r = rounded.steps[i];
    const FabricationStep& e = exact.steps[i];
    EXPECT_EQ(r.name, e.name);
    EXPECT_TRUE(is_valid_solid(r.target)) << r.name;
    // Rounding after every Boolean instead of once moves new points by a few units in the last place.
    EXPECT_NEAR(signed_volume(r.target), signed_volume(e.target), 1e-9 * signed_volume(e.target)) << r.name;
    EXPECT_NEAR(r.volume_removed, e.volume_removed, 1e-6) << r.name;
  }
  EXPECT_NEAR(rounded.waste_volume, exact.waste_volume, 1e-6);
}

// A removal solid that intersects itself makes the rounded chain's first result invalid: the
// chain is then computed on exact coordinates.
// The rounded chain checks each intermediate solid where rounding can break it: at features
// below a micrometre. A removal solid with such a fold (a cap turned over its edge: 10 nm, above
// what the mending flips) passes through the intersection and is caught there.
TEST(StockChain, FallsBackToExactCoordinatesWhenASolidIsInvalid) {
  const Mesh stock = test::make_box(Vec3(-10, -10, -10), Vec3(10, 10, 10));
  const Mesh part = test::make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const Mesh plain = test::make_box(Vec3(-9, -9, -9), Vec3(9, 9, 9));
  const Mesh folded = test::split_face_near_edge(plain, -1e-5);
  ASSERT_FALSE(is_valid_solid(folded));
  auto what = [](std::size_t i, const char* operation) { return "step " + std::to_string(i) + ": " + operation; };
  const fabrication_internal::StockChain good = fabrication_internal::stock_chain(stock, 1, [&](std::size_t) -> const Mesh& { return plain; }, part, false, true, what, nullptr);
  EXPECT_FALSE(good.exact);
  ASSERT_EQ(good.results.size(), 1u);
  EXPECT_NEAR(signed_volume(good.results[0]), 18.0 * 18.0 * 18.0, 1e-9);
  const fabrication_internal::StockChain broken = fabrication_internal::stock_chain(stock, 1, [&](std::size_t) -> const Mesh& { return folded; }, part, false, true, what, nullptr);
  EXPECT_TRUE(broken.exact);
  EXPECT_EQ(broken.results.size(), 1u);
}

TEST(StockChain, TheRoundingCheckSeesFoldsAtSmallFeaturesAndAtMendedPoints) {
  const Mesh plain = test::make_subdivided_box(Vec3(-9, -9, -9), Vec3(9, 9, 9), 3);
  EXPECT_TRUE(fabrication_internal::is_valid_after_rounding(plain, {}));
  EXPECT_FALSE(fabrication_internal::is_valid_after_rounding(test::split_face_near_edge(plain, -1e-5), {}));
  // A fold of 0.1 mm is no rounding damage and is not looked for, unless it is next to a mended point.
  const Mesh wide = test::split_face_near_edge(plain, -0.1);
  ASSERT_FALSE(is_valid_solid(wide));
  EXPECT_TRUE(fabrication_internal::is_valid_after_rounding(wide, {}));
  EXPECT_FALSE(fabrication_internal::is_valid_after_rounding(wide, {wide.vertices.back()}));
}

// x rounded to the nearest float, through memory: GCC 12 can fold the plain round trip away
// (see float_rounding_cgal.cpp), which would make these checks pass whatever the code does.
double nearest_float(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

// Coordinates rounded to floats the plain way, as any STL writer does.
Mesh rounded_to_floats(Mesh mesh) {
  for (Vec3& p : mesh.vertices)
    for (int k = 0; k < 3; ++k) p[k] = nearest_float(p[k]);
  return mesh;
}

bool all_floats(const Mesh& mesh) {
  for (const Vec3& p : mesh.vertices)
    for (int k = 0; k < 3; ++k)
      if (nearest_float(p[k]) != p[k]) return false;
  return true;
}

// Rounds `solid`, valid in doubles but not once plainly rounded to floats, with
// round_to_float_solid, and checks what every mending must give: a valid solid on floats with no
// face left crossing.
Mesh mended_for_floats(const Mesh& solid, FloatRounding& report) {
  EXPECT_TRUE(is_valid_solid(solid));
  EXPECT_FALSE(is_valid_solid(rounded_to_floats(solid))) << "plain rounding must break this solid";
  const Mesh rounded = round_to_float_solid(solid, &report);
  std::string problem;
  EXPECT_TRUE(is_valid_solid(rounded, &problem)) << problem;
  EXPECT_TRUE(all_floats(rounded));
  EXPECT_EQ(report.defective_faces, 0);
  return rounded;
}

// A unit box far from the origin, where floats are 1.2e-4 apart, with a feature of 1e-6 that the
// floats erase: the cap's apex lands on its long edge, the needle's ends on one point.
TEST(FloatRounding, FlipsACapThatTheFloatsFlatten) {
  const Mesh capped = test::split_face_near_edge(test::make_box(Vec3(1024, 1024, 1024), Vec3(1025, 1025, 1025)), 1e-6);
  FloatRounding report;
  const Mesh rounded = mended_for_floats(capped, report);
  EXPECT_GE(report.flipped, 1);
  EXPECT_NEAR(signed_volume(rounded), 1.0, 1e-5);
}

TEST(FloatRounding, CollapsesANeedleThatTheFloatsClose) {
  const Mesh box = test::make_box(Vec3(1024, 1024, 1024), Vec3(1025, 1025, 1025));
  FloatRounding report;
  const Mesh rounded = mended_for_floats(test::split_edge_near_vertex(box, 1e-6), report);
  EXPECT_EQ(report.collapsed, 1);
  EXPECT_EQ(rounded.num_faces(), box.num_faces());
  EXPECT_NEAR(signed_volume(rounded), 1.0, 1e-9);
}

TEST(FloatRounding, OnlyRoundsAWellShapedSolid) {
  const Mesh sphere = test::make_sphere(Vec3(0.1, 0.2, 0.3), 10.3, 48, 24);
  FloatRounding report;
  const Mesh rounded = round_to_float_solid(sphere, &report);
  EXPECT_TRUE(all_floats(rounded));
  EXPECT_EQ(rounded.faces, sphere.faces);
  EXPECT_EQ(report.collapsed + report.flipped + report.defective_faces, 0);
  for (int v = 0; v < sphere.num_vertices(); ++v)
    EXPECT_LE((rounded.vertices[v] - sphere.vertices[v]).cwiseAbs().maxCoeff(), 0x1p-20);
}

TEST(PlanFabrication, RejectsAPartThatDoesNotFitTheStock) {
  const LabelledPart box = labelled_box();
  StockOptions stock;
  stock.diameter = 30.0;  // the box's corners are 17 mm from the axis
  EXPECT_THROW((void)plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, {}), InfeasibleError);
}

// The part's check runs alongside the visibility: its failure must still come out as the error,
// after the tasks have ended.
TEST(PlanFabrication, RejectsAPartThatIntersectsItself) {
  LabelledPart box = labelled_box();
  // The vertex nearest the centre of the +Z face pushed through the -Z face: its faces cross it.
  int centre = 0;
  for (int v = 0; v < box.mesh.num_vertices(); ++v)
    if ((box.mesh.vertices[v] - Vec3(0, 0, 12)).norm() < (box.mesh.vertices[centre] - Vec3(0, 0, 12)).norm()) centre = v;
  box.mesh.vertices[centre].z() = -20.0;
  try {
    (void)plan_fabrication(box.mesh, box.labels, box.charts, 4, StockOptions{}, {});
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be milled as a solid: it intersects itself"), std::string::npos) << e.what();
  }
}

TEST(PlanFabrication, StartsFromAStockMeshAndChecksItsMargin) {
  const LabelledPart box = labelled_box();  // 40 x 24 x 24 mm
  StockOptions stock;
  FabricationOptions options;
  options.grid_spacing = 0.5;
  // A square bar stock, 2 mm around the box: 1 mm margin fits.
  const Mesh bar = test::make_box(Vec3(-30, -14, -14), Vec3(30, 14, 14));
  const FabricationPlan plan = plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, options, nullptr, &bar);
  ASSERT_EQ(plan.steps.size(), 7u);
  EXPECT_NEAR(signed_volume(plan.steps[0].stock), signed_volume(bar), 1e-6) << "the chain starts from the given stock";
  EXPECT_LT(plan.waste_volume, 0.01 * plan.model_volume);
  // A 3 mm margin does not: the message says by how much (1 mm).
  stock.margin = 3.0;
  try {
    (void)plan_fabrication(box.mesh, box.labels, box.charts, 4, stock, options, nullptr, &bar);
    FAIL() << "expected InfeasibleError";
  } catch (const InfeasibleError& e) {
    EXPECT_NE(std::string(e.what()).find("by 1.000 mm"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rotomill
