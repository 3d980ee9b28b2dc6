// SPDX-License-Identifier: GPL-3.0-or-later
// Top and bottom region growth (paper 3.2.1) with occlusion, testing only the faces reached.
#include "rotomill/axis.h"
#include "rotomill/mesh.h"
#include "rotomill/placement.h"

#include <algorithm>
#include <queue>

namespace rotomill {
namespace {

// The faces from which a region along d may start: front-facing faces around the convex-hull
// vertices furthest along d (the extremity of the model), highest centroid first. Falls back to a
// scan of all faces when none of those faces towards d.
std::vector<int> seed_candidates(const RegionGrowthContext& context, const VisibilityScene& scene, const Vec3& d,
                                 double facing) {
  const auto& centroids = scene.centroids();
  const auto& normals = scene.normals();
  constexpr int kExtremeVertices = 4;
  constexpr std::size_t kSeedCount = 16;
  std::vector<std::pair<double, int>> top_vertices;  // (height, slot in hull list)
  for (std::size_t k = 0; k < context.hull_vertices.size(); ++k)
    top_vertices.push_back({context.hull_positions[k].dot(d), static_cast<int>(k)});
  const int keep = std::min<int>(kExtremeVertices, static_cast<int>(top_vertices.size()));
  std::partial_sort(top_vertices.begin(), top_vertices.begin() + keep, top_vertices.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  std::vector<std::pair<double, int>> faces;  // (height, face)
  for (int k = 0; k < keep; ++k)
    for (int f : context.hull_vertex_faces[top_vertices[k].second])
      if (normals[f].dot(d) > facing) faces.push_back({centroids[f].dot(d), f});
  if (faces.empty())
    for (int f = 0; f < scene.num_faces(); ++f)
      if (normals[f].dot(d) > facing) faces.push_back({centroids[f].dot(d), f});
  std::sort(faces.begin(), faces.end(),
            [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  if (faces.size() > kSeedCount) faces.resize(kSeedCount);
  std::vector<int> out;
  for (const auto& [h, f] : faces) out.push_back(f);
  return out;
}

// Grows one region from the extremity along d. `test_batch(batch, flags)` tells which faces of a
// batch of front-facing faces are visible from d (so the lazy path can fill ray packets).
// Returns the region in growth order.
template <class TestBatch>
std::vector<int> grow_one(const RegionGrowthContext& context, const VisibilityScene& scene, const Vec3& d,
                          double min_cos, const VisibilityOptions& options, TestBatch test_batch) {
  const auto& adjacency = context.adjacency;
  const auto& centroids = scene.centroids();
  const auto& normals = scene.normals();
  const int num = scene.num_faces();
  // A face counts when n.d reaches the alignment threshold; the tiny floor keeps faces parallel to
  // d (n.d ~ 1e-17 by rounding) out even with min_cos = 0.
  const double facing = std::max({facing_threshold(options), min_cos, 1e-9});

  std::vector<int> batch = seed_candidates(context, scene, d, facing);
  std::vector<std::uint8_t> flags;
  test_batch(batch, flags);
  int seed = -1;
  for (std::size_t i = 0; i < batch.size(); ++i)
    if (flags[i]) {
      seed = batch[i];
      break;
    }
  if (seed < 0) return {};

  // Growth by decreasing height (a priority flood from the seed): the region takes the highest
  // face on its border while that face is visible, and stops at the first border face that is
  // not. The result is the connected part, around the extreme, of a slab {h > level} in which
  // every face is visible from d: a height field over the plane orthogonal to d, as close to the
  // extremity as possible (paper 3.2.1: grow until the first face that cannot be milled from d).
  // Unlike a global level set it is not stopped by unrelated parts of the model at that height.
  // Visibility of a face from d does not depend on the growth order, so verdicts can be computed
  // ahead: a face that needs one is tested in a packet together with up to 15 other border faces
  // still waiting (most of which the growth reaches soon). The growth itself stays sequential.
  // Per-thread scratch, reset through `touched` so that a call costs O(region), not O(#F).
  static thread_local std::vector<std::int8_t> verdict;  // -1 not tested, 0 not visible, 1 visible
  static thread_local std::vector<std::uint8_t> queued;
  static thread_local std::vector<int> touched;
  if (static_cast<int>(verdict.size()) != num) {
    verdict.assign(num, -1);
    queued.assign(num, 0);
  }
  touched.clear();
  touched.push_back(seed);
  std::vector<int> waiting;  // facing border faces not tested yet, in push order
  std::vector<int> region;
  using Entry = std::pair<double, int>;  // (height, -face): highest first, then lowest face id
  std::priority_queue<Entry> border;
  border.push({centroids[seed].dot(d), -seed});
  queued[seed] = 1;
  verdict[seed] = 1;
  constexpr std::size_t kPacket = 16;
  while (!border.empty()) {
    const int f = -border.top().second;
    border.pop();
    if (verdict[f] < 0) {
      batch.assign(1, f);
      while (!waiting.empty() && batch.size() < kPacket) {
        const int g = waiting.back();
        waiting.pop_back();
        if (verdict[g] < 0 && g != f) batch.push_back(g);
      }
      test_batch(batch, flags);
      for (std::size_t i = 0; i < batch.size(); ++i) verdict[batch[i]] = flags[i] ? 1 : 0;
    }
    if (verdict[f] == 0) break;
    region.push_back(f);
    for (int g : adjacency[f])
      if (g >= 0 && !queued[g]) {
        queued[g] = 1;
        touched.push_back(g);
        if (normals[g].dot(d) > facing) waiting.push_back(g);
        else verdict[g] = 0;
        border.push({centroids[g].dot(d), -g});
      }
  }
  for (int f : touched) {
    verdict[f] = -1;
    queued[f] = 0;
  }
  return region;
}

}  // namespace

RegionGrowthContext make_region_growth_context(const Mesh& mesh) {
  RegionGrowthContext context;
  context.adjacency = face_adjacency(mesh);
  context.hull_vertices = convex_hull_vertex_indices(mesh.vertices);
  std::vector<int> slot(mesh.vertices.size(), -1);
  for (std::size_t k = 0; k < context.hull_vertices.size(); ++k) {
    slot[context.hull_vertices[k]] = static_cast<int>(k);
    context.hull_positions.push_back(mesh.vertices[context.hull_vertices[k]]);
  }
  context.hull_vertex_faces.resize(context.hull_vertices.size());
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int v : mesh.faces[f])
      if (slot[v] >= 0) context.hull_vertex_faces[slot[v]].push_back(f);
  return context;
}

namespace {

EndRegions sorted(EndRegions regions) {
  std::sort(regions.top.begin(), regions.top.end());
  std::sort(regions.bottom.begin(), regions.bottom.end());
  return regions;
}

}  // namespace

EndRegions grow_end_regions_unsorted(const RegionGrowthContext& context, const VisibilityScene& scene, const Vec3& d,
                                     double min_cos, const VisibilityOptions& options) {
  EndRegions regions;
  for (int side = 0; side < 2; ++side) {
    const Vec3 dir = side == 0 ? Vec3(d) : Vec3(-d);
    auto test = [&](const std::vector<int>& batch, std::vector<std::uint8_t>& flags) {
      scene.unoccluded(dir, batch, options, flags);
    };
    (side == 0 ? regions.top : regions.bottom) = grow_one(context, scene, dir, min_cos, options, test);
  }
  return regions;
}

EndRegions grow_end_regions(const RegionGrowthContext& context, const VisibilityScene& scene, const Vec3& d,
                            double min_cos, const VisibilityOptions& options) {
  return sorted(grow_end_regions_unsorted(context, scene, d, min_cos, options));
}

EndRegions grow_end_regions_unsorted(const RegionGrowthContext& context, const VisibilityScene& scene, const Vec3& d,
                                     const FaceBitset& visible_plus, const FaceBitset& visible_minus,
                                     double min_cos, const VisibilityOptions& options) {
  EndRegions regions;
  for (int side = 0; side < 2; ++side) {
    const Vec3 dir = side == 0 ? Vec3(d) : Vec3(-d);
    const FaceBitset& visible = side == 0 ? visible_plus : visible_minus;
    auto test = [&](const std::vector<int>& batch, std::vector<std::uint8_t>& flags) {
      flags.resize(batch.size());
      for (std::size_t i = 0; i < batch.size(); ++i) flags[i] = visible.test(batch[i]) ? 1 : 0;
    };
    (side == 0 ? regions.top : regions.bottom) = grow_one(context, scene, dir, min_cos, options, test);
  }
  return regions;
}

AxisScore score_axis(const std::vector<Vec3>& normals, const std::vector<double>& areas, const Vec3& d,
                     const EndRegions& regions) {
  // Side term over all faces, then the end faces' side contributions swapped for their end terms.
  AxisScore score;
  for (std::size_t f = 0; f < normals.size(); ++f) score.side += areas[f] * (1.0 - std::abs(normals[f].dot(d)));
  for (int f : regions.top) {
    const double c = normals[f].dot(d);
    score.top += areas[f] * c;
    score.side -= areas[f] * (1.0 - std::abs(c));
  }
  for (int f : regions.bottom) {
    const double c = normals[f].dot(d);
    score.bottom += areas[f] * -c;
    score.side -= areas[f] * (1.0 - std::abs(c));
  }
  return score;
}

}  // namespace rotomill
