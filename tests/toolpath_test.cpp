// SPDX-License-Identifier: GPL-3.0-or-later
// Tool paths on small shapes with known answers: the roughing leaves the allowance, the finishing
// reaches a flat face within the scallop, a pocket deeper than the holder allows is left and
// measured, a held zone is never entered, and no move ever goes below the target's envelope.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/machine.h"
#include "rotomill/toolpath.h"
#include "support/shapes.h"
#include "toolpath/toolpath_detail.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace rotomill {
namespace {

using test::make_box;

// Union of two disjoint-in-interior boxes is awkward to build; a plate with a pedestal on top is
// made as one closed mesh from its outline instead.
Mesh block_with_pedestal(double plate_top, double pedestal_half, double pedestal_top) {
  // Plate [-20,20]^2 x [-10, plate_top] with a pedestal [-p,p]^2 x [plate_top, pedestal_top].
  Mesh m = make_box(Vec3(-20, -20, -10), Vec3(20, 20, plate_top));
  const Mesh p = make_box(Vec3(-pedestal_half, -pedestal_half, plate_top - 1.0), Vec3(pedestal_half, pedestal_half, pedestal_top));
  // Overlapping shells are fine for the drop-cutter and the height maps: only the highest surface counts.
  const int base = m.num_vertices();
  for (const Vec3& v : p.vertices) m.vertices.push_back(v);
  for (const Face& f : p.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  return m;
}

FabricationStep top_step(Mesh target) {
  FabricationStep step;
  step.kind = StepKind::top;
  step.name = "00_top";
  step.target = std::move(target);
  return step;
}

// Lowest tip of the feed moves over a window, sampled every 0.05 mm along each move.
double lowest_feed_over(const Toolpath& path, double x0, double x1, double y0, double y1) {
  double low = 1e9;
  for (std::size_t k = 1; k < path.moves.size(); ++k) {
    const Move& m = path.moves[k];
    if (m.kind != MoveKind::feed) continue;
    const Vec3 a = path.moves[k - 1].tip, b = m.tip;
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.05)));
    for (int q = 0; q <= n; ++q) {
      const Vec3 p = a + (b - a) * (static_cast<double>(q) / n);
      if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) low = std::min(low, p.z());
    }
  }
  return low;
}

TEST(Toolpath, ScallopStepOver) {
  EXPECT_NEAR(scallop_step_over(0.5, 0.01), 2.0 * std::sqrt(0.01 * 0.99), 1e-12);
  EXPECT_THROW((void)scallop_step_over(0.5, 0.0), UsageError);
}

// A rough field on a 0.1 mm grid (about 130 x 70 nodes, rows of more than one word), with
// holes of no material.
toolpath_detail::StepGrid random_grid(std::vector<double>& field, unsigned seed) {
  toolpath_detail::StepGrid grid;
  grid.shape = make_height_map(-6.5, 6.5, -3.5, 3.5, 0.1);
  grid.shape.z.clear();
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> height(0.0, 10.0);
  field.resize(grid.size());
  for (double& z : field) z = height(random) < 1.0 ? HeightMap::empty : height(random);
  return grid;
}

// The brute-force disc maximum: the nodes within `radius` (exact), or the lattice disc with each
// row rounded up by up to a node.
double brute_disc_max(const std::vector<double>& field, const toolpath_detail::StepGrid& grid, int i, int j,
                      double radius, bool exact) {
  const double rn = radius / grid.shape.spacing;
  const int w = static_cast<int>(exact ? std::floor(rn + 1e-9) : std::ceil(rn));
  double best = HeightMap::empty;
  for (int dj = -w; dj <= w; ++dj) {
    const double h = std::sqrt(std::max(0.0, rn * rn - static_cast<double>(dj) * dj));
    const int half = static_cast<int>(exact ? std::floor(h + 1e-9) : std::ceil(h));
    for (int di = -half; di <= half; ++di) {
      const int a = i + di, b = j + dj;
      if (a >= 0 && b >= 0 && a < grid.shape.nx && b < grid.shape.ny) best = std::max(best, field[grid.id(a, b)]);
    }
  }
  return best;
}

TEST(ToolpathMaps, DiscMaximaAreTheBruteForceOnes) {
  std::vector<double> field;
  const toolpath_detail::StepGrid grid = random_grid(field, 13);
  // from a node's own value to discs wider than the grid is tall (a rounded-up disc that wide is
  // taken on blocks: the next test)
  for (const double radius : {0.0, 0.1, 0.25, 0.73, 1.5, 4.9, 9.0}) {
    for (const bool exact : {false, true}) {
      if (!exact && radius > 5.0) continue;
      const std::vector<double> disc = toolpath_detail::disc_max(field, grid, radius, exact);
      int mismatches = 0;
      for (int j = 0; j < grid.shape.ny; ++j)
        for (int i = 0; i < grid.shape.nx; ++i)
          mismatches += disc[grid.id(i, j)] != brute_disc_max(field, grid, i, j, radius, exact);
      EXPECT_EQ(mismatches, 0) << "radius " << radius << " exact " << exact;
    }
  }
  // a grid one node wide and one node tall
  for (const auto& [x1, y1] : {std::pair{0.0, 2.0}, std::pair{2.0, 0.0}}) {
    toolpath_detail::StepGrid thin;
    thin.shape = make_height_map(0.0, x1, 0.0, y1, 0.1);
    std::vector<double> values(thin.size());
    for (std::size_t k = 0; k < values.size(); ++k) values[k] = static_cast<double>((k * 7) % 5);
    const std::vector<double> disc = toolpath_detail::disc_max(values, thin, 0.35, true);
    for (int j = 0; j < thin.shape.ny; ++j)
      for (int i = 0; i < thin.shape.nx; ++i)
        EXPECT_EQ(disc[thin.id(i, j)], brute_disc_max(values, thin, i, j, 0.35, true));
  }
}

TEST(ToolpathMaps, LoweringUnderASegmentTakesTheNodesWithinItsStadium) {
  std::vector<double> field;
  const toolpath_detail::StepGrid grid = random_grid(field, 17);
  std::mt19937 random(5);
  std::uniform_real_distribution<double> x(-7.0, 7.0), y(-4.0, 4.0);
  std::vector<std::pair<Vec3, Vec3>> segments = {
      {Vec3(-2.0, -1.0, 3.0), Vec3(2.0, -1.0, 3.0)},  // along X, on the nodes
      {Vec3(0.5, -3.0, 2.0), Vec3(0.5, 3.0, 2.0)},    // along Y
      {Vec3(1.0, 1.0, 1.0), Vec3(1.0, 1.0, 1.0)},     // a point
      {Vec3(-6.0, -3.0, 4.0), Vec3(6.0, 2.5, 4.0)}};  // across, beyond the grid at one end
  for (int k = 0; k < 40; ++k) segments.push_back({Vec3(x(random), y(random), 5.0), Vec3(x(random), y(random), 5.0)});
  for (const double radius : {0.3, 1.5, 2.05}) {
    for (const auto& [a, b] : segments) {
      std::vector<double> lowered = field;
      toolpath_detail::lower_under_segment(lowered, grid, a, b, radius);
      int mismatches = 0;
      for (int j = 0; j < grid.shape.ny; ++j)
        for (int i = 0; i < grid.shape.nx; ++i) {
          const Vec3 p(grid.x(i), grid.y(j), 0.0);
          const Vec3 d = b - a;
          const double len2 = d.x() * d.x() + d.y() * d.y();
          const double t = len2 > 0.0 ? std::clamp(((p.x() - a.x()) * d.x() + (p.y() - a.y()) * d.y()) / len2, 0.0, 1.0) : 0.0;
          const double ex = p.x() - a.x() - t * d.x(), ey = p.y() - a.y() - t * d.y();
          const double field_value = field[grid.id(i, j)];
          const double expected = ex * ex + ey * ey <= radius * radius + 1e-9 ? std::min(field_value, a.z()) : field_value;
          mismatches += lowered[grid.id(i, j)] != expected;
        }
      EXPECT_EQ(mismatches, 0) << "radius " << radius << " from " << a.transpose() << " to " << b.transpose();
    }
  }
}

TEST(ToolpathMaps, MasksAreTheThresholdedDiscMaxima) {
  std::vector<double> field;
  const toolpath_detail::StepGrid grid = random_grid(field, 7);
  for (const double radius : {0.05, 0.1, 0.37, 0.5, 1.5, 3.2}) {
    for (const bool exact : {false, true}) {
      const toolpath_detail::NodeMask mask = toolpath_detail::dilate(toolpath_detail::above(field, grid, 9.0), grid, radius, exact);
      int mismatches = 0, set = 0;
      for (int j = 0; j < grid.shape.ny; ++j)
        for (int i = 0; i < grid.shape.nx; ++i) {
          const bool expected = brute_disc_max(field, grid, i, j, radius, exact) > 9.0;
          mismatches += mask.test(i, j) != expected;
          set += expected;
        }
      EXPECT_EQ(mismatches, 0) << "radius " << radius << " exact " << exact;
      EXPECT_GT(set, 0);
    }
  }
}

TEST(ToolpathMaps, WideDiscsOnBlocksAreNeverBelowTheExactOnesAndBarelyWider) {
  std::vector<double> field;
  const toolpath_detail::StepGrid grid = random_grid(field, 11);
  // Sparse material: most nodes empty, so a wider disc would show.
  for (double& z : field)
    if (z < 9.5) z = HeightMap::empty;
  for (const double radius : {1.6, 2.5, 3.0}) {
    for (const double block : {0.0, 0.3}) {
      const std::vector<double> coarse = toolpath_detail::disc_max(field, grid, radius, false, block);
      const std::vector<double> wider =
          toolpath_detail::disc_max(field, grid, radius + std::max(0.02 * radius, 2.0 * block) + 0.15, false);
      for (int j = 0; j < grid.shape.ny; ++j)
        for (int i = 0; i < grid.shape.nx; ++i) {
          const std::size_t k = grid.id(i, j);
          ASSERT_GE(coarse[k], brute_disc_max(field, grid, i, j, radius, false)) << radius << " " << block;
          ASSERT_LE(coarse[k], wider[k]) << radius << " " << block;
        }
    }
  }
}

TEST(ToolpathMaps, SectionMasksAgreeWithTheSectionFloors) {
  std::vector<double> field;
  const toolpath_detail::StepGrid grid = random_grid(field, 5);
  // Scattered material from 0 to 30 mm high, so that each section meets some of it.
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (double& z : field) z = unit(random) < 0.015 ? 30.0 * unit(random) : HeightMap::empty;
  // A small assembly so that no disc is wide enough for blocks: the two must agree exactly.
  ToolAssembly tool = default_tools("wood").finishing;
  tool.shank_diameter = 1.2;
  tool.holder_diameter = 1.5;
  tool.stick_out = 16.0;
  tool.holder_length = 4.0;
  for (const bool in_cut : {true, false}) {
    const std::vector<double> floor = toolpath_detail::sections_floor(field, grid, tool, tool.flute_length, -1.0, 1e9, in_cut);
    for (const double z : {0.0, 5.0, 10.0}) {
      const toolpath_detail::NodeMask hit = toolpath_detail::sections_hit(field, grid, tool, tool.flute_length, z, in_cut);
      int mismatches = 0, set = 0;
      for (int j = 0; j < grid.shape.ny; ++j)
        for (int i = 0; i < grid.shape.nx; ++i) {
          const bool expected = floor[grid.id(i, j)] > z;
          mismatches += hit.test(i, j) != expected;
          set += expected;
        }
      EXPECT_EQ(mismatches, 0) << "z " << z << " in_cut " << in_cut;
      EXPECT_GT(set, 0);
      EXPECT_LT(set, static_cast<int>(grid.size()));
    }
  }
}

TEST(Toolpath, RoughingLeavesTheAllowanceAndFinishingReachesTheFace) {
  // Stock: a 40 x 40 x 20 block; target: the plate up to z = 0 with a 10 x 10 pedestal to z = 4.
  const Mesh stock = make_box(Vec3(-20, -20, -10), Vec3(20, 20, 10));
  const FabricationStep step = top_step(block_with_pedestal(0.0, 5.0, 4.0));
  ToolpathOptions options;
  const ToolSet tools = default_tools("wood");
  const StepToolpaths paths = plan_step_toolpaths(step, stock, tools, default_machine(), {}, 0.0, options);
  ASSERT_EQ(paths.paths.size(), 2u);
  const Toolpath& rough = paths.paths[0];
  const Toolpath& finish = paths.paths[1];
  EXPECT_EQ(rough.tool, 1);
  EXPECT_EQ(finish.tool, 2);
  const double r1 = tools.roughing.radius(), a = options.stock_allowance;
  // Over the pedestal (its top grown by the cutter and the allowance), the flat tip never goes
  // below its top plus the allowance; over the open plate it goes down to the plate plus it.
  // (the square inscribed in the pedestal grown by r1 + a: every point there is that close to it)
  const double reach = 5.0 + (r1 + a) / std::sqrt(2.0) - 1e-6;
  EXPECT_GE(lowest_feed_over(rough, -reach, reach, -reach, reach), 4.0 + a - 1e-6);
  EXPECT_NEAR(lowest_feed_over(rough, -20, -10, -20, 20), 0.0 + a, 1e-6);
  // The finisher's ball touches the pedestal's top and the plate: tip on the faces.
  EXPECT_NEAR(lowest_feed_over(finish, -4, 4, -4, 4), 4.0, 1e-6);
  EXPECT_NEAR(lowest_feed_over(finish, -15, -10, -15, 15), 0.0, 1e-6);
  // Nothing is out of reach on this shallow part: the roughing's clean-up passes leave no more
  // than the allowance beside the pedestal, which the finisher's neck may pass through.
  EXPECT_EQ(paths.unreached.area, 0.0);
  // Every path starts and ends at the safe height, above the stock.
  for (const Toolpath& p : paths.paths) {
    EXPECT_NEAR(p.moves.front().tip.z(), paths.safe_z, 1e-9);
    EXPECT_NEAR(p.moves.back().tip.z(), paths.safe_z, 1e-9);
  }
  EXPECT_GT(paths.safe_z, 10.0);
}

TEST(Toolpath, TheModelToKeepStandsWhereTheTargetStraysInsideIt) {
  // The plan's target is the plate up to z = 0; the model has a 10 x 10 boss up to z = 2 there
  // (as where a restored part lies inside the model): with the model to keep, no flute goes into
  // the boss, and the finisher runs over its top; without it, the tools cut it away.
  const Mesh stock = make_box(Vec3(-20, -20, -10), Vec3(20, 20, 10));
  const FabricationStep step = top_step(make_box(Vec3(-20, -20, -10), Vec3(20, 20, 0.0)));
  const Mesh model = block_with_pedestal(-1.0, 5.0, 2.0);
  const ToolSet tools = default_tools("wood");
  const ToolpathOptions options;
  const StepToolpaths kept = plan_step_toolpaths(step, stock, tools, default_machine(), {}, 0.0, options, nullptr, &model);
  const StepToolpaths cut = plan_step_toolpaths(step, stock, tools, default_machine(), {}, 0.0, options);
  ASSERT_EQ(kept.paths.size(), 2u);
  ASSERT_EQ(cut.paths.size(), 2u);
  const double a = options.stock_allowance, r1 = tools.roughing.radius();
  const double reach = 5.0 + (r1 + a) / std::sqrt(2.0) - 1e-6;
  EXPECT_GE(lowest_feed_over(kept.paths[0], -reach, reach, -reach, reach), 2.0 + a - 1e-6);
  EXPECT_NEAR(lowest_feed_over(kept.paths[1], -4, 4, -4, 4), 2.0, 1e-6);
  EXPECT_NEAR(lowest_feed_over(kept.paths[1], -15, -10, -15, 15), 0.0, 1e-6);  // the plate is still finished
  EXPECT_NEAR(lowest_feed_over(cut.paths[1], -4, 4, -4, 4), 0.0, 1e-6);
  // What the flutes leave over the boss (the step's removal surface) is its top, never below.
  const HeightMap& removal = kept.removal;
  for (int j = 0; j < removal.ny; ++j)
    for (int i = 0; i < removal.nx; ++i)
      if (std::abs(removal.x(i)) < 4.0 && std::abs(removal.y(j)) < 4.0) {
        EXPECT_GE(removal.at(i, j), 2.0 - 1e-6);
      }
}

TEST(Toolpath, APocketDeeperThanTheHolderAllowsIsLeftAndMeasured) {
  // A 40 x 40 block whose target has a 6 x 6 pocket 60 mm deep: the 20 mm holder cannot follow
  // the 1 mm ball further than its stick-out below the block's top.
  const double top = 10.0, bottom = -50.0;
  Mesh target;
  {
    // The block minus the pocket, as the four walls around it and a floor, closed.
    Mesh walls = make_box(Vec3(-20, -20, bottom - 5), Vec3(20, -3, top));
    const auto add = [&](const Mesh& b) {
      const int base = walls.num_vertices();
      for (const Vec3& v : b.vertices) walls.vertices.push_back(v);
      for (const Face& f : b.faces) walls.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    };
    add(make_box(Vec3(-20, 3, bottom - 5), Vec3(20, 20, top)));
    add(make_box(Vec3(-20, -3, bottom - 5), Vec3(-3, 3, top)));
    add(make_box(Vec3(3, -3, bottom - 5), Vec3(20, 3, top)));
    add(make_box(Vec3(-3, -3, bottom - 5), Vec3(3, 3, bottom)));
    target = walls;
  }
  const Mesh stock = make_box(Vec3(-20, -20, bottom - 5), Vec3(20, 20, top));
  const ToolSet tools = default_tools("wood");
  ToolpathOptions options;
  const StepToolpaths paths = plan_step_toolpaths(top_step(target), stock, tools, default_machine(), {}, 0.0, options);
  // The holder's face stays above the block's top: no tip in the pocket below top - stick-out.
  for (const Toolpath& p : paths.paths)
    for (const Move& m : p.moves) EXPECT_GE(m.tip.z(), top - (p.tool == 1 ? tools.roughing : tools.finishing).stick_out - 1e-6);
  EXPECT_GT(paths.unreached.area, 20.0);  // the pocket's floor (36 mm2 less the rounded corners)
  // At least the depth the holder forbids; more in the pocket's corners, where the roughing's
  // 3 mm cutter leaves fillets the finisher's neck must not plunge into.
  EXPECT_GE(paths.unreached.max_depth, (top - tools.finishing.stick_out) - bottom - 0.2);
  EXPECT_GT(paths.unreached.stick_out_needed, top - bottom - 0.5);
  EXPECT_FALSE(paths.warnings.empty());
}

// A frustum standing on the plate top: bottom radius `r0`, top radius `r1`, `height` tall.
Mesh plate_with_frustum(double r0, double r1, double height, int segments = 96) {
  Mesh m = make_box(Vec3(-20, -20, -10), Vec3(20, 20, 0.0));
  const int base = m.num_vertices();
  for (int s = 0; s < segments; ++s) {
    const double a = 2.0 * M_PI * s / segments;
    m.vertices.emplace_back(r0 * std::cos(a), r0 * std::sin(a), -1.0);
    m.vertices.emplace_back(r0 * std::cos(a), r0 * std::sin(a), 0.0);
    m.vertices.emplace_back(r1 * std::cos(a), r1 * std::sin(a), height);
  }
  const int bottom = m.num_vertices(), top = bottom + 1;
  m.vertices.emplace_back(0.0, 0.0, -1.0);
  m.vertices.emplace_back(0.0, 0.0, height);
  for (int s = 0; s < segments; ++s) {
    const int a = base + 3 * s, b = base + 3 * ((s + 1) % segments);
    m.faces.push_back({a, b, b + 1});
    m.faces.push_back({a, b + 1, a + 1});
    m.faces.push_back({a + 1, b + 1, b + 2});
    m.faces.push_back({a + 1, b + 2, a + 2});
    m.faces.push_back({a + 2, b + 2, top});
    m.faces.push_back({b, a, bottom});
  }
  return m;
}

TEST(Toolpath, RestRastersFinishTheWallsTheRoughingTerraced) {
  // A boss with 80 deg walls, 15 mm tall: the roughing's 1 mm levels leave terraces on them that
  // the finisher's neck must not meet, so the first raster stays above the wall near its foot;
  // the flutes of that raster cut the terraces, and the rest rasters go down to the surface.
  const double height = 15.0, r1 = 4.0, r0 = r1 + height / std::tan(80.0 * M_PI / 180.0);
  const Mesh stock = make_box(Vec3(-20, -20, -10), Vec3(20, 20, height + 2.0));
  const FabricationStep step = top_step(plate_with_frustum(r0, r1, height));
  const ToolSet tools = default_tools("wood");
  ToolpathOptions one_raster;
  one_raster.finishing_rest_rasters = 0;
  const StepToolpaths first = plan_step_toolpaths(step, stock, tools, default_machine(), {}, 0.0, one_raster);
  const StepToolpaths rest = plan_step_toolpaths(step, stock, tools, default_machine(), {}, 0.0, ToolpathOptions{});
  ASSERT_EQ(first.paths.size(), 2u);
  ASSERT_EQ(rest.paths.size(), 2u);
  // The shape has the problem: a ring of the wall's foot is left by one raster.
  EXPECT_GT(first.unreached.area, 5.0);
  EXPECT_LT(rest.unreached.area, 0.2 * first.unreached.area);
  // The rest rasters come after the first one, which they leave as it was.
  const std::vector<Move>& a = first.paths[1].moves;
  const std::vector<Move>& b = rest.paths[1].moves;
  ASSERT_GT(b.size(), a.size());
  for (std::size_t k = 0; k + 1 < a.size(); ++k) {
    ASSERT_EQ(a[k].kind, b[k].kind) << k;
    ASSERT_EQ(a[k].tip, b[k].tip) << k;
  }
  // No finishing position is inside the boss: the ball's centre stays a radius from the wall.
  const double rb = tools.finishing.radius(), slope = (r0 - r1) / height;
  for (const Move& m : b) {
    const Vec3 c = m.tip + Vec3(0, 0, rb);
    if (c.z() < 0.0 || c.z() > height) continue;
    const double wall = r0 - slope * c.z();  // the wall's radius at the centre's height
    const double inward = (wall - std::hypot(c.x(), c.y())) / std::sqrt(1.0 + slope * slope);
    EXPECT_LE(inward, -rb + 0.02) << m.tip.transpose();
  }
}

TEST(Toolpath, SideStepsNeverEnterAHeldZone) {
  // A side step on a 30 mm cylinder stock along X, held over |x| > 20 with a chuck beyond -25.
  StockOptions stock_options;
  stock_options.diameter = 30.0;
  stock_options.length = 50.0;
  const Mesh stock = stock_cylinder(stock_options, 64);
  FabricationStep step;
  step.kind = StepKind::side;
  step.name = "00_side_A0";
  step.target = make_box(Vec3(-25, -15, -15), Vec3(25, 15, 2.0));  // mill the top of the cylinder down to z = 2
  Machine machine = default_machine();
  const std::vector<HeldZone> zones = held_zones(machine, stock_options.length, stock_options.diameter, 5.0);
  const ToolSet tools = default_tools("wood");
  const StepToolpaths paths = plan_step_toolpaths(step, stock, tools, machine, zones, 15.0, ToolpathOptions{});
  ASSERT_FALSE(paths.paths.empty());
  for (const Toolpath& p : paths.paths) {
    const ToolAssembly& tool = p.tool == 1 ? tools.roughing : tools.finishing;
    for (const Move& m : p.moves)
      for (const ProfileSection& s : tool_profile(tool))
        for (const HeldZone& z : zones) {
          const double r = s.max_radius();
          if (m.tip.x() + r <= z.x_min || m.tip.x() - r >= z.x_max) continue;
          const double dy = std::max(0.0, std::abs(m.tip.y()) - r);
          if (dy >= z.radius) continue;
          EXPECT_GE(m.tip.z() + s.z0, std::sqrt(z.radius * z.radius - dy * dy) - 1e-6)
              << s.part << " of T" << p.tool << " in " << z.name << " at " << m.tip.transpose();
        }
  }
  // The cutting reaches the free middle: the roughing goes down to the target plus the allowance.
  EXPECT_NEAR(lowest_feed_over(paths.paths[0], -5, 5, -5, 5), 2.0 + 0.3, 1e-6);
}

}  // namespace
}  // namespace rotomill
