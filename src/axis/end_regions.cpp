// SPDX-License-Identifier: GPL-3.0-or-later
// Top and bottom region growth (paper 3.2.1) with occlusion, testing only the faces reached.
#include "rotomill/axis.h"
#include "rotomill/mesh.h"

#include <algorithm>
#include <queue>

namespace rotomill {
namespace {

// Grows from the extreme visible face along d through edge-adjacent faces for which `visible`
// answers true. `visible(batch, flags)` tests a batch of front-facing faces at once (so the lazy
// path can fill ray packets). Returns the sorted region.
template <class TestBatch>
std::vector<int> grow_one(const std::vector<std::array<int, 3>>& adjacency, const VisibilityScene& scene,
                          const Vec3& d, const VisibilityOptions& options, TestBatch test_batch) {
  const auto& centroids = scene.centroids();
  const auto& normals = scene.normals();
  const int num = scene.num_faces();
  const double facing = facing_threshold(options);

  // Seeds: the 16 front-facing faces furthest along d (a visible one among them starts the region).
  constexpr int kSeedCount = 16;
  std::vector<std::pair<double, int>> best;  // (height, face), kept sorted descending
  best.reserve(kSeedCount + 1);
  for (int f = 0; f < num; ++f) {
    if (!(normals[f].dot(d) > facing)) continue;
    const double h = centroids[f].dot(d);
    if (static_cast<int>(best.size()) == kSeedCount && h <= best.back().first) continue;
    auto pos = std::lower_bound(best.begin(), best.end(), std::make_pair(h, f),
                                [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    best.insert(pos, {h, f});
    if (static_cast<int>(best.size()) > kSeedCount) best.pop_back();
  }
  std::vector<int> batch;
  std::vector<std::uint8_t> flags;
  for (const auto& [h, f] : best) batch.push_back(f);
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
  std::sort(region.begin(), region.end());
  return region;
}

}  // namespace

EndRegions grow_end_regions(const Mesh& /*mesh*/, const std::vector<std::array<int, 3>>& adjacency,
                            const VisibilityScene& scene, const Vec3& d, const VisibilityOptions& options) {
  EndRegions regions;
  for (int side = 0; side < 2; ++side) {
    const Vec3 dir = side == 0 ? Vec3(d) : Vec3(-d);
    auto test = [&](const std::vector<int>& batch, std::vector<std::uint8_t>& flags) {
      scene.unoccluded(dir, batch, options, flags);
    };
    (side == 0 ? regions.top : regions.bottom) = grow_one(adjacency, scene, dir, options, test);
  }
  return regions;
}

EndRegions grow_end_regions(const Mesh& /*mesh*/, const std::vector<std::array<int, 3>>& adjacency,
                            const VisibilityScene& scene, const Vec3& d, const FaceBitset& visible_plus,
                            const FaceBitset& visible_minus, const VisibilityOptions& options) {
  EndRegions regions;
  for (int side = 0; side < 2; ++side) {
    const Vec3 dir = side == 0 ? Vec3(d) : Vec3(-d);
    const FaceBitset& visible = side == 0 ? visible_plus : visible_minus;
    auto test = [&](const std::vector<int>& batch, std::vector<std::uint8_t>& flags) {
      flags.resize(batch.size());
      for (std::size_t i = 0; i < batch.size(); ++i) flags[i] = visible.test(batch[i]) ? 1 : 0;
    };
    (side == 0 ? regions.top : regions.bottom) = grow_one(adjacency, scene, dir, options, test);
  }
  return regions;
}

AxisScore score_axis(const std::vector<Vec3>& normals, const std::vector<double>& areas, const Vec3& d,
                     const EndRegions& regions) {
  AxisScore score;
  std::vector<std::uint8_t> in_end(normals.size(), 0);
  for (int f : regions.top) {
    score.top += areas[f] * normals[f].dot(d);
    in_end[f] = 1;
  }
  for (int f : regions.bottom) {
    score.bottom += areas[f] * -normals[f].dot(d);
    in_end[f] = 1;
  }
  for (std::size_t f = 0; f < normals.size(); ++f)
    if (!in_end[f]) score.side += areas[f] * (1.0 - std::abs(normals[f].dot(d)));
  return score;
}

}  // namespace rotomill
