// SPDX-License-Identifier: GPL-3.0-or-later
// Rotation-axis search (paper 3.2.2): argmax over Fibonacci candidates of eqs. 2-3.
//
// Speed: the side term needs no rays, and the end regions are grown lazily, ray-testing only the
// faces that the growth reaches (a few percent of the mesh), in packets. Each candidate gives the
// same regions as full visibility would, so the result equals the brute force exactly.
#include "rotomill/axis.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace rotomill {

double end_min_cos(const AxisOptions& options) { return std::sin(options.end_min_angle_deg * std::numbers::pi / 180.0); }

std::vector<Vec3> fibonacci_hemisphere(int count) {
  std::vector<Vec3> directions;
  directions.reserve(std::max(count, 0));
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (i + 0.5) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    directions.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return directions;
}

namespace {

// Scores the candidates with `regions_of(d)` in parallel (coarse to fine unless stride is 1) and
// picks the best deterministically: results never depend on the thread count.
template <class RegionsOf>
AxisResult run_search(const Mesh& mesh, const VisibilityScene* scene, const AxisOptions& options,
                      const AxisFitTest& fits, Progress* progress, RegionsOf regions_of) {
  if (options.candidates <= 0) throw InputError("--axis-candidates must be positive");
  const std::vector<Vec3> directions = fibonacci_hemisphere(options.candidates);
  const std::vector<Vec3> normals = face_normals(mesh);
  const std::vector<double> areas = face_areas(mesh);
  const int num = static_cast<int>(directions.size());
  const int stride = std::max(1, options.coarse_stride);

  std::vector<std::optional<AxisCandidate>> scored(num);
  std::vector<std::uint8_t> evaluated(num, 0);
  std::vector<std::uint8_t> fit(num, 1);
  auto score_of = [&](const Vec3& d) {
    const EndRegions regions = regions_of(d);
    AxisCandidate c;
    c.direction = d;
    c.score = score_axis(normals, areas, d, regions);
    c.top_faces = static_cast<int>(regions.top.size());
    c.bottom_faces = static_cast<int>(regions.bottom.size());
    return c;
  };
  auto evaluate = [&](const std::vector<int>& indices) {
    tbb::parallel_for(std::size_t{0}, indices.size(), [&](std::size_t k) {
      const int i = indices[k];
      const Vec3& d = directions[i];
      if (progress) progress->advance();
      if (fits && !fits(d)) {
        fit[i] = 0;
        return;
      }
      scored[i] = score_of(d);
    });
    for (int i : indices) evaluated[i] = 1;
  };
  auto ranked = [&]() {
    std::vector<int> order;
    for (int i = 0; i < num; ++i)
      if (scored[i]) order.push_back(i);
    // Best score first; equal scores keep the lower candidate index (stable sort).
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return scored[a]->score.total() > scored[b]->score.total(); });
    return order;
  };

  std::vector<int> coarse;
  for (int i = 0; i < num; i += stride) coarse.push_back(i);
  if (progress) progress->start_bar(stride == 1 ? num : static_cast<long>(coarse.size()) * 2);
  evaluate(coarse);
  if (stride > 1) {
    // Refine around the best coarse candidates. Spacing of n points on the hemisphere (area 2 pi):
    // about sqrt(2 pi / n) radians.
    const double spacing = std::sqrt(2.0 * std::numbers::pi / static_cast<double>(coarse.size()));
    const double cos_radius = std::cos(std::min(std::numbers::pi / 2, options.refine_radius * spacing));
    const std::vector<int> order = ranked();
    std::vector<int> refine;
    for (int i = 0; i < num; ++i) {
      if (evaluated[i]) continue;
      for (int k = 0; k < std::min<int>(options.refine_seeds, static_cast<int>(order.size())); ++k)
        // Axes are lines: d and -d are the same axis (top and bottom swap).
        if (std::abs(directions[i].dot(directions[order[k]])) >= cos_radius) {
          refine.push_back(i);
          break;
        }
    }
    evaluate(refine);
  }

  AxisResult result;
  const std::vector<int> order = ranked();
  for (int i = 0; i < num; ++i)
    if (evaluated[i] && !fit[i]) ++result.rejected_by_fit;
  result.evaluated = static_cast<int>(order.size());
  if (order.empty()) throw InfeasibleError("no rotation axis candidate lets the model fit the stock");
  for (int k = 0; k < std::min<int>(options.report_count, static_cast<int>(order.size())); ++k)
    result.ranking.push_back(*scored[order[k]]);
  result.best_candidate = *scored[order.front()];
  result.best = result.best_candidate;
  if (options.visibility_rerank > 0 && scene) {
    // Diverse seeds: best scores first, each at least the separation away from those taken.
    const double cos_separation = std::cos(options.rerank_separation_deg * std::numbers::pi / 180.0);
    std::vector<AxisCandidate> seeds;
    for (int i : order) {
      if (static_cast<int>(seeds.size()) >= options.visibility_rerank) break;
      const Vec3& d = scored[i]->direction;
      bool far = true;
      for (const AxisCandidate& s : seeds) far = far && std::abs(s.direction.dot(d)) < cos_separation;
      if (far) seeds.push_back(*scored[i]);
    }
    // Faces in a Morton order of their centroids, so that consecutive rays stay coherent.
    const std::vector<int> spatial = morton_order(face_centroids(mesh), bounding_box(mesh));
    tbb::parallel_for(std::size_t{0}, seeds.size(), [&](std::size_t s) {
      AxisCandidate& c = seeds[s];
      const Vec3 d = c.direction;
      const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
      const EndRegions regions = regions_of(d);
      std::vector<std::uint8_t> in_end(normals.size(), 0);
      for (int f : regions.top) in_end[f] = 1;
      for (int f : regions.bottom) in_end[f] = 1;
      // Which side faces some direction around the axis sees: each direction ray-tests only the
      // faces facing it that no direction before it saw (the same set as testing all of them).
      std::vector<int> unseen_faces;
      for (int f : spatial)
        if (!in_end[f]) unseen_faces.push_back(f);
      std::vector<int> still;
      std::vector<std::uint8_t> seen;
      for (int k = 0; k < options.rerank_side_directions && !unseen_faces.empty(); ++k) {
        const double a = 2.0 * std::numbers::pi * k / options.rerank_side_directions;
        const Vec3 around = std::cos(a) * u + std::sin(a) * v;
        scene->visible_among(around, unseen_faces, options.visibility, seen);
        still.clear();
        for (std::size_t i = 0; i < unseen_faces.size(); ++i)
          if (!seen[i]) still.push_back(unseen_faces[i]);
        unseen_faces.swap(still);
      }
      std::sort(unseen_faces.begin(), unseen_faces.end());  // sums in face order, as before
      double unseen = 0.0, lost = 0.0;
      for (int f : unseen_faces) {
        unseen += areas[f];
        lost += areas[f] * (1.0 - std::abs(normals[f].dot(d)));
      }
      c.unseen_area = unseen;
      // An unseen face cannot be milled at all: it loses its side credit and costs its area again.
      c.adjusted_score = c.score.total() - lost - options.unseen_penalty * unseen;
    });
    std::stable_sort(seeds.begin(), seeds.end(),
                     [](const AxisCandidate& a, const AxisCandidate& b) { return a.adjusted_score > b.adjusted_score; });
    result.best = seeds.front();
    result.ranking.assign(seeds.begin(), seeds.begin() + std::min<int>(options.report_count, static_cast<int>(seeds.size())));
  }
  if (options.polish) {
    // Pattern search off the candidate grid (the paper's "continuous methods" remark, 3.2.2):
    // 8 directions around the current axis at a step of half the candidate spacing, moving to the
    // best strict improvement, halving the step otherwise. Recovers exact alignments (a cylinder's
    // axis) that no sample hits; candidates whose model does not fit are skipped.
    const double spacing = std::sqrt(2.0 * std::numbers::pi / static_cast<double>(num));
    double step = 0.5 * spacing;
    const double min_step = options.polish_min_step_deg * std::numbers::pi / 180.0;
    for (int iteration = 0; iteration < options.polish_max_steps && step > min_step; ++iteration) {
      const Vec3 d = result.best.direction;
      const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
      std::vector<std::optional<AxisCandidate>> around(8);
      tbb::parallel_for(0, 8, [&](int k) {
        const double a = k * std::numbers::pi / 4.0;
        Vec3 e = (d + std::tan(step) * (std::cos(a) * u + std::sin(a) * v)).normalized();
        if (e.z() < 0.0) e = -e;  // same axis; keep the hemisphere convention
        if (fits && !fits(e)) return;
        around[k] = score_of(e);
      });
      int pick = -1;
      for (int k = 0; k < 8; ++k)
        if (around[k] && around[k]->score.total() > (pick < 0 ? result.best.score.total() : around[pick]->score.total()))
          pick = k;
      if (pick >= 0) result.best = *around[pick];
      else step *= 0.5;
    }
  }
  result.regions = regions_of(result.best.direction);
  std::sort(result.regions.top.begin(), result.regions.top.end());
  std::sort(result.regions.bottom.begin(), result.regions.bottom.end());
  return result;
}

}  // namespace

AxisResult search_rotation_axis(const Mesh& mesh, const VisibilityScene& scene, const AxisOptions& options,
                                const AxisFitTest& fits, Progress* progress) {
  const RegionGrowthContext context = make_region_growth_context(mesh);
  return run_search(mesh, &scene, options, fits, progress, [&](const Vec3& d) {
    return grow_end_regions_unsorted(context, scene, d, end_min_cos(options), options.visibility);
  });
}

AxisResult search_rotation_axis_brute_force(const Mesh& mesh, const VisibilityScene& scene,
                                            const AxisOptions& options, const AxisFitTest& fits,
                                            Progress* progress) {
  const RegionGrowthContext context = make_region_growth_context(mesh);
  AxisOptions exhaustive = options;
  exhaustive.coarse_stride = 1;
  return run_search(mesh, &scene, exhaustive, fits, progress, [&](const Vec3& d) {
    const FaceBitset plus = scene.visible_faces(d, options.visibility);
    const FaceBitset minus = scene.visible_faces(Vec3(-d), options.visibility);
    return grow_end_regions_unsorted(context, scene, d, plus, minus, end_min_cos(options), options.visibility);
  });
}

}  // namespace rotomill
