// Tests of the boundary smoothing step (charts stage): invariants of the cut mesh, smoothing of
// jagged boundaries, crease boundaries kept, junctions, holes, touching loops, the quality bound,
// determinism, input checks, and a run on the real kitten model.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/boundary_smoothing.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <iostream>
#include <limits>
#include <string>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <vector>

namespace rotomill {
namespace {

// ---- Helpers --------------------------------------------------------------------------------

// Deterministic hash noise in [-1, 1].
double noise(int i, int salt = 0) {
  std::uint64_t x = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(salt) * 0xBF58476D1CE4E5B9ULL;
  x ^= x >> 31;
  x *= 0x94D049BB133111EBULL;
  x ^= x >> 29;
  return static_cast<double>(x % 2000001ULL) / 1000000.0 - 1.0;
}

double triangle_area(const Vec3& a, const Vec3& b, const Vec3& c) { return 0.5 * (b - a).cross(c - a).norm(); }

double triangle_min_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  auto angle = [](const Vec3& p, const Vec3& q, const Vec3& r) {
    const Vec3 u = q - p, w = r - p;
    return std::atan2(u.cross(w).norm(), u.dot(w));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)}) * 180.0 / std::numbers::pi;
}

// Edge-connected components of the faces of each chart: chart id -> component count.
std::map<int, int> chart_component_counts(const Mesh& mesh, const std::vector<int>& chart) {
  const std::vector<std::array<int, 3>> adj = face_adjacency(mesh);
  std::vector<int> comp(mesh.faces.size(), -1);
  std::map<int, int> counts;
  for (int seed = 0; seed < mesh.num_faces(); ++seed) {
    if (comp[seed] >= 0) continue;
    ++counts[chart[seed]];
    comp[seed] = seed;
    std::deque<int> queue{seed};
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      for (int g : adj[f])
        if (g >= 0 && comp[g] < 0 && chart[g] == chart[f]) {
          comp[g] = seed;
          queue.push_back(g);
        }
    }
  }
  return counts;
}

// Keeps the largest component of every label; the faces of its other components join the
// label of a neighbouring face (breadth first), so that every label is one connected chart.
std::vector<int> connect_charts(const Mesh& mesh, std::vector<int> label) {
  const std::vector<std::array<int, 3>> adj = face_adjacency(mesh);
  const int nf = mesh.num_faces();
  std::vector<int> comp(nf, -1);
  std::vector<double> comp_area;
  std::vector<int> comp_label;
  const std::vector<double> areas = face_areas(mesh);
  for (int seed = 0; seed < nf; ++seed) {
    if (comp[seed] >= 0) continue;
    const int id = static_cast<int>(comp_area.size());
    comp_area.push_back(0.0);
    comp_label.push_back(label[seed]);
    comp[seed] = id;
    std::deque<int> queue{seed};
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      comp_area[id] += areas[f];
      for (int g : adj[f])
        if (g >= 0 && comp[g] < 0 && label[g] == label[f]) {
          comp[g] = id;
          queue.push_back(g);
        }
    }
  }
  std::map<int, int> best;  // label -> its largest component
  for (int k = 0; k < static_cast<int>(comp_area.size()); ++k) {
    auto it = best.find(comp_label[k]);
    if (it == best.end() || comp_area[k] > comp_area[it->second]) best[comp_label[k]] = k;
  }
  std::vector<char> fixed(nf, 0);
  std::deque<int> queue;
  for (int f = 0; f < nf; ++f)
    if (best[label[f]] == comp[f]) {
      fixed[f] = 1;
      queue.push_back(f);
    }
  while (!queue.empty()) {
    const int f = queue.front();
    queue.pop_front();
    for (int g : adj[f])
      if (g >= 0 && !fixed[g]) {
        fixed[g] = 1;
        label[g] = label[f];
        queue.push_back(g);
      }
  }
  return label;
}

// Vertices where three or more distinct charts meet -> their charts.
std::map<int, std::set<int>> junctions(const Mesh& mesh, const std::vector<int>& chart) {
  std::vector<std::set<int>> around(mesh.vertices.size());
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int v : mesh.faces[f]) around[v].insert(chart[f]);
  std::map<int, std::set<int>> out;
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (around[v].size() >= 3) out[v] = around[v];
  return out;
}

// Length of the chart boundary and the boundary vertices' positions.
double boundary_length(const Mesh& mesh, const std::vector<int>& chart, std::vector<Vec3>* points = nullptr) {
  const std::vector<std::array<int, 3>> adj = face_adjacency(mesh);
  double length = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int i = 0; i < 3; ++i) {
      const int g = adj[f][i];
      if (g < 0 || g < f || chart[g] == chart[f]) continue;
      const Vec3& a = mesh.vertices[mesh.faces[f][i]];
      const Vec3& b = mesh.vertices[mesh.faces[f][(i + 1) % 3]];
      length += (b - a).norm();
      if (points) points->push_back(0.5 * (a + b));
    }
  return length;
}

std::map<int, double> chart_areas(const Mesh& mesh, const std::vector<int>& chart) {
  std::map<int, double> area;
  const std::vector<double> a = face_areas(mesh);
  for (int f = 0; f < mesh.num_faces(); ++f) area[chart[f]] += a[f];
  return area;
}

// Every invariant the step promises, checked against the input.
void expect_valid(const Mesh& mesh, const std::vector<int>& chart, const SmoothedCharts& out,
                  const BoundarySmoothingOptions& options = {}) {
  ASSERT_EQ(out.face_chart.size(), out.mesh.faces.size());
  ASSERT_EQ(out.parent_face.size(), out.mesh.faces.size());
  ASSERT_EQ(out.vertex_origin.size(), out.mesh.vertices.size());
  const MeshReport report = inspect_mesh(out.mesh);
  EXPECT_TRUE(report.closed());
  EXPECT_TRUE(report.manifold());
  EXPECT_TRUE(report.oriented());
  EXPECT_EQ(report.degenerate_faces, 0);
  EXPECT_EQ(report.components, inspect_mesh(mesh).components);
  EXPECT_NEAR(report.signed_volume, signed_volume(mesh), 1e-9 * std::abs(signed_volume(mesh)));

  // Same charts, each edge-connected as in the input.
  EXPECT_EQ(chart_component_counts(out.mesh, out.face_chart), chart_component_counts(mesh, chart));

  // Input vertices first and unchanged; every vertex where its origin says.
  for (int v = 0; v < mesh.num_vertices(); ++v) ASSERT_EQ(out.mesh.vertices[v], mesh.vertices[v]);
  const double scale = bounding_box(mesh).diagonal();
  for (int v = 0; v < out.mesh.num_vertices(); ++v) {
    const SurfacePoint& sp = out.vertex_origin[v];
    ASSERT_GE(sp.face, 0);
    ASSERT_LT(sp.face, mesh.num_faces());
    EXPECT_NEAR(sp.barycentric.sum(), 1.0, 1e-12);
    EXPECT_GE(sp.barycentric.minCoeff(), 0.0);
    const Face& t = mesh.faces[sp.face];
    const Vec3 p = sp.barycentric[0] * mesh.vertices[t[0]] + sp.barycentric[1] * mesh.vertices[t[1]] +
                   sp.barycentric[2] * mesh.vertices[t[2]];
    EXPECT_LT((p - out.mesh.vertices[v]).norm(), 1e-12 * scale);
  }

  // Each input face is tiled by its children; split children meet the quality bound.
  std::vector<double> child_area(mesh.faces.size(), 0.0);
  std::vector<int> children(mesh.faces.size(), 0);
  for (int g = 0; g < out.mesh.num_faces(); ++g) {
    ASSERT_TRUE(g == 0 || out.parent_face[g] >= out.parent_face[g - 1]);
    const Face& t = out.mesh.faces[g];
    child_area[out.parent_face[g]] += triangle_area(out.mesh.vertices[t[0]], out.mesh.vertices[t[1]], out.mesh.vertices[t[2]]);
    ++children[out.parent_face[g]];
  }
  const std::vector<double> parent_area = face_areas(mesh);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    ASSERT_GE(children[f], 1);
    EXPECT_LE(children[f], 3);
    EXPECT_NEAR(child_area[f], parent_area[f], 1e-9 * parent_area[f]);
  }
  for (int g = 0; g < out.mesh.num_faces(); ++g) {
    const int f = out.parent_face[g];
    if (children[f] == 1) {
      EXPECT_EQ(out.mesh.faces[g], mesh.faces[f]);
      continue;
    }
    const Face& t = out.mesh.faces[g];
    const Face& s = mesh.faces[f];
    const double angle = triangle_min_angle(out.mesh.vertices[t[0]], out.mesh.vertices[t[1]], out.mesh.vertices[t[2]]);
    const double parent_angle = triangle_min_angle(mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]);
    EXPECT_GE(angle, std::min(options.min_angle_deg, parent_angle) - 1e-6) << "face " << g << " of parent " << f;
    const double area = triangle_area(out.mesh.vertices[t[0]], out.mesh.vertices[t[1]], out.mesh.vertices[t[2]]);
    EXPECT_GE(area, options.min_area_fraction * parent_area[f] * (1.0 - 1e-9));
  }

  // Junctions: the same vertices with the same charts, no new one.
  EXPECT_EQ(junctions(out.mesh, out.face_chart), junctions(mesh, chart));
  EXPECT_FALSE(out.stats.fell_back);
}

std::vector<int> sphere_two_charts(const Mesh& sphere) {
  // Hemispheres split at z = 0 by a staircase: a square wave of 16 periods and +-1 ring around
  // the equator, plus per-face noise.
  std::vector<int> label(sphere.faces.size());
  const std::vector<Vec3> c = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f) {
    const double step = std::sin(16.0 * std::atan2(c[f].y(), c[f].x())) > 0.0 ? 0.07 : -0.07;
    label[f] = c[f].z() + step + 0.05 * noise(f) > 0.0 ? 1 : 0;
  }
  return connect_charts(sphere, label);
}

// Torus around Z: nu quads around Z, nv quads around the tube; vertex (i, j) = i * nv + j.
Mesh make_torus(double big, double small, int nu, int nv) {
  Mesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2.0 * std::numbers::pi * i / nu, w = 2.0 * std::numbers::pi * j / nv;
      m.vertices.push_back(Vec3((big + small * std::cos(w)) * std::cos(u), (big + small * std::cos(w)) * std::sin(u),
                                small * std::sin(w)));
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// ---- Tests ----------------------------------------------------------------------------------

TEST(BoundarySmoothing, JaggedSphereBoundaryBecomesShorterAndRounder) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 96, 48);
  const std::vector<int> chart = sphere_two_charts(sphere);
  const SmoothedCharts out = smooth_chart_boundaries(sphere, chart);
  expect_valid(sphere, chart, out);

  std::vector<Vec3> before_points, after_points;
  const double before = boundary_length(sphere, chart, &before_points);
  const double after = boundary_length(out.mesh, out.face_chart, &after_points);
  const double circle = 2.0 * std::numbers::pi;
  EXPECT_NEAR(out.stats.boundary_length_before, before, 1e-9 * before);
  EXPECT_NEAR(out.stats.boundary_length_after, after, 1e-9 * after);
  EXPECT_LT(after, 0.6 * before);
  EXPECT_LT(std::abs(after - circle), 0.1 * std::abs(before - circle));
  EXPECT_LT(after, 1.1 * circle);
  auto rms_z = [](const std::vector<Vec3>& pts) {
    double s = 0.0;
    for (const Vec3& p : pts) s += p.z() * p.z();
    return std::sqrt(s / static_cast<double>(pts.size()));
  };
  EXPECT_LT(rms_z(after_points), rms_z(before_points));
  // Chart areas within 3 %.
  const auto area_before = chart_areas(sphere, chart), area_after = chart_areas(out.mesh, out.face_chart);
  for (const auto& [c, a] : area_before) EXPECT_NEAR(area_after.at(c), a, 0.03 * a) << "chart " << c;
  EXPECT_GT(out.stats.faces_split, 0);
  EXPECT_GT(out.stats.vertices_added, 0);
  std::cout << "[sphere] boundary " << before << " -> " << after << " (circle " << circle << "), split "
            << out.stats.faces_split << ", added " << out.stats.vertices_added << ", snapped "
            << out.stats.crossings_snapped << ", rounds " << out.stats.repair_rounds << ", frozen "
            << out.stats.frozen_vertices << ", min angle " << out.stats.min_angle_new_deg << "\n";
}

TEST(BoundarySmoothing, FixedChartKeepsEveryFace) {
  // Three charts on the jagged sphere: chart 0 fixed (an end region), charts 1 and 2 free.
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 96, 48);
  std::vector<int> chart = sphere_two_charts(sphere);
  const auto centroids = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f)
    if (chart[f] == 1 && centroids[f].x() + 0.07 * std::sin(40.0 * centroids[f].y()) > 0.0) chart[f] = 2;
  BoundarySmoothingOptions options;
  options.fixed_charts = {0};
  const SmoothedCharts out = smooth_chart_boundaries(sphere, chart, options);
  expect_valid(sphere, chart, out);
  // Every input face of chart 0 survives whole, in chart 0, and chart 0 gains nothing.
  std::vector<int> pieces(sphere.num_faces(), 0);
  for (int g = 0; g < out.mesh.num_faces(); ++g) {
    const int parent = out.parent_face[g];
    ++pieces[parent];
    EXPECT_EQ(out.face_chart[g] == 0, chart[parent] == 0) << "face " << g;
  }
  for (int f = 0; f < sphere.num_faces(); ++f)
    if (chart[f] == 0) {
      EXPECT_EQ(pieces[f], 1) << "fixed face " << f << " was split";
    }
  const auto area_before = chart_areas(sphere, chart), area_after = chart_areas(out.mesh, out.face_chart);
  EXPECT_NEAR(area_after.at(0), area_before.at(0), 1e-12 * area_before.at(0));
  // The free boundary between charts 1 and 2 was still smoothed.
  EXPECT_GT(out.stats.faces_split, 0);
}

TEST(BoundarySmoothing, BoxFaceChartsOnCreasesAreUnchanged) {
  const Mesh box = test::make_subdivided_box(Vec3(-1, -2, -3), Vec3(2, 1, 1), 6);
  std::vector<int> chart(box.faces.size());
  const std::vector<Vec3> n = face_normals(box);
  for (int f = 0; f < box.num_faces(); ++f) {
    int axis = 0;
    n[f].cwiseAbs().maxCoeff(&axis);
    chart[f] = 2 * axis + (n[f][axis] > 0 ? 1 : 0);
  }
  const SmoothedCharts out = smooth_chart_boundaries(box, chart);
  expect_valid(box, chart, out);
  EXPECT_EQ(out.mesh.faces, box.faces);
  EXPECT_EQ(out.mesh.vertices, box.vertices);
  EXPECT_EQ(out.face_chart, chart);
  EXPECT_EQ(out.stats.faces_split, 0);
  EXPECT_EQ(out.stats.junction_vertices, 8);
  EXPECT_GT(out.stats.crease_vertices, 0);
}

TEST(BoundarySmoothing, JaggedBoundaryAcrossBoxCreasesStaysOnTheSurface) {
  const Mesh box = test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 16);
  std::vector<int> label(box.faces.size());
  const std::vector<Vec3> c = face_centroids(box);
  for (int f = 0; f < box.num_faces(); ++f) label[f] = c[f].z() + 0.15 * noise(f, 7) > 0.1 ? 1 : 0;
  const std::vector<int> chart = connect_charts(box, label);
  const SmoothedCharts out = smooth_chart_boundaries(box, chart);
  expect_valid(box, chart, out);
  EXPECT_LT(out.stats.boundary_length_after, 0.9 * out.stats.boundary_length_before);
  for (const Vec3& p : out.mesh.vertices) EXPECT_NEAR(p.cwiseAbs().maxCoeff(), 1.0, 1e-12);
}

TEST(BoundarySmoothing, ThreeChartsKeepTheirJunctions) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 90, 45);
  std::vector<int> label(sphere.faces.size());
  const std::vector<Vec3> c = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f) {
    const double phi = std::atan2(c[f].y(), c[f].x()) + std::numbers::pi + 0.12 * noise(f, 3);
    label[f] = static_cast<int>(std::floor(phi / (2.0 * std::numbers::pi / 3.0)) + 3) % 3;
  }
  const std::vector<int> chart = connect_charts(sphere, label);
  const auto before = junctions(sphere, chart);
  ASSERT_EQ(before.size(), 2u);  // the poles
  const SmoothedCharts out = smooth_chart_boundaries(sphere, chart);
  expect_valid(sphere, chart, out);
  for (const auto& [v, charts] : before) EXPECT_EQ(charts.size(), 3u) << "vertex " << v;
  EXPECT_LT(out.stats.boundary_length_after, 0.9 * out.stats.boundary_length_before);
}

TEST(BoundarySmoothing, ChartWithTwoBoundaryLoopsKeepsItsHole) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 80, 40);
  std::vector<int> label(sphere.faces.size());
  const std::vector<Vec3> c = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f) {
    const double z = c[f].z() + 0.1 * noise(f, 11);
    label[f] = z > 0.3 ? 0 : (z < -0.3 ? 2 : 1);  // caps 0 and 2, band 1 with two loops
  }
  const std::vector<int> chart = connect_charts(sphere, label);
  const SmoothedCharts out = smooth_chart_boundaries(sphere, chart);
  expect_valid(sphere, chart, out);
  EXPECT_LT(out.stats.boundary_length_after, 0.85 * out.stats.boundary_length_before);
  // The band still separates the caps: no edge between charts 0 and 2.
  const std::vector<std::array<int, 3>> adj = face_adjacency(out.mesh);
  for (int f = 0; f < out.mesh.num_faces(); ++f)
    for (int g : adj[f]) EXPECT_FALSE(out.face_chart[f] == 0 && out.face_chart[g] == 2);
}

// Chart changes (boundary half-edges) around vertex v.
int boundary_half_edges_at(const Mesh& mesh, const std::vector<int>& chart, int v) {
  const auto adj = face_adjacency(mesh);
  int count = 0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int i = 0; i < 3; ++i) {
      const int a = mesh.faces[f][i], b = mesh.faces[f][(i + 1) % 3];
      if ((a == v || b == v) && chart[f] != chart[adj[f][i]]) ++count;
    }
  return count;
}

TEST(BoundarySmoothing, BoundaryLoopTouchingItselfOnATorusStaysTouching) {
  // Chart 1 is an hourglass band around the tube, |du| < |dv| around the grid vertex (i0, j0)
  // (jagged by noise away from it), chart 0 the rest. The band's boundary touches itself at
  // (i0, j0): charts 1, 0, 1, 0 around it, both charts edge-connected (possible on a torus only).
  const int nu = 64, nv = 32, i0 = 16, j0 = 16;
  const Mesh torus = make_torus(2.0, 0.7, nu, nv);
  std::vector<int> label(torus.faces.size(), 0);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      for (int k = 0; k < 2; ++k) {
        const int f = 2 * (i * nv + j) + k;
        double du = i + (k == 0 ? 2.0 / 3.0 : 1.0 / 3.0) - i0;
        const double dv = j + (k == 0 ? 1.0 / 3.0 : 2.0 / 3.0) - j0;
        if (du > nu / 2.0) du -= nu;
        if (du < -nu / 2.0) du += nu;
        const double fade = std::clamp((std::hypot(du, dv) - 2.0) / 3.0, 0.0, 1.0);
        label[f] = std::abs(du) + 0.8 * fade * noise(f, 9) < std::abs(dv) ? 1 : 0;
      }
  const std::vector<int> chart = connect_charts(torus, label);
  const int touch = i0 * nv + j0;
  ASSERT_EQ(boundary_half_edges_at(torus, chart, touch), 8);  // 4 boundary edges, both sides
  ASSERT_EQ(chart_component_counts(torus, chart), (std::map<int, int>{{0, 1}, {1, 1}}));
  const SmoothedCharts out = smooth_chart_boundaries(torus, chart);
  expect_valid(torus, chart, out);
  EXPECT_GE(out.stats.junction_vertices, 1);
  EXPECT_LT(out.stats.boundary_length_after, 0.9 * out.stats.boundary_length_before);
  EXPECT_EQ(boundary_half_edges_at(out.mesh, out.face_chart, touch), 8);
}

TEST(BoundarySmoothing, NarrowChartIsKeptByTheRepair) {
  // A band one face row wide just above the equator: narrower than the smoothing radius, so the
  // diffused scores alone would erase it; the repair freezes it back.
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 64, 32);
  std::vector<int> chart(sphere.faces.size());
  const std::vector<Vec3> c = face_centroids(sphere);
  for (int f = 0; f < sphere.num_faces(); ++f) chart[f] = c[f].z() > 0.0 && c[f].z() < 0.09 ? 1 : (c[f].z() > 0 ? 0 : 2);
  ASSERT_EQ(chart_component_counts(sphere, chart), (std::map<int, int>{{0, 1}, {1, 1}, {2, 1}}));
  const SmoothedCharts out = smooth_chart_boundaries(sphere, chart);
  expect_valid(sphere, chart, out);
  EXPECT_GE(out.stats.repair_rounds, 1);
  EXPECT_GT(out.stats.frozen_vertices, 0);

  BoundarySmoothingOptions no_repair;
  no_repair.max_repair_rounds = 0;
  const SmoothedCharts same = smooth_chart_boundaries(sphere, chart, no_repair);
  EXPECT_TRUE(same.stats.fell_back);
  EXPECT_EQ(same.mesh.faces, sphere.faces);
  EXPECT_EQ(same.face_chart, chart);
}

TEST(BoundarySmoothing, QualityBoundHoldsWithoutSnapThreshold) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 96, 48);
  const std::vector<int> chart = sphere_two_charts(sphere);
  for (double angle : {0.0, 10.0, 20.0}) {
    BoundarySmoothingOptions options;
    options.snap_threshold = 0.0;  // only the quality bound snaps
    options.min_angle_deg = angle;
    const SmoothedCharts out = smooth_chart_boundaries(sphere, chart, options);
    expect_valid(sphere, chart, out, options);
  }
}

// Noisy Voronoi charts around `count` seed faces (by centroid distance plus per-face noise).
std::vector<int> voronoi_charts(const Mesh& mesh, int count, int salt, double noise_fraction) {
  const std::vector<Vec3> c = face_centroids(mesh);
  const double diagonal = bounding_box(mesh).diagonal();
  std::vector<Vec3> seeds;
  for (int i = 0; i < count; ++i)
    seeds.push_back(c[static_cast<std::size_t>((noise(i, salt) + 1.0) * 0.5 * (mesh.num_faces() - 1))]);
  std::vector<int> label(mesh.faces.size(), 0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const double d = (c[f] - seeds[i]).norm() + noise_fraction * diagonal * noise(f, salt * 31 + i);
      if (d < best) {
        best = d;
        label[f] = i;
      }
    }
  }
  return connect_charts(mesh, label);
}

TEST(BoundarySmoothing, RandomChartsAndOptionsKeepEveryGuarantee) {
  const std::vector<Mesh> shapes = {test::make_sphere(Vec3::Zero(), 1.0, 64, 32),
                                    test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 2, 1), 10),
                                    test::make_cylinder(Vec3::Zero(), Vec3(1, 0, 0), 1.0, 3.0, 48, 24),
                                    make_torus(2.0, 0.7, 48, 24)};
  for (std::size_t s = 0; s < shapes.size(); ++s)
    for (int trial = 0; trial < 4; ++trial) {
      const int salt = static_cast<int>(s) * 10 + trial + 1;
      const std::vector<int> chart = voronoi_charts(shapes[s], 3 + 2 * trial, salt, 0.01 + 0.01 * trial);
      BoundarySmoothingOptions options;
      options.iterations = 3 + 7 * trial;
      options.step = 0.4 + 0.2 * trial;
      options.snap_threshold = 0.05 * trial;
      options.min_angle_deg = 5.0 * trial;
      SCOPED_TRACE("shape " + std::to_string(s) + " trial " + std::to_string(trial));
      const SmoothedCharts out = smooth_chart_boundaries(shapes[s], chart, options);
      expect_valid(shapes[s], chart, out, options);
      EXPECT_LT(out.stats.boundary_length_after, out.stats.boundary_length_before);
    }
}

TEST(BoundarySmoothing, IsDeterministic) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 96, 48);
  const std::vector<int> chart = sphere_two_charts(sphere);
  const SmoothedCharts a = smooth_chart_boundaries(sphere, chart);
  const SmoothedCharts b = smooth_chart_boundaries(sphere, chart);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.faces, b.mesh.faces);
  EXPECT_EQ(a.face_chart, b.face_chart);
  EXPECT_EQ(a.parent_face, b.parent_face);
  ASSERT_EQ(a.vertex_origin.size(), b.vertex_origin.size());
  for (std::size_t v = 0; v < a.vertex_origin.size(); ++v) {
    EXPECT_EQ(a.vertex_origin[v].face, b.vertex_origin[v].face);
    EXPECT_EQ(a.vertex_origin[v].barycentric, b.vertex_origin[v].barycentric);
  }
}

TEST(BoundarySmoothing, TrivialCasesReturnTheInput) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 32, 16);
  const std::vector<int> one(sphere.faces.size(), 4);
  const SmoothedCharts single = smooth_chart_boundaries(sphere, one);
  EXPECT_EQ(single.mesh.faces, sphere.faces);
  EXPECT_EQ(single.face_chart, one);

  const std::vector<int> chart = sphere_two_charts(sphere);
  BoundarySmoothingOptions off;
  off.iterations = 0;
  const SmoothedCharts same = smooth_chart_boundaries(sphere, chart, off);
  EXPECT_EQ(same.mesh.faces, sphere.faces);
  EXPECT_EQ(same.face_chart, chart);
  EXPECT_EQ(same.stats.boundary_length_after, same.stats.boundary_length_before);
  // Chart ids are the caller's, not dense indices.
  std::vector<int> sparse_ids = chart;
  for (int& c : sparse_ids) c = c * 10 + 3;
  const SmoothedCharts ids = smooth_chart_boundaries(sphere, sparse_ids);
  EXPECT_EQ(std::set<int>(ids.face_chart.begin(), ids.face_chart.end()), (std::set<int>{3, 13}));
  EXPECT_EQ(ids.stats.chart_ids, (std::vector<int>{3, 13}));
}

TEST(BoundarySmoothing, RejectsBadInput) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 16, 8);
  const std::vector<int> chart(sphere.faces.size(), 0);
  EXPECT_THROW((void)smooth_chart_boundaries(sphere, std::vector<int>(3, 0)), InputError);
  std::vector<int> negative = chart;
  negative[2] = -1;
  EXPECT_THROW((void)smooth_chart_boundaries(sphere, negative), InputError);
  Mesh open = sphere;
  open.faces.pop_back();
  EXPECT_THROW((void)smooth_chart_boundaries(open, std::vector<int>(open.faces.size(), 0)), InputError);
  auto bad = [&](auto edit) {
    BoundarySmoothingOptions o;
    edit(o);
    EXPECT_THROW((void)smooth_chart_boundaries(sphere, chart, o), InputError);
  };
  bad([](BoundarySmoothingOptions& o) { o.iterations = -1; });
  bad([](BoundarySmoothingOptions& o) { o.step = 0.0; });
  bad([](BoundarySmoothingOptions& o) { o.step = 1.5; });
  bad([](BoundarySmoothingOptions& o) { o.snap_threshold = 0.5; });
  bad([](BoundarySmoothingOptions& o) { o.min_angle_deg = 60.0; });
  bad([](BoundarySmoothingOptions& o) { o.min_area_fraction = -0.1; });
  bad([](BoundarySmoothingOptions& o) { o.crease_angle_deg = 0.0; });
  bad([](BoundarySmoothingOptions& o) { o.max_repair_rounds = -1; });
}

// Kitten with a labelling made here: the dominant axis of each face normal after Taubin
// smoothing (6 labels), largest component per label.
TEST(BoundarySmoothing, KittenRun) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  Mesh kitten = read_mesh(test::shared_models_dir() / "kitten.obj");
  std::vector<std::string> warnings;
  validate_solid(kitten, "kitten.obj", ValidationOptions{}, warnings);
  const Mesh smooth = taubin_smooth(kitten, PrefilterOptions{});
  std::vector<int> label(smooth.faces.size());
  const std::vector<Vec3> n = face_normals(smooth);
  for (int f = 0; f < smooth.num_faces(); ++f) {
    int axis = 0;
    n[f].cwiseAbs().maxCoeff(&axis);
    label[f] = 2 * axis + (n[f][axis] > 0 ? 1 : 0);
  }
  const std::vector<int> chart = connect_charts(smooth, label);
  const SmoothedCharts out = smooth_chart_boundaries(smooth, chart);
  expect_valid(smooth, chart, out);
  const BoundarySmoothingStats& s = out.stats;
  EXPECT_LT(s.boundary_length_after, s.boundary_length_before);
  std::cout << "[kitten] faces " << smooth.num_faces() << " -> " << out.mesh.num_faces() << ", charts "
            << s.chart_ids.size() << ", boundary " << s.boundary_length_before << " -> " << s.boundary_length_after
            << ", split " << s.faces_split << ", relabelled " << s.faces_relabelled << ", added " << s.vertices_added
            << ", snapped " << s.crossings_snapped << ", junctions " << s.junction_vertices << ", crease "
            << s.crease_vertices << ", rounds " << s.repair_rounds << ", frozen " << s.frozen_vertices
            << ", min angle " << s.min_angle_new_deg << ", " << s.seconds << " s\n";
  for (std::size_t k = 0; k < s.chart_ids.size(); ++k)
    std::cout << "  chart " << s.chart_ids[k] << ": area " << s.chart_area_before[k] << " -> " << s.chart_area_after[k]
              << "\n";
}

}  // namespace
}  // namespace rotomill
