// Tests of the charts stage: chart extraction, small-chart removal and hidden areas, on shapes
// with known answers and on the shared models through the pipeline.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/charts.h"
#include "charts/cleanup_detail.h"

#include "rotomill/axis.h"
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "rotomill/segmentation.h"
#include "rotomill/visibility.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numeric>
#include <set>
#include <vector>

namespace rotomill {
namespace {

constexpr int kSides = 120;

EndRegions end_regions_of(const Mesh& mesh, const VisibilityScene& scene) {
  return grow_end_regions(make_region_growth_context(mesh), scene, Vec3::UnitX(), end_min_cos(AxisOptions{}));
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Partition invariants of a chart list: every face in exactly one chart, one label per chart,
// charts connected, areas summing to the surface.
void expect_partition(const Mesh& mesh, const std::vector<Chart>& charts, const std::vector<int>& labels) {
  const auto adjacency = face_adjacency(mesh);
  std::vector<int> owner(mesh.num_faces(), -1);
  double area = 0.0;
  for (const Chart& chart : charts) {
    ASSERT_FALSE(chart.faces.empty());
    EXPECT_TRUE(std::is_sorted(chart.faces.begin(), chart.faces.end()));
    area += chart.area;
    for (int f : chart.faces) {
      EXPECT_EQ(owner[f], -1) << "face " << f << " in two charts";
      owner[f] = chart.id;
      EXPECT_EQ(labels[f], chart.label);
    }
    // Connected: a flood inside the chart reaches all its faces.
    std::vector<int> stack{chart.faces.front()};
    std::set<int> seen{chart.faces.front()};
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int g : adjacency[f])
        if (g >= 0 && labels[g] == chart.label && seen.insert(g).second) stack.push_back(g);
    }
    EXPECT_EQ(seen.size(), chart.faces.size()) << "chart " << chart.id;
  }
  for (int f = 0; f < mesh.num_faces(); ++f) EXPECT_GE(owner[f], 0) << "face " << f << " in no chart";
  EXPECT_NEAR(area, surface_area(mesh), 1e-9 * surface_area(mesh));
}

std::vector<int> end_labels(const Mesh& mesh, const EndRegions& ends) {
  std::vector<int> labels(mesh.num_faces(), -1);
  for (int f : ends.top) labels[f] = top_label(kSides);
  for (int f : ends.bottom) labels[f] = bottom_label(kSides);
  return labels;
}

TEST(Charts, IdsFollowLowestFace) {
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 4);
  const auto adjacency = face_adjacency(box);
  // One label per axis: opposite sides share a label, adjacent sides differ, so each side is
  // its own chart.
  const std::vector<Vec3> normals = face_normals(box);
  std::vector<int> labels(box.num_faces());
  for (int f = 0; f < box.num_faces(); ++f)
    for (int a = 0; a < 3; ++a)
      if (std::abs(normals[f][a]) > 0.5) labels[f] = 3 + a;
  const std::vector<int> ids = chart_ids(box, adjacency, labels);
  std::vector<int> first(6, -1);
  for (int f = 0; f < box.num_faces(); ++f)
    if (first[ids[f]] < 0) first[ids[f]] = f;
  EXPECT_EQ(*std::max_element(ids.begin(), ids.end()), 5);
  EXPECT_TRUE(std::is_sorted(first.begin(), first.end()));
  const std::vector<Chart> charts = charts_of(box, adjacency, labels, kSides);
  ASSERT_EQ(charts.size(), 6u);
  expect_partition(box, charts, labels);
  for (const Chart& chart : charts) {
    EXPECT_EQ(chart.kind, ChartKind::side);
    EXPECT_NEAR(chart.area, 4.0, 1e-12);
    EXPECT_EQ(chart.neighbors.size(), 4u);  // every side touches 4 others
  }
  EXPECT_EQ(chart_kind(kSides, kSides), ChartKind::top);
  EXPECT_EQ(chart_kind(kSides + 1, kSides), ChartKind::bottom);
  EXPECT_EQ(chart_kind(0, kSides), ChartKind::side);
}

// Segmentation then charts of a box along X: 4 side charts at 0/90/180/270 degrees plus top and
// bottom, nothing to clean, nothing hidden.
TEST(Charts, BoxHasFourSideChartsAndTwoEnds) {
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 32);
  const VisibilityScene scene(box);
  const EndRegions ends = end_regions_of(box, scene);
  const Segmentation seg = segment(box, scene, ends, {}, {});
  std::vector<int> labels = seg.labels;
  const CleanupResult cleanup = remove_small_charts(box, seg.side_visibility, labels, {}, kSides);
  EXPECT_EQ(cleanup.removed_charts, 0);
  EXPECT_EQ(labels, seg.labels);
  const std::vector<Chart> charts = charts_of(box, face_adjacency(box), labels, kSides);
  expect_partition(box, charts, labels);
  std::multiset<int> side_angles;
  int tops = 0, bottoms = 0;
  for (const Chart& chart : charts) {
    if (chart.kind == ChartKind::side) side_angles.insert(static_cast<int>(label_angle_deg(chart.label, kSides)));
    tops += chart.kind == ChartKind::top;
    bottoms += chart.kind == ChartKind::bottom;
  }
  EXPECT_EQ(side_angles, (std::multiset<int>{0, 90, 180, 270}));
  EXPECT_EQ(tops, 1);
  EXPECT_EQ(bottoms, 1);
  for (double hidden : chart_hidden_areas(box, scene, charts, kSides)) EXPECT_EQ(hidden, 0.0);
}

// A small chart that its neighbour's direction cannot see is merged by default (the paper) but
// kept with max_orphan_fraction < 1.
TEST(Charts, SmallChartThatWouldBeOrphanedIsKeptOnRequest) {
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 32);
  const VisibilityScene scene(box);
  const EndRegions ends = end_regions_of(box, scene);
  const Segmentation seg = segment(box, scene, ends, {}, {});
  std::vector<int> labels = seg.labels;
  const auto normals = face_normals(box);
  const auto centroids = face_centroids(box);
  int patch = 0;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (normals[f].z() < 0.9) continue;
    const bool in_patch = std::abs(centroids[f].x()) < 0.12 && std::abs(centroids[f].y()) < 0.12;
    labels[f] = in_patch ? 0 : 60;  // the patch is milled from +Z, the rest of the face from -Z (blind)
    patch += in_patch;
  }
  ASSERT_GT(patch, 0);
  std::vector<int> merged = labels, kept = labels, redirected = labels;
  ChartOptions flood_only;
  flood_only.redirect_merges = false;  // the paper's merge
  ChartOptions keep = flood_only;
  keep.max_orphan_fraction = 0.5;
  const CleanupResult a = remove_small_charts(box, seg.side_visibility, merged, flood_only, kSides);
  const CleanupResult b = remove_small_charts(box, seg.side_visibility, kept, keep, kSides);
  EXPECT_EQ(a.removed_charts, 1);
  EXPECT_GT(a.lost_visibility_faces, 0);
  EXPECT_EQ(a.redirected_merges, 0);
  EXPECT_EQ(b.removed_charts, 0);
  EXPECT_EQ(b.lost_visibility_faces, 0);
  EXPECT_EQ(kept, labels);
  // With redirected merges (the default) the blind rest of the face turns to the patch's
  // direction, the best aligned of those that see the whole face: +Z, label 0.
  const CleanupResult c = remove_small_charts(box, seg.side_visibility, redirected, {}, kSides);
  EXPECT_EQ(c.removed_charts, 1);
  EXPECT_EQ(c.redirected_merges, 1);
  EXPECT_EQ(c.lost_visibility_faces, 0);
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() > 0.9) {
      EXPECT_EQ(redirected[f], 0) << f;
    }
}

// Re-aiming: the +Z chart of a box given a direction that cannot see it (99 degrees) turns to the
// best-aligned direction within 30 degrees that sees all of it (69 degrees); charts that their
// direction sees keep it.
TEST(Charts, ReaimTurnsAChartToADirectionThatSeesIt) {
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 32);
  const VisibilityScene scene(box);
  const EndRegions ends = end_regions_of(box, scene);
  const Segmentation seg = segment(box, scene, ends, {}, {});
  std::vector<int> labels = seg.labels;
  const auto normals = face_normals(box);
  std::vector<int> up;
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() > 0.9) {
      ASSERT_EQ(labels[f], 0);  // the +Z side is milled from 0 degrees
      labels[f] = 33;           // 99 degrees: sees none of it
      up.push_back(f);
    }
  const std::vector<int> before = labels;
  const ReaimResult r = reaim_side_charts(box, seg.side_visibility, labels, kSides, 30.0);
  EXPECT_EQ(r.reaimed_charts, 1);
  EXPECT_GT(r.hidden_before, 3.9);  // the whole 2 x 2 face
  EXPECT_NEAR(r.hidden_after, 0.0, 1e-12);
  for (int f : up) EXPECT_EQ(labels[f], 23);
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() <= 0.9) {
      EXPECT_EQ(labels[f], before[f]);
    }
  // Nothing to do the second time.
  EXPECT_EQ(reaim_side_charts(box, seg.side_visibility, labels, kSides, 30.0).reaimed_charts, 0);
}

// A cylinder along X: side charts cover the whole side and the two flat ends are top and bottom.
TEST(Charts, CylinderSideChartsCoverTheSide) {
  const Mesh cylinder = test::make_cylinder(Vec3::Zero(), Vec3::UnitX(), 1.0, 3.0, 96, 24);
  const VisibilityScene scene(cylinder);
  const EndRegions ends = end_regions_of(cylinder, scene);
  const Segmentation seg = segment(cylinder, scene, ends, {}, {});
  std::vector<int> labels = seg.labels;
  (void)remove_small_charts(cylinder, seg.side_visibility, labels, {}, kSides);
  const std::vector<Chart> charts = charts_of(cylinder, face_adjacency(cylinder), labels, kSides);
  expect_partition(cylinder, charts, labels);
  const std::vector<Vec3> normals = face_normals(cylinder);
  const std::vector<double> areas = face_areas(cylinder);
  double side_area = 0.0, side_chart_area = 0.0;
  for (int f = 0; f < cylinder.num_faces(); ++f)
    if (std::abs(normals[f].x()) < 0.5) side_area += areas[f];
  int sides = 0;
  for (const Chart& chart : charts) {
    if (chart.kind != ChartKind::side) {
      // One flat end each, exactly the end region.
      const auto& region = chart.kind == ChartKind::top ? ends.top : ends.bottom;
      EXPECT_EQ(chart.faces, region);
      continue;
    }
    ++sides;
    side_chart_area += chart.area;
    EXPECT_EQ(chart.neighbors.size(), 4u) << "a side chart touches 2 side charts and both ends";
  }
  EXPECT_GE(sides, 3);
  EXPECT_NEAR(side_chart_area, side_area, 1e-9 * side_area);
  for (double hidden : chart_hidden_areas(cylinder, scene, charts, kSides)) EXPECT_EQ(hidden, 0.0);
}

// A 16 x 16 subdivided box [-1,1]^3 with its end regions and side visibility, for tests that
// label its faces by hand.
class HandLabelledBox : public ::testing::Test {
 protected:
  const Mesh box = test::make_subdivided_box(Vec3::Constant(-1), Vec3::Constant(1), 16);
  const VisibilityScene scene{box};
  const EndRegions ends = end_regions_of(box, scene);
  const std::vector<FaceBitset> visibility = side_visibility(scene, kSides);
  const std::vector<Vec3> normals = face_normals(box);
  const std::vector<Vec3> centroids = face_centroids(box);

  // The side label of side face f: `plus_z` on the +Z side, `plus_y` on +Y, `minus_z` on -Z,
  // `minus_y` on -Y.
  [[nodiscard]] int side_of(int f, int plus_z, int plus_y, int minus_z, int minus_y) const {
    return normals[f].z() > 0.5 ? plus_z : normals[f].y() > 0.5 ? plus_y : normals[f].z() < -0.5 ? minus_z : minus_y;
  }
  // The end regions on their labels, every side face on side_of().
  [[nodiscard]] std::vector<int> labelled(int plus_z, int plus_y, int minus_z, int minus_y) const {
    std::vector<int> labels = end_labels(box, ends);
    for (int f = 0; f < box.num_faces(); ++f)
      if (labels[f] < 0) labels[f] = side_of(f, plus_z, plus_y, minus_z, minus_y);
    return labels;
  }
};

// A hand-made labelling of a box: a small island on the +Z side is dissolved into the side around
// it (the only direction among its neighbours that sees it); end charts are untouched.
TEST_F(HandLabelledBox, SmallIslandIsDissolvedIntoItsNeighbour) {
  std::vector<int> labels = end_labels(box, ends);
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] >= 0) continue;
    labels[f] = side_of(f, 0, 30, 60, 90);
    // An island of label 10 in the middle of the +Z side (it sees the +Z side too).
    if (normals[f].z() > 0.5 && centroids[f].head<2>().norm() < 0.3) labels[f] = 10;
  }
  const std::vector<int> before = labels;
  ChartOptions options;
  options.min_chart_area = 0.02;  // the island is about 0.3% of the 24 units of area
  const CleanupResult cleanup = remove_small_charts(box, visibility, labels, options, kSides);
  EXPECT_EQ(cleanup.charts_before, 7);
  EXPECT_EQ(cleanup.charts_after, 6);
  EXPECT_EQ(cleanup.removed_charts, 1);
  EXPECT_EQ(cleanup.lost_visibility_faces, 0);
  EXPECT_TRUE(cleanup.kept_small_charts.empty());
  for (int f = 0; f < box.num_faces(); ++f) {
    EXPECT_EQ(labels[f], before[f] == 10 ? 0 : before[f]) << f;
  }
}

// An island between two side charts whose faces only one of them sees goes to that one, and a
// small side chart that touches only an end region is kept and reported.
TEST_F(HandLabelledBox, DissolvePrefersSeeingNeighbourAndKeepsEnclosedCharts) {
  std::vector<int> labels = end_labels(box, ends);
  int island = 0;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] >= 0) {
      // A side-labelled patch inside the top region: it touches no side chart.
      if (labels[f] == top_label(kSides) && Vec3(0, centroids[f].y(), centroids[f].z()).norm() < 0.2) labels[f] = 5;
      continue;
    }
    if (normals[f].z() > 0.5) {
      // The +Z side: its upper half (y > 0) on label 20 (60 deg, sees +Y and +Z), lower on label 100.
      labels[f] = centroids[f].y() > 0.0 ? 20 : 100;
      // A small strip of label 0 straddling y = 0 near x = 0.
      if (std::abs(centroids[f].y()) < 0.15 && std::abs(centroids[f].x()) < 0.3) labels[f] = 0, ++island;
    } else {
      labels[f] = normals[f].y() > 0.5 ? 30 : normals[f].z() < -0.5 ? 60 : 90;
    }
  }
  ASSERT_GT(island, 0);
  const std::vector<int> before = labels;
  ChartOptions options;
  options.min_chart_area = 0.02;
  const CleanupResult cleanup = remove_small_charts(box, visibility, labels, options, kSides);
  // Label 20 (60 deg) and label 100 (300 deg) both see the +Z side, so the strip is split between
  // them along its middle, every face still visible.
  EXPECT_EQ(cleanup.lost_visibility_faces, 0);
  for (int f = 0; f < box.num_faces(); ++f)
    if (before[f] == 0) {
      EXPECT_TRUE(labels[f] == 20 || labels[f] == 100) << labels[f];
    }
  // The patch inside the top region stays (reported); the end regions are unchanged.
  ASSERT_EQ(cleanup.kept_small_charts.size(), 1u);
  const std::vector<Chart> charts = charts_of(box, face_adjacency(box), labels, kSides);
  EXPECT_EQ(charts[cleanup.kept_small_charts[0]].label, 5);
  for (int f : ends.top) EXPECT_TRUE(labels[f] == top_label(kSides) || labels[f] == 5);
  for (int f : ends.bottom) EXPECT_EQ(labels[f], bottom_label(kSides));
  for (int f = 0; f < box.num_faces(); ++f)
    if (before[f] == top_label(kSides) || before[f] == bottom_label(kSides)) {
      EXPECT_EQ(labels[f], before[f]);
    }
}

// The rescue (issue 18): faces a merge handed to a direction that cannot see them go back to the
// direction of a chart still standing that sees them; when none does, to as few new directions
// as cover them; and a piece that would be a chart of its own below min_rescue_area stays.
TEST_F(HandLabelledBox, RescueGivesHiddenFacesBackToASeeingDirection) {
  // (35 and 85 lean a little below the +Y and -Y sides: no label but 0's neighbours grazes +Z)
  std::vector<int> segmented = labelled(0, 35, 60, 85);
  const double total = surface_area(box);
  ChartOptions options;
  options.min_chart_area = 0.02;
  options.min_rescue_area = 1e-4;

  // A strip of the +Z side on label 45 (135 deg: turned away from +Z): back to 0.
  std::vector<int> labels = segmented;
  int strip = 0;
  for (int f = 0; f < box.num_faces(); ++f)
    if (segmented[f] == 0 && centroids[f].y() > 0.75) labels[f] = 45, ++strip;
  ASSERT_GT(strip, 0);
  RescueResult rescue = rescue_hidden_faces(box, visibility, segmented, labels, options, kSides);
  EXPECT_EQ(rescue.faces, strip);
  EXPECT_TRUE(rescue.new_labels.empty());
  EXPECT_TRUE(rescue.charts.empty());  // it joined the +Z chart again
  EXPECT_EQ(labels, segmented);

  // The whole +Z side on label 45: no standing chart sees it (45, 35, 60 and 85 all look below
  // its plane); one new direction covers it all, the best aligned of those that see
  // it (label 0, straight up).
  labels = segmented;
  double top_side = 0.0;
  const std::vector<double> areas = face_areas(box);
  for (int f = 0; f < box.num_faces(); ++f)
    if (segmented[f] == 0) labels[f] = 45, top_side += areas[f];
  rescue = rescue_hidden_faces(box, visibility, segmented, labels, options, kSides);
  EXPECT_EQ(rescue.new_labels, std::vector<int>{0});
  EXPECT_NEAR(rescue.area, top_side, 1e-9 * total);
  EXPECT_EQ(labels, segmented);
  for (int f = 0; f < box.num_faces(); ++f) EXPECT_TRUE(labels[f] > kSides - 1 || visibility[labels[f]].test(f)) << f;

  // A rescue area above the +Z side's share: nothing comes back.
  labels = segmented;
  for (int f = 0; f < box.num_faces(); ++f)
    if (segmented[f] == 0) labels[f] = 45;
  const std::vector<int> merged = labels;
  options.min_rescue_area = 1.5 * top_side / total;
  rescue = rescue_hidden_faces(box, visibility, segmented, labels, options, kSides);
  EXPECT_EQ(rescue.faces, 0);
  EXPECT_EQ(labels, merged);
  // No rescue at all when it is off.
  options.min_rescue_area = 0.0;
  rescue = rescue_hidden_faces(box, visibility, segmented, labels, options, kSides);
  EXPECT_EQ(rescue.faces, 0);
}

// A lost piece that no bordering chart's direction sees joins a standing chart of a direction
// that sees it through a corridor of faces that direction sees, instead of becoming an island: on
// the +Z side, a quad (x, y in [0.5, 0.625] x [0, 0.125]) on 45 (it cannot see +Z) inside a chart
// on 45, one quad away from a strip (x > 0.75) on 0.
TEST_F(HandLabelledBox, RescueJoinsAStandingChartThroughACorridor) {
  std::vector<int> labels = labelled(45, 35, 60, 85);
  std::vector<int> segmented = labels;
  std::vector<int> island;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (normals[f].z() < 0.5) continue;
    const Vec3& c = centroids[f];
    if (c.x() > 0.75) labels[f] = segmented[f] = 0;
    if (c.x() > 0.5 && c.x() < 0.625 && c.y() > 0.0 && c.y() < 0.125) segmented[f] = 0, island.push_back(f);
  }
  ASSERT_EQ(island.size(), 2u);
  int strip_face = -1;
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() > 0.5 && centroids[f].x() > 0.75) strip_face = f;
  ChartOptions options;
  options.min_chart_area = 0.02;
  options.min_rescue_area = 1e-4;
  const auto adjacency = face_adjacency(box);
  std::vector<int> alone = labels;
  options.rescue_corridor = 0.0;
  RescueResult rescue = rescue_hidden_faces(box, visibility, segmented, alone, options, kSides);
  EXPECT_EQ(rescue.faces, 2);
  const std::vector<int> ids_alone = chart_ids(box, adjacency, alone);
  EXPECT_EQ(alone[island[0]], 0);
  EXPECT_NE(ids_alone[island[0]], ids_alone[strip_face]);  // an island

  options.rescue_corridor = 0.1;
  rescue = rescue_hidden_faces(box, visibility, segmented, labels, options, kSides);
  EXPECT_EQ(rescue.faces, 4);  // the island and the quad between it and the strip
  EXPECT_TRUE(rescue.new_labels.empty());
  const std::vector<int> ids = chart_ids(box, adjacency, labels);
  for (const int f : island) {
    EXPECT_EQ(labels[f], 0);
    EXPECT_EQ(ids[f], ids[strip_face]);  // one chart with the strip
  }
  // Every face that changed is seen by its new label; the chart on 45 is still one chart.
  std::set<int> on_45;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] != alone[f] || labels[f] != segmented[f]) {
      if (labels[f] < kSides) {
        EXPECT_TRUE(visibility[labels[f]].test(f)) << f;
      }
    }
    if (labels[f] == 45) on_45.insert(ids[f]);
  }
  EXPECT_EQ(on_45.size(), 1u);
}

// A piece the smoothed boundary handed to a chart that cannot see it goes back to its face's
// label; a piece on a label that sees it stays.
TEST_F(HandLabelledBox, PiecesGoBackToTheirFaceLabelWhereTheNewOneCannotSeeThem) {
  std::vector<int> parent_labels = labelled(0, 35, 60, 85);
  // Each face its own piece; on the +Z side, one piece on 45 (turned away from +Z), one on 10 (it sees +Z).
  std::vector<int> parent_face(box.num_faces());
  std::iota(parent_face.begin(), parent_face.end(), 0);
  std::vector<int> labels = parent_labels;
  int away = -1, seeing = -1;
  for (int f = 0; f < box.num_faces() && (away < 0 || seeing < 0); ++f)
    if (parent_labels[f] == 0) (away < 0 ? away : seeing) = f;
  labels[away] = 45;
  labels[seeing] = 10;
  ASSERT_TRUE(visibility[10].test(seeing));
  EXPECT_EQ(keep_pieces_where_seen(parent_face, parent_labels, visibility, labels, kSides), 1);
  EXPECT_EQ(labels[away], 0);
  EXPECT_EQ(labels[seeing], 10);
  for (int f = 0; f < box.num_faces(); ++f)
    if (f != seeing) {
      EXPECT_EQ(labels[f], parent_labels[f]);
    }
}

// A piece of a side chart smaller than min_area joins the side neighbour it shares the most
// boundary with; pieces above it and end charts stay.
TEST_F(HandLabelledBox, FragmentsJoinTheirLongestBorderingNeighbour) {
  std::vector<int> labels = end_labels(box, ends);
  int fragment = 0;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] >= 0) continue;
    labels[f] = side_of(f, 0, 30, 60, 90);
    // The two triangles of one quad of the +Z side on label 7.
    if (normals[f].z() > 0.5 && centroids[f].x() > 0.0 && centroids[f].x() < 0.125 && centroids[f].y() > 0.0 &&
        centroids[f].y() < 0.125)
      labels[f] = 7, ++fragment;
  }
  ASSERT_EQ(fragment, 2);
  const double total = surface_area(box);
  std::vector<int> kept = labels;
  EXPECT_EQ(merge_fragments(box, kept, kSides, 1e-6 * total), 0);  // nothing so small
  EXPECT_EQ(kept, labels);
  const int merged = merge_fragments(box, labels, kSides, 0.01 * total);
  EXPECT_EQ(merged, 1);
  for (int f = 0; f < box.num_faces(); ++f) {
    EXPECT_NE(labels[f], 7);
    if (kept[f] != 7) {
      EXPECT_EQ(labels[f], kept[f]);
    }
  }
  for (int f = 0; f < box.num_faces(); ++f)
    if (kept[f] == 7) {
      EXPECT_EQ(labels[f], 0);
    }
}

// With a visibility scene, a fragment joins the neighbour whose direction sees it, even when
// another neighbour shares more of its border: two quads at the +Y edge of the +Z side on label 7,
// the rest of the +Z side on 45 (135 deg: it cannot see +Z faces), the +Y side on 20 (60 deg:
// it sees the +Z side too).
TEST_F(HandLabelledBox, FragmentsJoinTheNeighbourThatSeesThemWithAScene) {
  std::vector<int> labels = end_labels(box, ends);
  int fragment = 0;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] >= 0) continue;
    labels[f] = side_of(f, 45, 20, 60, 90);
    if (normals[f].z() > 0.5 && centroids[f].x() > 0.0 && centroids[f].x() < 0.125 && centroids[f].y() > 0.75)
      labels[f] = 7, ++fragment;
  }
  ASSERT_EQ(fragment, 4);
  const double total = surface_area(box);
  std::vector<int> by_border = labels;
  EXPECT_EQ(merge_fragments(box, by_border, kSides, 0.01 * total), 1);
  std::vector<int> by_sight = labels;
  EXPECT_EQ(merge_fragments(box, by_sight, kSides, 0.01 * total, &scene), 1);
  for (int f = 0; f < box.num_faces(); ++f)
    if (labels[f] == 7) {
      EXPECT_EQ(by_border[f], 45);  // 0.625 of border against 0.125
      EXPECT_EQ(by_sight[f], 20);
      EXPECT_TRUE(visibility[20].test(f));
    } else {
      EXPECT_EQ(by_border[f], labels[f]);
      EXPECT_EQ(by_sight[f], labels[f]);
    }
}

// The rescue on the final geometry finds the hidden faces itself (no segmented labelling): a
// strip of the +Z side on 45 joins the +Z chart around it; the whole +Z side on 45 takes one new
// label, the best aligned; above the side's share, or off, nothing changes.
TEST_F(HandLabelledBox, FinalRescueFindsHiddenFacesAndGivesThemASeeingLabel) {
  std::vector<int> sides = labelled(0, 35, 60, 85);
  const double total = surface_area(box);
  const std::vector<double> areas = face_areas(box);
  ChartOptions options;
  options.min_chart_area = 0.02;
  options.min_rescue_area = 1e-4;
  // Nothing hidden: nothing to do.
  std::vector<int> labels = sides;
  EXPECT_EQ(rescue_hidden_on_final(box, scene, labels, options, kSides).faces, 0);
  EXPECT_EQ(labels, sides);

  int strip = 0;
  for (int f = 0; f < box.num_faces(); ++f)
    if (sides[f] == 0 && centroids[f].y() > 0.75) labels[f] = 45, ++strip;
  ASSERT_GT(strip, 0);
  RescueResult rescue = rescue_hidden_on_final(box, scene, labels, options, kSides);
  EXPECT_EQ(rescue.faces, strip);
  EXPECT_TRUE(rescue.new_labels.empty());
  EXPECT_EQ(labels, sides);
  // The +Z side split between 10 (x < 0; 30 deg, it sees +Z) and 0: the strip joins the chart
  // each of its faces grows in from, not the better-aligned 0 throughout.
  std::vector<int> split = sides;
  for (int f = 0; f < box.num_faces(); ++f)
    if (sides[f] == 0 && centroids[f].x() < 0.0) split[f] = 10;
  labels = split;
  for (int f = 0; f < box.num_faces(); ++f)
    if (sides[f] == 0 && centroids[f].y() > 0.75) labels[f] = 45;
  EXPECT_EQ(rescue_hidden_on_final(box, scene, labels, options, kSides).faces, strip);
  EXPECT_EQ(labels, split);

  double top_side = 0.0;
  for (int f = 0; f < box.num_faces(); ++f)
    if (sides[f] == 0) labels[f] = 45, top_side += areas[f];
  const std::vector<int> merged = labels;
  rescue = rescue_hidden_on_final(box, scene, labels, options, kSides);
  EXPECT_EQ(rescue.new_labels, std::vector<int>{0});
  EXPECT_NEAR(rescue.area, top_side, 1e-9 * total);
  EXPECT_EQ(labels, sides);

  labels = merged;
  options.min_rescue_area = 1.5 * top_side / total;
  EXPECT_EQ(rescue_hidden_on_final(box, scene, labels, options, kSides).faces, 0);
  EXPECT_EQ(labels, merged);
  options.min_rescue_area = 0.0;
  EXPECT_EQ(rescue_hidden_on_final(box, scene, labels, options, kSides).faces, 0);
  EXPECT_EQ(labels, merged);
}

// Two pockets of the +Z side that its chart's direction (0) does not see, each below the rescue's
// minimum, seen only by 60 deg (label 20), which no chart carries: the greedy cover takes neither
// (each alone would go back), and only joining them through a corridor of +Z faces that 20 sees
// makes one chart of 20 that holds the minimum. Hand-made visibility sets, the rescue's own stage.
TEST_F(HandLabelledBox, SmallPiecesOfOneDirectionJoinThroughACorridor) {
  const std::vector<int> sides = labelled(0, 35, 60, 85);
  std::vector<int> first, second;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (normals[f].z() < 0.5) continue;
    const Vec3& c = centroids[f];
    if (c.y() > 0.0 && c.y() < 0.125 && c.x() > -0.375 && c.x() < -0.25) first.push_back(f);
    if (c.y() > 0.0 && c.y() < 0.125 && c.x() > 0.25 && c.x() < 0.375) second.push_back(f);
  }
  ASSERT_EQ(first.size(), 2u);
  ASSERT_EQ(second.size(), 2u);
  std::vector<std::uint8_t> lost(box.num_faces(), 0);
  for (const std::vector<int>* piece : {&first, &second})
    for (const int f : *piece) lost[f] = 1;
  // Only 20 sees the pockets; every other face as the rays see it.
  std::vector<FaceBitset> sets(kSides, FaceBitset(box.num_faces()));
  for (int l = 0; l < kSides; ++l)
    for (int f = 0; f < box.num_faces(); ++f)
      if (visibility[l].test(f) && (!lost[f] || l == 20)) sets[l].set(f);
  const cleanup_detail::FaceData data(box, sets, kSides);
  const cleanup_detail::Context context = data.context();
  const double piece_area = 2.0 * (0.125 * 0.125 / 2.0);  // two triangles of a 0.125 quad
  const double min_area = 1.5 * piece_area;                // one piece is too small, both are not
  const auto settings = [&](double minimum, double corridor, bool join) {
    cleanup_detail::RescueSettings s;
    s.min_area = minimum;
    s.max_corridor = corridor;
    s.join_small_pieces = join;
    return s;
  };

  // Without joining, the pieces stay hidden: no chart of 20 would hold the minimum alone.
  std::vector<int> alone = sides;
  cleanup_detail::rescue_lost_faces(context, lost, alone, settings(min_area, 1.0, false));
  EXPECT_EQ(alone, sides);
  // Corridors shorter than the gap (0.5 between the pieces' facing edges): nothing either.
  std::vector<int> short_corridor = sides;
  cleanup_detail::rescue_lost_faces(context, lost, short_corridor, settings(min_area, 0.3, true));
  EXPECT_EQ(short_corridor, sides);

  std::vector<int> labels = sides;
  cleanup_detail::rescue_lost_faces(context, lost, labels, settings(min_area, 1.0, true));
  for (const std::vector<int>* piece : {&first, &second})
    for (const int f : *piece) EXPECT_EQ(labels[f], 20) << f;
  // One chart of 20, every changed face seen by 20, the corridor along the gap only, and the +Z
  // chart around it still one chart.
  const auto adjacency = face_adjacency(box);
  const std::vector<int> ids = chart_ids(box, adjacency, labels);
  int changed = 0;
  std::set<int> on_20, on_0;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (labels[f] == 20) on_20.insert(ids[f]);
    if (labels[f] == 0) on_0.insert(ids[f]);
    if (labels[f] == sides[f]) continue;
    ++changed;
    EXPECT_EQ(labels[f], 20);
    EXPECT_TRUE(sets[20].test(f)) << f;
    EXPECT_EQ(sides[f], 0);
  }
  EXPECT_EQ(on_20.size(), 1u);
  EXPECT_EQ(on_0.size(), 1u);
  EXPECT_GT(changed, 4);   // the pieces and a corridor
  EXPECT_LE(changed, 12);  // the 4 pieces' faces and a path across the 4 quads between them

  // Corridors count their length three times inside a chart: across the +Z chart's interior the
  // gap is too long for 1.3; along a border (the +Z side above y = 0.125 on 10, which sees +Z but
  // not the pockets) it is not.
  cleanup_detail::RescueSettings weighted = settings(min_area, 1.3, true);
  weighted.interior_weight = 3.0;
  std::vector<int> inside = sides;
  cleanup_detail::rescue_lost_faces(context, lost, inside, weighted);
  EXPECT_EQ(inside, sides);
  std::vector<int> bordered = sides;
  for (int f = 0; f < box.num_faces(); ++f)
    if (normals[f].z() > 0.5 && centroids[f].y() > 0.125) bordered[f] = 10;
  std::vector<int> along = bordered;
  cleanup_detail::rescue_lost_faces(context, lost, along, weighted);
  for (const std::vector<int>* piece : {&first, &second})
    for (const int f : *piece) EXPECT_EQ(along[f], 20) << f;
  for (int f = 0; f < box.num_faces(); ++f) {
    if (along[f] != bordered[f]) {
      EXPECT_LT(centroids[f].y(), 0.125) << f;  // the corridor runs along the border
    }
  }

  // A minimum below one piece: the cover keeps each piece as a chart of its own, no corridor.
  std::vector<int> small_minimum = sides;
  cleanup_detail::rescue_lost_faces(context, lost, small_minimum, settings(0.5 * piece_area, 1.0, true));
  int changed_small = 0;
  for (int f = 0; f < box.num_faces(); ++f) changed_small += small_minimum[f] != sides[f];
  EXPECT_EQ(changed_small, 4);
}

// The box [-1,1] x [-2,2] x [-0.5,0.5] (28 units of area: +-Z sides 8, +-Y sides 2, ends 4), 8 x 8
// quads per side, with its end regions (the +-X sides) and side visibility.
class FlatBox : public ::testing::Test {
 protected:
  const Mesh box = test::make_subdivided_box(Vec3(-1, -2, -0.5), Vec3(1, 2, 0.5), 8);
  const VisibilityScene scene{box};
  const EndRegions ends = end_regions_of(box, scene);
  const std::vector<FaceBitset> visibility = side_visibility(scene, kSides);
  const std::vector<Vec3> normals = face_normals(box);
};

// A small chart that no neighbour's direction sees, on the box [-1,1] x [-2,2] x [-0.5,0.5] (28
// units of area): the +Y side (2 units, label 30) between the +Z side (8 units, label 0) and a
// chart made of the -Z and -Y sides (10 units, label 63 = 189 deg, which sees both). Labels 0
// and 63 cannot see +Y faces, so the flood (the paper's merge) leaves the +Y side hidden. No
// direction sees -Y and +Y together, so the redirected merge joins the +Y side to the +Z side,
// turned to the best-aligned direction that sees both: 8 cos t + 2 sin t is largest at 14.04 deg,
// label 5 (15 deg). Limited to 10 deg of turn, label 3 (9 deg); limited to 0 deg, the flood.
TEST_F(FlatBox, RedirectedMergeTurnsTheNeighbourThatSeesBoth) {
  std::vector<int> before = end_labels(box, ends);
  for (int f = 0; f < box.num_faces(); ++f)
    if (before[f] < 0) before[f] = normals[f].z() > 0.5 ? 0 : normals[f].y() > 0.5 ? 30 : 63;
  ChartOptions options;
  options.min_chart_area = 0.1;  // only the +Y side (7.1%) is below it
  auto run = [&](const ChartOptions& o, std::vector<int>& out) {
    out = before;
    return remove_small_charts(box, visibility, out, o, kSides);
  };
  // +Y and +Z faces on `label`, everything else unchanged.
  auto expect_merged = [&](const std::vector<int>& out, int label) {
    for (int f = 0; f < box.num_faces(); ++f)
      EXPECT_EQ(out[f], before[f] == 30 || before[f] == 0 ? label : before[f]) << f;
  };
  std::vector<int> flooded, any_turn, limited, no_turn;
  ChartOptions flood_only = options;
  flood_only.redirect_merges = false;
  const CleanupResult a = run(flood_only, flooded);
  EXPECT_EQ(a.removed_charts, 1);
  EXPECT_EQ(a.redirected_merges, 0);
  for (int f = 0; f < box.num_faces(); ++f)
    if (before[f] == 30) {
      EXPECT_FALSE(visibility[flooded[f]].test(f)) << f;  // orphaned
    }

  const CleanupResult b = run(options, any_turn);
  EXPECT_EQ(b.removed_charts, 1);
  EXPECT_EQ(b.redirected_merges, 1);
  EXPECT_EQ(b.lost_visibility_faces, 0);
  EXPECT_NEAR(b.redirected_hidden_gain, 2.0, 1e-9);
  EXPECT_EQ(b.charts_after, 4);  // +Z and +Y, -Z and -Y, top, bottom
  expect_merged(any_turn, 5);

  options.merge_max_turn_deg = 10.0;
  const CleanupResult c = run(options, limited);
  EXPECT_EQ(c.redirected_merges, 1);
  EXPECT_EQ(c.lost_visibility_faces, 0);
  expect_merged(limited, 3);

  options.merge_max_turn_deg = 0.0;
  const CleanupResult d = run(options, no_turn);
  EXPECT_EQ(d.redirected_merges, 0);
  EXPECT_EQ(no_turn, flooded);

  // Deterministic, and nothing small is left to remove.
  std::vector<int> again;
  options.merge_max_turn_deg = 180.0;
  (void)run(options, again);
  EXPECT_EQ(again, any_turn);
  EXPECT_EQ(remove_small_charts(box, visibility, any_turn, options, kSides).removed_charts, 0);
}

// The hand-over of a redirected merge, on the same box: the +Y side (label 30) lies between the
// +Z side and the -Z side. The +Z side forms one chart with the -Y side on label 105 (315 deg,
// sees both); the -Z side is on label 63 (189 deg). Neither sees +Y. The +Z chart turned to
// label 5 (15 deg) sees +Y and +Z, and hands its -Y faces to the -Z chart, whose label sees them:
// nothing is hidden. Turning the -Z chart to 165 deg would hide nothing either, but gains less
// fidelity (the +Z chart was the worse aligned one). Without the hand-over the +Z chart could not
// take the +Y side without hiding its -Y faces.
TEST_F(FlatBox, RedirectedMergeHandsUnseenFacesToTheChartsAround) {
  std::vector<int> labels = end_labels(box, ends);
  for (int f = 0; f < box.num_faces(); ++f)
    if (labels[f] < 0) labels[f] = normals[f].z() > 0.5 || normals[f].y() < -0.5 ? 105 : normals[f].y() > 0.5 ? 30 : 63;
  const std::vector<int> before = labels;
  ChartOptions options;
  options.min_chart_area = 0.1;  // only the +Y side (2 of 28 units) is below it
  const CleanupResult r = remove_small_charts(box, visibility, labels, options, kSides);
  EXPECT_EQ(r.charts_before, 5);
  EXPECT_EQ(r.removed_charts, 1);
  EXPECT_EQ(r.redirected_merges, 1);
  EXPECT_NEAR(r.redirected_hidden_gain, 2.0, 1e-9);
  EXPECT_EQ(r.lost_visibility_faces, 0);
  EXPECT_EQ(r.charts_after, 4);  // (+Y, +Z), (-Z, -Y), top, bottom
  for (int f = 0; f < box.num_faces(); ++f) {
    if (before[f] > kSides - 1) {
      EXPECT_EQ(labels[f], before[f]) << f;  // end regions untouched
    } else {
      const int expected = normals[f].z() > 0.5 || normals[f].y() > 0.5 ? 5 : 63;
      EXPECT_EQ(labels[f], expected) << f;
      EXPECT_TRUE(visibility[labels[f]].test(f)) << f;
    }
  }
}

TEST(Charts, TheHiddenFloorIsWhatNoAllowedDirectionSees) {
  // A torus about the X axis: the faces around its inner equator look at the axis, and every side
  // direction they face runs across the hole into the far wall: no side direction sees them. From
  // +X (an end's direction) only the faces turned towards +X can be seen.
  Mesh torus = rotomill::test::make_torus(10.0, 3.0, 96, 32);
  for (Vec3& v : torus.vertices) v = Vec3(v.z(), v.y(), -v.x());  // its axis from Z to X
  if (signed_volume(torus) < 0.0) flip_orientation(torus);
  const VisibilityScene scene(torus);
  constexpr int kSides = 120;
  Chart chart;
  chart.label = 0;
  chart.faces.resize(torus.num_faces());
  std::iota(chart.faces.begin(), chart.faces.end(), 0);
  const std::vector<double> areas = face_areas(torus);
  const auto centroid = [&](int f) {
    const Face& t = torus.faces[f];
    return (torus.vertices[t[0]] + torus.vertices[t[1]] + torus.vertices[t[2]]) / 3.0;
  };
  const HiddenFloor side = hidden_floor(torus, scene, {chart}, kSides);
  double inner = 0.0, on_inner_equator = 0.0;
  for (int f = 0; f < torus.num_faces(); ++f) {
    const Vec3 c = centroid(f);
    const double from_axis = std::hypot(c.y(), c.z());
    if (from_axis < 10.0) inner += areas[f];
    if (side.in_floor[f]) {
      EXPECT_LT(from_axis, 10.0) << f;  // only the inner half can hide from every side
    }
    if (from_axis < 7.2 && !side.in_floor[f]) ADD_FAILURE() << "inner-equator face " << f << " seen from a side";
    if (from_axis < 7.2) on_inner_equator += areas[f];
  }
  EXPECT_GT(on_inner_equator, 0.0);
  EXPECT_GT(side.area, on_inner_equator - 1e-9);
  // Exactly the faces that none of the 120 full visibility sets holds (the floor ray-tests only
  // the faces its chart's own direction misses).
  const std::vector<FaceBitset> all = side_visibility(scene, kSides);
  for (int f = 0; f < torus.num_faces(); ++f) {
    bool seen = false;
    for (const FaceBitset& set : all) seen = seen || set.test(f);
    EXPECT_EQ(side.in_floor[f] != 0, !seen) << f;
  }
  // (every face turned to the axis sends its rays across the hole into the far wall: the whole
  // inner half, within the faces whose centroid lies just beyond R)
  EXPECT_NEAR(side.area, inner, 0.05 * inner);
  ASSERT_EQ(side.chart_hidden_in_floor.size(), 1u);
  EXPECT_NEAR(side.chart_hidden_in_floor[0], side.area, 1e-9);
  // The chart's own direction sees less than all of them together: its hidden area holds the floor.
  EXPECT_GT(chart_hidden_areas(torus, scene, {chart}, kSides)[0], side.area);
  // As the +X end's chart, the floor is exactly what +X does not see, its hidden area.
  chart.label = top_label(kSides);
  const HiddenFloor end = hidden_floor(torus, scene, {chart}, kSides);
  EXPECT_NEAR(end.area, chart_hidden_areas(torus, scene, {chart}, kSides)[0], 1e-9);
  for (int f = 0; f < torus.num_faces(); ++f) {
    const Face& t = torus.faces[f];
    const Vec3 n = (torus.vertices[t[1]] - torus.vertices[t[0]]).cross(torus.vertices[t[2]] - torus.vertices[t[0]]);
    if (n.x() < -1e-9 * n.norm()) {
      EXPECT_TRUE(end.in_floor[f]) << f;  // turned away from +X
    }
  }
}

TEST(Charts, RejectsBadInput) {
  const Mesh box = test::make_box(Vec3::Constant(-1), Vec3::Constant(1));
  const VisibilityScene scene(box);
  const std::vector<FaceBitset> visibility = side_visibility(scene, kSides);
  std::vector<int> labels(box.num_faces(), 0);
  ChartOptions options;
  options.min_chart_area = 1.5;
  EXPECT_THROW((void)remove_small_charts(box, visibility, labels, options, kSides), InputError);
  options.min_chart_area = 0.01;
  options.merge_max_turn_deg = 181.0;
  EXPECT_THROW((void)remove_small_charts(box, visibility, labels, options, kSides), InputError);
  std::vector<int> short_labels(3, 0);
  EXPECT_THROW((void)remove_small_charts(box, visibility, short_labels, {}, kSides), Error);
  labels[0] = kSides + 2;
  EXPECT_THROW((void)remove_small_charts(box, visibility, labels, {}, kSides), Error);
}

// The shared models through the pipeline (machine frame, default options with automatic
// saliency; boundary smoothing off to keep it fast): every face labelled, end regions unchanged,
// assigned faces visible from their label except the reported unseen ones, no chart below the
// threshold after cleanup unless it touches no side chart. Chart counts, energies, times printed.
class RealModels : public ::testing::TestWithParam<std::string> {};

double stage_seconds(const PlanResult& plan, const std::string& name) {
  for (const auto& [stage, seconds] : plan.timings)
    if (stage == name) return seconds;
  return -1.0;
}

TEST_P(RealModels, SegmentAndCleanInvariants) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  Progress quiet(true);
  PlanOptions options;
  options.smooth_boundaries = false;
  const PlanResult plan = run_plan(test::shared_models_dir() / (GetParam() + ".obj"), options, quiet);
  const Mesh& mesh = plan.working;
  const Segmentation& seg = plan.segmentation;
  ASSERT_EQ(seg.labels.size(), mesh.faces.size());

  std::vector<int> fixed = end_labels(mesh, plan.regions);
  const std::set<int> unseen(seg.unseen_faces.begin(), seg.unseen_faces.end());
  int hidden = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    ASSERT_GE(seg.labels[f], 0);
    ASSERT_LE(seg.labels[f], kSides + 1);
    if (fixed[f] >= 0) {
      ASSERT_EQ(seg.labels[f], fixed[f]);
    } else {
      ASSERT_TRUE(is_side_label(seg.labels[f], kSides));
      if (!unseen.count(f) && !seg.side_visibility[seg.labels[f]].test(f)) ++hidden;
    }
  }
  EXPECT_EQ(hidden, 0);
  EXPECT_LE(seg.energy, seg.initial_energy);

  std::vector<int> labels = seg.labels;
  const auto start = std::chrono::steady_clock::now();
  const CleanupResult cleanup = remove_small_charts(mesh, seg.side_visibility, labels, {}, kSides);
  const double cleanup_seconds = seconds_since(start);
  EXPECT_EQ(cleanup.charts_after, plan.cleanup.charts_after);  // deterministic
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (fixed[f] >= 0) {
      EXPECT_EQ(labels[f], fixed[f]);
    } else {
      EXPECT_TRUE(is_side_label(labels[f], kSides));
    }
  }
  const VisibilityScene scene(mesh);
  const std::vector<Chart> charts = charts_of(mesh, face_adjacency(mesh), labels, kSides);
  expect_partition(mesh, charts, labels);
  const std::set<int> kept(cleanup.kept_small_charts.begin(), cleanup.kept_small_charts.end());
  for (const Chart& chart : charts)
    if (chart.kind == ChartKind::side && chart.area < cleanup.threshold_area) {
      EXPECT_TRUE(kept.count(chart.id)) << "chart " << chart.id << " below the threshold";
      for (int n : chart.neighbors) EXPECT_NE(charts[n].kind, ChartKind::side);
    }
  EXPECT_EQ(cleanup.charts_after, static_cast<int>(charts.size()));
  const std::vector<double> hidden_areas = chart_hidden_areas(mesh, scene, charts, kSides);
  const double hidden_area = std::accumulate(hidden_areas.begin(), hidden_areas.end(), 0.0);
  // Hidden after cleanup = unseen by every side direction + visibility lost to the merges.
  EXPECT_NEAR(hidden_area, seg.unseen_area + cleanup.lost_visibility_area, 1e-9 * seg.total_area);
  std::cout << GetParam() << ": " << mesh.num_faces() << " faces, " << charts.size() << " charts after cleanup ("
            << cleanup.charts_before << " before, " << cleanup.kept_small_charts.size() << " small kept), energy "
            << seg.energy << ", " << seg.cycles << " cycles, segmentation " << stage_seconds(plan, "segmentation")
            << " s, cleanup " << cleanup_seconds << " s, unseen " << 100.0 * seg.unseen_area / seg.total_area
            << "%, hidden after cleanup " << 100.0 * hidden_area / seg.total_area << "%\n";
  RecordProperty("charts", static_cast<int>(charts.size()));
}

INSTANTIATE_TEST_SUITE_P(Shared, RealModels, ::testing::ValuesIn(test::shared_model_names()),
                         [](const auto& info) { return info.param; });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(RealModels);

}  // namespace
}  // namespace rotomill
