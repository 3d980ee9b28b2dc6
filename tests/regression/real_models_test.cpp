// SPDX-License-Identifier: GPL-3.0-or-later
// Long real-model regression (ctest label "regression"): the whole pipeline with default options
// on every shared model, checked by invariants rather than golden numbers.
#include "rotomill/fabrication.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "rotomill/visibility.h"
#include "rotomill/post.h"
#include "rotomill/simulation.h"
#include "support/hard_cases.h"
#include "support/models.h"
#include "support/rs274.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

using namespace rotomill;

namespace {

// The whole plan of `path` with default options, its invariants, files and programs checked;
// the programs leave more than `min_within` of the surface within 0.1 mm, and when they leave
// less than 80% the plan says where its assemblies cannot reach.
void check_plan(const std::filesystem::path& path, const std::string& name, double min_within = 0.8) {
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
  // Segmentation: every face of the refined mesh has a label and a chart; the refined mesh is a
  // closed solid of the same volume; charts are consistent; no side chart below the threshold
  // unless reported as kept.
  const Mesh& segmented = plan.charted.mesh;
  const MeshReport seg_report = inspect_mesh(segmented);
  EXPECT_TRUE(seg_report.closed() && seg_report.manifold() && seg_report.oriented());
  EXPECT_NEAR(seg_report.signed_volume, report.signed_volume, 1e-6 * report.signed_volume);
  const int side_count = options.segmentation.side_directions;
  ASSERT_EQ(static_cast<int>(plan.face_label.size()), segmented.num_faces());
  std::set<int> end_labels;
  for (int f = 0; f < segmented.num_faces(); ++f) {
    ASSERT_GE(plan.face_label[f], 0);
    ASSERT_LE(plan.face_label[f], side_count + 1);
    EXPECT_EQ(plan.charts[plan.charted.face_chart[f]].label, plan.face_label[f]);
    // End regions are unchanged: a face is top/bottom exactly when its parent face was.
    const int parent = plan.charted.parent_face[f];
    const bool was_top = plan.face_region[parent] == static_cast<int>(RegionKind::top);
    const bool was_bottom = plan.face_region[parent] == static_cast<int>(RegionKind::bottom);
    ASSERT_EQ(plan.face_label[f] == top_label(side_count), was_top);
    ASSERT_EQ(plan.face_label[f] == bottom_label(side_count), was_bottom);
  }
  const double total_area = surface_area(segmented);
  std::set<int> kept(plan.cleanup.kept_small_charts.begin(), plan.cleanup.kept_small_charts.end());
  // Small side charts are the clean-up's kept ones (no side neighbour) and the rescue's, and no
  // chart with a side neighbour is smaller than a rescue chart may be (issue 18).
  int small = 0;
  for (const Chart& c : plan.charts) {
    if (c.kind != ChartKind::side || c.area >= options.charts.min_chart_area * total_area) continue;
    ++small;
    const bool side_neighbour = std::any_of(c.neighbors.begin(), c.neighbors.end(),
                                            [&](int n) { return plan.charts[n].kind == ChartKind::side; });
    if (side_neighbour) {
      EXPECT_GE(c.area, 0.999 * options.charts.min_rescue_area * total_area) << "chart " << c.id;
    }
  }
  EXPECT_LE(small, static_cast<int>(kept.size() + plan.rescue.charts.size() + plan.final_rescue.charts.size()));
  double hidden = 0.0, in_floor = 0.0;
  for (double a : plan.chart_hidden_area) hidden += a;
  for (double a : plan.hidden_floor.chart_hidden_in_floor) in_floor += a;
  // The surface the tools reach first (issue 18): what is hidden from its chart's direction lies
  // in the floor (seen from no direction the chart may take), up to 0.05% of the surface (david,
  // the largest: 0.040%).
  EXPECT_LE(hidden - in_floor, 5e-4 * surface_area(plan.restored));
  ::testing::Test::RecordProperty("charts", static_cast<int>(plan.charts.size()));
  ::testing::Test::RecordProperty("hidden_percent", std::to_string(100.0 * hidden / total_area));
  // Fabrication (paper 3.5): every step's solids are valid, each step only removes stock, one
  // step's target is the next step's stock, the part is never cut, little stock is left on it.
  ASSERT_TRUE(plan.fabricated);
  const FabricationPlan& fab = plan.fabrication;
  ASSERT_GE(fab.steps.size(), 3u);
  const double part_volume = signed_volume(plan.restored);
  std::string problem;
  double previous_target_volume = -1.0;
  for (const FabricationStep& step : fab.steps) {
    // Closed, manifold, outward and free of self-intersections.
    EXPECT_TRUE(is_valid_solid(step.target, &problem)) << step.name << " target: " << problem;
    EXPECT_GT(signed_volume(step.target), 0.0) << step.name;
    if (step.kind == StepKind::mold) continue;
    EXPECT_TRUE(is_valid_solid(step.stock, &problem)) << step.name << " stock: " << problem;
    const double stock_volume = signed_volume(step.stock), target_volume = signed_volume(step.target);
    EXPECT_LE(target_volume, stock_volume + 1e-6) << step.name;
    EXPECT_GE(target_volume, part_volume - 1e-6 * part_volume) << step.name << " cuts into the part";
    if (previous_target_volume >= 0.0) {
      EXPECT_NEAR(stock_volume, previous_target_volume, 1e-6 * stock_volume) << step.name;
    }
    previous_target_volume = target_volume;
  }
  EXPECT_LE(fab.waste_volume, 0.05 * fab.model_volume) << "stock left on the part";
  EXPECT_GE(fab.waste_volume, -1e-6 * fab.model_volume);
  // Surface milled first from another chart's direction (paper 3.5.3), issue 18's bar: 0.5%.
  EXPECT_LE(fab.wrong_direction_area, 5e-3 * fab.surface_area);
  ::testing::Test::RecordProperty("wrong_direction_percent", std::to_string(100.0 * fab.wrong_direction_area / fab.surface_area));
  ::testing::Test::RecordProperty("waste_percent", std::to_string(100.0 * fab.waste_volume / fab.model_volume));
  // Outputs are written and readable.
  const auto dir = rotomill::test::fresh_temp_dir("regression-" + name);
  write_plan(plan, options, dir);
  EXPECT_EQ(read_ply_face_int_property(dir / "segmentation.ply", "label"), plan.face_label);
  // The files themselves, in their floats: valid solids too (round_to_float_solid).
  EXPECT_EQ(fab.float_rounding.defective_faces, 0);
  for (const FabricationStep& step : fab.steps) {
    const auto target = dir / "steps" / (step.kind == StepKind::mold ? step.name + ".stl" : step.name + "_target.stl");
    const Mesh written = read_mesh(target);
    EXPECT_EQ(written.num_faces(), step.target.num_faces()) << target;
    EXPECT_TRUE(is_valid_solid(written, &problem)) << target << ": " << problem;
    // one solid: a single shell (no loose piece, no void)
    EXPECT_EQ(connected_components(written).count, 1) << target;
    if (step.kind == StepKind::mold) continue;
    const auto stock = dir / "steps" / (step.name + "_stock.stl");
    const Mesh written_stock = read_mesh(stock);
    EXPECT_TRUE(is_valid_solid(written_stock, &problem)) << stock << ": " << problem;
    EXPECT_EQ(connected_components(written_stock).count, 1) << stock;
    EXPECT_GE(step.chips_volume, 0.0);
    EXPECT_LE(step.chips_volume, step.volume_removed + 1e-6) << step.name;
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "setup.md"));
  // Every program: one per set-up, read by LinuxCNC's own interpreter with no error, and moving
  // the way RotoMill's reader (the one the G-code simulation runs on) reads it.
  ASSERT_FALSE(plan.programs.empty());
  if (rotomill::test::find_rs274().empty()) {
    ADD_FAILURE() << "rs274 (Debian package linuxcnc-uspace) not on PATH: scripts/setup.sh installs it";
  } else {
    for (const SetupProgram& program : plan.programs) {
      const auto file = dir / "gcode" / (program.file_stem + ".ngc");
      SCOPED_TRACE(file.string());
      const rotomill::test::Rs274Run run = rotomill::test::run_rs274(file, {options.tools.roughing.number, options.tools.finishing.number});
      EXPECT_EQ(run.exit_code, 0) << run.errors;
      EXPECT_EQ(run.errors, "");
      EXPECT_FALSE(run.inch);
      const GcodeProgramRead read = read_gcode(file, options.machine.rotary_letter);
      ASSERT_EQ(run.moves.size(), read.moves.size() + read.rotations.size());
      // In program order; the first two moves reach safe Z and then X Y (axes rs274 counts as 0 before).
      std::size_t r = 0, event = 0;
      for (std::size_t i = 0; i < read.moves.size(); ++i, ++event) {
        for (; r < read.rotations.size() && read.rotations[r].before_move == i; ++r, ++event)
          EXPECT_NEAR(run.moves[event].a, read.rotations[r].to, 1e-4);
        if (event < 2) continue;
        const rotomill::test::CanonMove& m = run.moves[event];
        ASSERT_EQ(m.rapid, read.moves[i].rapid) << "line " << read.moves[i].line;
        ASSERT_LT((m.xyz - read.moves[i].to).cwiseAbs().maxCoeff(), 1e-4) << "line " << read.moves[i].line;
        ASSERT_NEAR(m.a, read.moves[i].a, 1e-4) << "line " << read.moves[i].line;
      }
      ::testing::Test::RecordProperty(program.name + "_rs274_moves", std::to_string(run.moves.size()));
    }
  }
  // The programs themselves, simulated with the plan's assemblies at 0.1 mm: only the flutes meet
  // material, no section enters a held zone, and most of the surface comes out within 0.1 mm.
  {
    const GcodeVerifySummary programs = verify_gcode(dir, GcodeVerifyOptions{}, quiet);
    EXPECT_EQ(programs.collisions(), 0);
    EXPECT_EQ(programs.zone_entries(), 0);
    EXPECT_GT(programs.deviation.within_tolerance_mm2, min_within * programs.deviation.area_mm2);
    if (programs.deviation.within_tolerance_mm2 < 0.8 * programs.deviation.area_mm2) {
      double unreached = 0.0;
      for (const SetupProgram& program : plan.programs)
        for (const StepToolpaths& step : program.steps) unreached += step.unreached.area;
      EXPECT_GT(unreached, 0.1 * programs.deviation.area_mm2) << "the programs leave material the plan did not report";
    }
    ::testing::Test::RecordProperty("gcode_within_0.1_percent",
                   std::to_string(100.0 * programs.deviation.within_tolerance_mm2 / programs.deviation.area_mm2));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

class RealModel : public ::testing::TestWithParam<std::string> {};

TEST_P(RealModel, PlanRespectsStockRegionsAndVisibility) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  const auto path = rotomill::test::shared_models_dir() / (GetParam() + ".obj");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " missing";
  check_plan(path, GetParam());
}

// The paper's five, and two hard cases it does not have: spot (a quadruped: legs under a body) and
// fandisk (a CAD part: sharp creases, flat walls).
INSTANTIATE_TEST_SUITE_P(SharedModels, RealModel, ::testing::Values("kitten", "moai", "3holes", "david", "BU", "spot", "fandisk"));

// The local Booleans (only the faces that can meet the other operand corefined) against the whole
// corefinement on a real plan: the same steps and solids. Their faces may differ only where a cut
// face has cocircular points (the Delaunay triangulation's tie), so the volumes agree to rounding.
TEST(RealModelBooleans, LocalAndWholeBooleansGiveTheSameSteps) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  const auto path = rotomill::test::shared_models_dir() / "spot.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " missing";
  PlanOptions options;
  options.programs = false;
  Progress quiet(true);
  const PlanResult local = run_plan(path, options, quiet);
  options.fabrication.local_booleans = false;
  const PlanResult whole = run_plan(path, options, quiet);
  ASSERT_EQ(local.fabrication.steps.size(), whole.fabrication.steps.size());
  for (std::size_t i = 0; i < whole.fabrication.steps.size(); ++i) {
    const FabricationStep& l = local.fabrication.steps[i];
    const FabricationStep& w = whole.fabrication.steps[i];
    SCOPED_TRACE(w.name);
    EXPECT_EQ(l.name, w.name);
    EXPECT_EQ(l.target.num_faces(), w.target.num_faces());
    EXPECT_EQ(l.stock.num_faces(), w.stock.num_faces());
    EXPECT_NEAR(signed_volume(l.target), signed_volume(w.target), 1e-12 * signed_volume(w.target));
    EXPECT_NEAR(signed_volume(l.stock), signed_volume(w.stock), 1e-12 * signed_volume(w.stock));
    EXPECT_NEAR(surface_area(l.target), surface_area(w.target), 1e-9 * surface_area(w.target));
  }
  EXPECT_EQ(local.fabrication.exact_chain, whole.fabrication.exact_chain);
}

// Hard cases made from primitives (issue 18): legs under a body, an arm across a chest, a deep
// fold, planned like a user's model (their tessellation is a Boolean's: slivers along every seam).
// The default finisher (20 mm out of its holder) cannot reach under the quadruped's body between
// its legs, nor the end steps' deepest clearing (the plan asks for 47-84 mm): the quadruped's and
// the arm's programs leave 67% and 78% of the surface within 0.1 mm, and the plan reports the rest.
class HardCase : public ::testing::TestWithParam<std::string> {};

TEST_P(HardCase, PlanRespectsStockRegionsAndVisibility) {
  const auto dir = rotomill::test::fresh_temp_dir("hard-case-" + GetParam());
  const auto path = dir / (GetParam() + ".obj");
  write_obj(path, rotomill::test::make_hard_case(GetParam()));
  check_plan(path, GetParam(), 0.6);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Primitives, HardCase, ::testing::ValuesIn(rotomill::test::hard_case_names()));
