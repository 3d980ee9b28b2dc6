// SPDX-License-Identifier: GPL-3.0-or-later
// Tests of the milling simulation with known answers: drop-cutter contacts, a box milled from four
// sides and two ends, a slot narrower than the ball, a target outside the stock, a holder that
// hits the part, the closed simulated surface, determinism, and `rotomill verify` on a plan dir.
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/simulation.h"
#include "support/cli.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

using namespace rotomill;
using rotomill::test::make_box;
using rotomill::test::make_sphere;
namespace fs = std::filesystem;

namespace {

Mat4 rotation_x(double deg) {
  const double a = deg * std::numbers::pi / 180.0;
  Mat4 m = Mat4::Identity();
  m(1, 1) = std::cos(a);
  m(1, 2) = -std::sin(a);
  m(2, 1) = std::sin(a);
  m(2, 2) = std::cos(a);
  return m;
}

// Top: +X maps to +Z; bottom: -X maps to +Z (proper rotations).
Mat4 top_frame() {
  Mat4 m = Mat4::Zero();
  m(0, 1) = 1;
  m(1, 2) = 1;
  m(2, 0) = 1;
  m(3, 3) = 1;
  return m;
}
Mat4 bottom_frame() {
  Mat4 m = Mat4::Zero();
  m(0, 1) = 1;
  m(1, 2) = -1;
  m(2, 0) = -1;
  m(3, 3) = 1;
  return m;
}

SimulationStep make_step(int index, const std::string& kind, const Mat4& frame, const Mesh& target_machine) {
  SimulationStep s;
  s.index = index;
  s.kind = kind;
  s.machine_to_step = frame;
  s.target = transformed(target_machine, frame);
  return s;
}

Tool flat_tool(double diameter, double flute, bool holder) {
  Tool t;
  t.shape = CutterShape::flat;
  t.diameter = diameter;
  t.flute_length = flute;
  if (!holder) t.holder_diameter = t.holder_length = 0.0;
  return t;
}

const SimulationStock kStock{20.0, 30.0, 1.0};

// The held end zones of kStock as discs (slightly circumscribed), kept by every side step.
Mesh end_discs() {
  const double r = 10.05;
  return concatenated(rotomill::test::make_cylinder(Vec3(14.5, 0, 0), Vec3::UnitX(), r, 1.0, 64, 1),
                     rotomill::test::make_cylinder(Vec3(-14.5, 0, 0), Vec3::UnitX(), r, 1.0, 64, 1));
}

// Box [-10,10]x[-5,5]x[-5,5] milled from four sides (0, 90, 180, 270 deg) and both ends.
std::vector<SimulationStep> box_plan() {
  const Mesh box = make_box(Vec3(-10, -5, -5), Vec3(10, 5, 5));
  const Mesh side_target = concatenated(box, end_discs());
  std::vector<SimulationStep> steps;
  for (int k = 0; k < 4; ++k) steps.push_back(make_step(k, "side", rotation_x(90.0 * k), side_target));
  steps.push_back(make_step(4, "top", top_frame(), box));
  steps.push_back(make_step(5, "bottom", bottom_frame(), box));
  return steps;
}

}  // namespace

TEST(Simulation, ParsesToolAndHolder) {
  const Tool ball = parse_tool("ball:1");
  EXPECT_EQ(ball.shape, CutterShape::ball);
  EXPECT_DOUBLE_EQ(ball.diameter, 1.0);
  const Tool flat = parse_tool("flat:3:12");
  EXPECT_EQ(flat.shape, CutterShape::flat);
  EXPECT_DOUBLE_EQ(flat.diameter, 3.0);
  EXPECT_DOUBLE_EQ(flat.flute_length, 12.0);
  const Tool h = parse_holder("25x50", flat);
  EXPECT_DOUBLE_EQ(h.holder_diameter, 25.0);
  EXPECT_DOUBLE_EQ(h.holder_length, 50.0);
  EXPECT_DOUBLE_EQ(parse_holder("none").holder_diameter, 0.0);
  EXPECT_THROW((void)parse_tool("drill:1"), UsageError);
  EXPECT_THROW((void)parse_tool("ball:-1"), UsageError);
  EXPECT_THROW((void)parse_tool("ball"), UsageError);
  EXPECT_THROW((void)parse_holder("20"), UsageError);
}

TEST(Simulation, DropCutterContactsOnASquare) {
  // A horizontal square at z = 1 over [0,2]^2: inside, the tip rests on it; beyond an edge by d
  // the ball touches the edge (tip = 1 + sqrt(r^2 - d^2) - r), the flat end stays at 1 up to r.
  const Mesh square = make_box(Vec3(0, 0, 0), Vec3(2, 2, 1));
  Tool ball;
  ball.diameter = 1.0;
  HeightMap tip = make_height_map(-1, 3, -1, 3, 0.1);
  drop_cutter(square, ball, tip);
  const auto node = [&](double x, double y) { return tip.at(static_cast<int>(std::lround((x - tip.x0) / 0.1)),
                                                            static_cast<int>(std::lround((y - tip.y0) / 0.1))); };
  EXPECT_NEAR(node(1.0, 1.0), 1.0, 1e-9);
  EXPECT_NEAR(node(2.3, 1.0), 1.0 + std::sqrt(0.25 - 0.09) - 0.5, 1e-9);
  // Corner: the vertex contact.
  EXPECT_NEAR(node(2.3, 2.3), 1.0 + std::sqrt(0.25 - 0.18) - 0.5, 1e-9);
  EXPECT_EQ(node(2.6, 1.0), HeightMap::empty);
  const Tool flat = flat_tool(1.0, 10, false);
  drop_cutter(square, flat, tip);
  EXPECT_NEAR(node(2.4, 1.0), 1.0, 1e-9);
  EXPECT_EQ(node(2.6, 1.0), HeightMap::empty);
  // A tilted facet: plane z = 0.5 x over a large triangle pair; ball contact = plane + r (sqrt(1+m^2) - 1).
  Mesh ramp;
  ramp.vertices = {Vec3(-5, -5, -2.5), Vec3(5, -5, 2.5), Vec3(5, 5, 2.5), Vec3(-5, 5, -2.5)};
  ramp.faces = {{0, 1, 2}, {0, 2, 3}};
  drop_cutter(ramp, ball, tip);
  EXPECT_NEAR(node(1.0, 1.0), 0.5 + 0.5 * (std::sqrt(1.25) - 1.0), 1e-9);
}

TEST(Simulation, DropCutterComputesOnlyTheFlaggedNodes) {
  // A sphere: every node the ball can reach has a contact; flagging every third node must give
  // those nodes exactly the values of the full run and leave the others as they were.
  const Mesh sphere = make_sphere(Vec3(0, 0, 0), 2.0, 24, 12);
  Tool ball;
  ball.diameter = 1.0;
  HeightMap full = make_height_map(-3, 3, -3, 3, 0.1);
  drop_cutter(sphere, ball, full);
  HeightMap some = make_height_map(-3, 3, -3, 3, 0.1);
  const double untouched = -123.0;
  std::fill(some.z.begin(), some.z.end(), untouched);
  std::vector<char> nodes(some.z.size(), 0);
  for (std::size_t p = 0; p < nodes.size(); p += 3) nodes[p] = 1;
  drop_cutter(sphere, ball, some, &nodes);
  int reached = 0;
  for (std::size_t p = 0; p < nodes.size(); ++p) {
    if (nodes[p]) {
      EXPECT_EQ(some.z[p], full.z[p]) << p;
      reached += full.z[p] > HeightMap::empty;
    } else {
      EXPECT_EQ(some.z[p], untouched) << p;
    }
  }
  EXPECT_GT(reached, 300);
}

TEST(Simulation, BoxFromFourSidesAndTwoEndsWithAFlatTool) {
  const double res = 0.1;
  const SimulationResult sim = simulate_plan(kStock, box_plan(), flat_tool(3.0, 30.0, true), {.resolution = res});
  // Exactly the voxel centres of the box remain (the faces lie on voxel centres and are kept).
  EXPECT_EQ(sim.part.count(), 201LL * 101 * 101);
  ASSERT_EQ(sim.steps.size(), 6u);
  double removed = 0.0;
  for (const StepReport& s : sim.steps) {
    // Steps 2 and 3 find nothing left: the +Z and +Y steps already cut through beside the box.
    if (s.index == 2 || s.index == 3) EXPECT_EQ(s.removed_mm3, 0.0) << s.index;
    else EXPECT_GT(s.removed_mm3, 0.0) << s.index;
    EXPECT_EQ(s.holder_collisions, 0) << s.index;
    EXPECT_EQ(s.end_zone_removed_mm3, 0.0) << s.index;
    EXPECT_LE(s.target_outside_stock_mm, res) << s.index;
    removed += s.removed_mm3;
  }
  EXPECT_NEAR(removed + sim.part.volume(), sim.stock_mm3, 1e-6);
  const Mesh model = rotomill::test::make_subdivided_box(Vec3(-10, -5, -5), Vec3(10, 5, 5), 8);
  const DeviationReport dev = measure_deviation(sim, model, kStock, {.tolerance = 0.1});
  EXPECT_LE(dev.material_left.max_mm, res);
  EXPECT_LE(dev.gouge.max_mm, 1e-6);
  EXPECT_EQ(dev.unresolved_vertices, 0);
  EXPECT_NEAR(dev.within_tolerance_mm2, dev.area_mm2, 1e-6);
  EXPECT_NEAR(dev.gouged_mm3, 0.0, 1e-9);
  EXPECT_EQ(sim.collision_count(), 0);
}

TEST(Simulation, AVertexWhoseNormalPointsAwayIsMeasuredToTheNearestMaterial) {
  // The box as voxels, and a model with a little inverted tetrahedron floating above its top
  // (z = 5): its apex at z = 5.6 has a normal pointing down into the tetrahedron, so the march
  // away from the normal goes up into the air and finds no surface. The nearest material is the
  // box's top, 0.6 mm below: a gouge of 0.6 mm less half a voxel, and no vertex left unresolved.
  const double res = 0.1;
  const SimulationResult sim = simulate_plan(kStock, box_plan(), flat_tool(3.0, 30.0, true), {.resolution = res});
  Mesh spike;
  spike.vertices = {Vec3(-0.5, -0.5, 5.3), Vec3(0.5, -0.5, 5.3), Vec3(0.0, 0.5, 5.3), Vec3(0.0, 0.0, 5.6)};
  const Vec3 centre = 0.25 * (spike.vertices[0] + spike.vertices[1] + spike.vertices[2] + spike.vertices[3]);
  for (Face f : {Face{0, 1, 2}, Face{0, 1, 3}, Face{1, 2, 3}, Face{2, 0, 3}}) {
    const Vec3& a = spike.vertices[f[0]];
    const Vec3 n = (spike.vertices[f[1]] - a).cross(spike.vertices[f[2]] - a);
    if (n.dot(centre - a) < 0.0) std::swap(f[1], f[2]);  // every face turned inward
    spike.faces.push_back(f);
  }
  const Mesh model = concatenated(rotomill::test::make_subdivided_box(Vec3(-10, -5, -5), Vec3(10, 5, 5), 8), spike);
  const DeviationReport dev = measure_deviation(sim, model, kStock, {.tolerance = 0.1});
  EXPECT_EQ(dev.unresolved_vertices, 0);
  const double apex = dev.vertex_deviation[model.num_vertices() - 1];
  EXPECT_NEAR(apex, -(0.6 - 0.5 * res), 1e-9);
  EXPECT_NEAR(dev.gouge.max_mm, 0.6 - 0.5 * res, 1e-9);
}

TEST(Simulation, SlotNarrowerThanTheBallLeavesARidge) {
  // Slot of width w = 0.8 and depth 3 in a top face at z = 4, ball of radius 0.5: the ball rests on
  // both slot edges, its tip delta = r - sqrt(r^2 - w^2/4) = 0.2 below the top: material remains
  // in the slot up to z = 3.8 in the middle.
  const double res = 0.05;
  const Mesh target = concatenated(concatenated(make_box(Vec3(-12, -6, -6), Vec3(12, -0.4, 4)),
                                              make_box(Vec3(-12, 0.4, -6), Vec3(12, 6, 4))),
                                  concatenated(make_box(Vec3(-12, -6, -6), Vec3(12, 6, 1)), end_discs()));
  Tool ball;
  ball.holder_diameter = 0.0;
  const SimulationResult sim = simulate_plan(kStock, {make_step(0, "side", Mat4::Identity(), target)}, ball, {.resolution = res});
  const VoxelGrid& g = sim.part;
  const auto top_at = [&](double x, double y) {
    const int i = static_cast<int>(std::lround(x / res)) - g.first[0], j = static_cast<int>(std::lround(y / res)) - g.first[1];
    double top = -1e9;
    for (int k = 0; k < g.size[2]; ++k)
      if (g.solid(i, j, k)) top = g.center(i, j, k).z();
    return top;
  };
  const double predicted = 4.0 - (0.5 - std::sqrt(0.25 - 0.16));
  EXPECT_NEAR(top_at(0.0, 0.0), predicted, res);
  EXPECT_NEAR(top_at(3.0, 0.0), predicted, res);
  EXPECT_NEAR(top_at(0.0, 3.0), 4.0, 1e-9);  // flat top outside the slot
  EXPECT_EQ(sim.steps[0].end_zone_removed_mm3, 0.0);
}

TEST(Simulation, TargetOutsideTheStockIsReported) {
  const Mesh target = make_box(Vec3(-5, -5, -5), Vec3(5, 5, 12));  // sticks 3 mm out of a 10 mm radius
  Tool ball;
  const SimulationResult sim =
      simulate_plan(kStock, {make_step(0, "side", Mat4::Identity(), concatenated(target, end_discs()))}, ball, {.resolution = 0.2});
  EXPECT_NEAR(sim.steps[0].target_outside_stock_mm, std::sqrt(25.0 + 144.0) - 10.0, 1e-9);
}

TEST(Simulation, HolderThatHitsThePartIsACollision) {
  // The tool must reach the stock's underside beside a 10 mm block; with 3 mm flutes the 20 mm
  // holder comes down onto the block's top. With 30 mm flutes it does not.
  const Mesh target = concatenated(make_box(Vec3(-5, -5, -8), Vec3(5, 5, 5)), end_discs());
  const std::vector<SimulationStep> steps = {make_step(0, "side", Mat4::Identity(), target)};
  const SimulationResult short_flutes = simulate_plan(kStock, steps, flat_tool(3.0, 3.0, true), {.resolution = 0.2});
  EXPECT_GT(short_flutes.steps[0].holder_collisions, 0);
  EXPECT_GT(short_flutes.steps[0].holder_max_depth_mm, 5.0);
  EXPECT_EQ(short_flutes.collision_count(), 1);
  // Where, for the report: the holder's face at those positions, below the target's top within
  // the holder's radius (the block's, or the held discs'), at most the cap; some over the block
  // far from the discs.
  const std::vector<Vec3>& where = short_flutes.steps[0].holder_collision_points;
  ASSERT_FALSE(where.empty());
  EXPECT_LE(where.size(), kMaxCollisionPoints);
  EXPECT_LE(static_cast<long>(where.size()), short_flutes.steps[0].holder_collisions);
  const auto top_near = [](const Vec3& p) {
    const double reach = 10.0 + 2.0;  // the holder's radius, and the coarse cell its envelope is taken on
    double top = -1e9;
    if (std::hypot(std::max(0.0, std::abs(p.x()) - 5.0), std::max(0.0, std::abs(p.y()) - 5.0)) <= reach) top = 5.0;
    const double dx = std::max(0.0, std::abs(std::abs(p.x()) - 14.5) - 0.5);  // to a disc, along X
    if (dx <= reach) {
      const double dy = std::max(0.0, std::abs(p.y()) - std::sqrt(reach * reach - dx * dx));
      if (dy < 10.05) top = std::max(top, std::sqrt(10.05 * 10.05 - dy * dy));
    }
    return top;
  };
  int over_block = 0;
  for (const Vec3& p : where) {
    EXPECT_LT(p.z(), top_near(p) + 1e-9) << p.transpose();
    over_block += std::abs(p.x()) < 1.5 && p.z() < 5.0;
  }
  EXPECT_GT(over_block, 0);
  const SimulationResult long_flutes = simulate_plan(kStock, steps, flat_tool(3.0, 30.0, true), {.resolution = 0.2});
  EXPECT_EQ(long_flutes.steps[0].holder_collisions, 0);
  EXPECT_TRUE(long_flutes.steps[0].holder_collision_points.empty());
  // Cutting the held end zones is a collision too.
  const std::vector<SimulationStep> no_ends = {make_step(0, "side", Mat4::Identity(), make_box(Vec3(-5, -5, -8), Vec3(5, 5, 5)))};
  const SimulationResult zones = simulate_plan(kStock, no_ends, flat_tool(3.0, 30.0, false), {.resolution = 0.2});
  EXPECT_GT(zones.steps[0].end_zone_removed_mm3, 0.0);
  EXPECT_NEAR(zones.steps[0].end_zone_max_depth_mm, 1.0, 1e-9);
}

TEST(Simulation, SurfaceIsClosedAndEnclosesTheVoxels) {
  const Mesh target = concatenated(make_box(Vec3(-12, -6, -6), Vec3(12, -0.4, 4)), make_box(Vec3(-12, 0.2, -6), Vec3(12, 6, 4)));
  Tool ball;
  ball.holder_diameter = 0.0;
  const SimulationResult sim = simulate_plan(kStock, {make_step(0, "side", rotation_x(30.0), target)}, ball, {.resolution = 0.2});
  for (const int iterations : {0, 4}) {
    const Mesh surface = extract_surface(sim.part, iterations);
    std::map<std::pair<int, int>, int> directed;
    for (const Face& f : surface.faces)
      for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
    int unmatched = 0, repeated = 0;
    for (const auto& [edge, n] : directed) {
      if (n != 1) ++repeated;
      const auto it = directed.find({edge.second, edge.first});
      if (it == directed.end() || it->second != n) ++unmatched;
    }
    EXPECT_EQ(unmatched, 0);
    EXPECT_EQ(repeated, 0);
    double volume = 0.0;
    for (const Face& f : surface.faces)
      volume += surface.vertices[f[0]].dot(surface.vertices[f[1]].cross(surface.vertices[f[2]])) / 6.0;
    if (iterations == 0) EXPECT_NEAR(volume, sim.part.volume(), 1e-6 * sim.part.volume());
    else EXPECT_NEAR(volume, sim.part.volume(), 0.01 * sim.part.volume());
  }
}

TEST(Simulation, ResultDoesNotDependOnThreads) {
  std::vector<SimulationStep> steps = box_plan();
  steps[1].machine_to_step = rotation_x(37.0);
  steps[1].target = transformed(concatenated(make_box(Vec3(-10, -5, -5), Vec3(10, 5, 5)), end_discs()), steps[1].machine_to_step);
  Tool ball;
  const SimulationResult many = simulate_plan(kStock, steps, ball, {.resolution = 0.2});
  SimulationResult one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = simulate_plan(kStock, steps, ball, {.resolution = 0.2});
  }
  EXPECT_EQ(many.part.words, one.part.words);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    EXPECT_EQ(many.steps[k].removed_mm3, one.steps[k].removed_mm3);
    EXPECT_EQ(many.steps[k].holder_collisions, one.steps[k].holder_collisions);
  }
}

namespace {

// Writes a plan directory for the box: plan.json, target STLs in the step frames, the model OBJ.
fs::path write_box_plan_dir(const std::string& name) {
  const fs::path dir = rotomill::test::fresh_temp_dir(name);
  write_obj(dir / "box.obj", rotomill::test::make_subdivided_box(Vec3(-10, -5, -5), Vec3(10, 5, 5), 8));
  nlohmann::json plan;
  const auto rows = [](const Mat4& m) {
    nlohmann::json r = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) r.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
    return r;
  };
  plan["transform"] = rows(Mat4::Identity());
  plan["input"] = {{"path", (dir / "box.obj").string()}};
  plan["stock"] = {{"shape", "cylinder"}, {"axis", "X"}, {"diameter", 20.0}, {"length", 30.0}, {"margin", 1.0}, {"center", {0, 0, 0}}};
  plan["steps"] = nlohmann::json::array();
  for (const SimulationStep& s : box_plan()) {
    const std::string target = "step_" + std::to_string(s.index) + "_target.stl";
    write_stl(dir / target, s.target);
    plan["steps"].push_back({{"index", s.index}, {"kind", s.kind}, {"label", s.index}, {"transform", rows(s.machine_to_step)},
                             {"stock", "unused.stl"}, {"target", target}});
  }
  plan["steps"].push_back({{"index", 6}, {"kind", "mold"}, {"label", -1}, {"target", "mold.stl"}});
  std::ofstream(dir / "plan.json") << plan.dump(1);
  return dir;
}

int run_cli(const std::string& args, std::string& err) {
  const rotomill::test::CommandRun run = rotomill::test::run_cli(args, rotomill::test::fresh_temp_dir("verify-cli"));
  err = run.err;
  return run.exit_code;
}

}  // namespace

TEST(Verify, WritesReportDeviationAndSimulatedPart) {
  const fs::path dir = write_box_plan_dir("verify-box");
  VerifyOptions options;
  options.tool = flat_tool(3.0, 30.0, true);
  options.simulation.resolution = 0.2;
  options.deviation.tolerance = 0.2;
  Progress quiet(true);
  const VerifySummary summary = verify_plan(dir, options, quiet);
  EXPECT_TRUE(summary.problems.empty());
  std::ifstream in(dir / "verify.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["steps"].size(), 6u);
  EXPECT_EQ(j["skipped_mold_steps"], 1);
  EXPECT_EQ(j["collisions"]["count"], 0);
  EXPECT_LE(j["deviation"]["material_left"]["max_mm"].get<double>(), 0.2);
  EXPECT_LE(j["deviation"]["gouge"]["max_mm"].get<double>(), 1e-6);
  EXPECT_GT(j["deviation"]["within_tolerance"]["area_fraction"].get<double>(), 0.99);
  const Mesh simulated = read_mesh(dir / "simulated.stl");
  EXPECT_GT(simulated.num_faces(), 0);
  const Mesh deviation = read_mesh(dir / "verify_deviation.ply");
  EXPECT_EQ(deviation.num_vertices(), read_mesh(dir / "box.obj").num_vertices());

  // The command: exit 0 on the plan, a one-line error naming the file (exit 3) when a target is missing.
  std::string err;
  EXPECT_EQ(run_cli("verify " + dir.string() + " --tool flat:3:30 --resolution 0.2 -q", err), 0) << err;
  fs::remove(dir / "step_2_target.stl");
  EXPECT_EQ(run_cli("verify " + dir.string() + " --tool flat:3:30 --resolution 0.2 -q", err), 3);
  EXPECT_NE(err.find("step_2_target.stl"), std::string::npos) << err;
  EXPECT_THROW((void)verify_plan(dir, options, quiet), InputError);
  const fs::path empty = rotomill::test::fresh_temp_dir("verify-empty");
  EXPECT_EQ(run_cli("verify " + empty.string() + " -q", err), 3);
  EXPECT_NE(err.find("plan.json"), std::string::npos) << err;
  EXPECT_EQ(run_cli("verify " + empty.string() + " --tool drill:2", err), 2);
}

TEST(Verify, TargetOutsideTheStockIsAProblem) {
  const fs::path dir = write_box_plan_dir("verify-outside");
  // Shift step 0's target by 4 mm upwards in its frame: it no longer fits the stock.
  Mesh target = read_mesh(dir / "step_0_target.stl");
  for (Vec3& v : target.vertices) v.z() += 4.0;
  write_stl(dir / "step_0_target.stl", target);
  VerifyOptions options;
  options.tool = flat_tool(3.0, 30.0, false);
  options.simulation.resolution = 0.25;
  Progress quiet(true);
  const VerifySummary summary = verify_plan(dir, options, quiet);
  bool reported = false;
  for (const std::string& p : summary.problems) reported |= p.find("outside the stock") != std::string::npos;
  EXPECT_TRUE(reported);
}
