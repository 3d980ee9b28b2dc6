// RotoMill stage "saliency": multi-scale mesh saliency (Lee, Varshney, Jacobs 2005) diffused as in
// the paper (Sec. 3.3.2) and per-face averaging. User files: user_saliency.cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/saliency.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace rotomill {
namespace {

// ---- Multi-scale centre-surround operator ----------------------------------------------------

void check_options(const SaliencyOptions& o) {
  auto fail = [](const std::string& what) { throw InputError("saliency options: " + what); };
  if (!(o.scale_fraction > 0.0 && o.scale_fraction <= 1.0))
    fail("scale_fraction must be in (0,1], got " + std::to_string(o.scale_fraction));
  if (o.num_scales < 1 || o.num_scales > 32)
    fail("num_scales must be in [1,32], got " + std::to_string(o.num_scales));
  if (o.curvature_rings < 1 || o.curvature_rings > 10)
    fail("curvature_rings must be in [1,10], got " + std::to_string(o.curvature_rings));
  if (!(o.min_contrast >= 0.0) || !std::isfinite(o.min_contrast))
    fail("min_contrast must be finite and >= 0, got " + std::to_string(o.min_contrast));
  if (o.propagation_steps < 0)
    fail("propagation_steps must be >= 0, got " + std::to_string(o.propagation_steps));
  if (o.smoothing_steps < 0)
    fail("smoothing_steps must be >= 0, got " + std::to_string(o.smoothing_steps));
}

// The Gaussian filters the operator needs. Lee et al. Eq. 1-2: S_i = |G(H, 2 sigma_i) - G(H,
// sigma_i)| with G(H, s) = sum_x H(x) exp(-|x-v|^2 / (2 s^2)) / sum_x exp(...) over the
// neighbourhood of v of radius 2s. Every filter's cutoff is twice its standard deviation, so a
// filter is identified by its standard deviation alone, and filters shared by two scales (4e and
// 6e for the default scales) are evaluated once.
//
// The neighbourhood of v for a radius r (reference spec Sec. 4 step 5) is the set of vertices
// reached from v over mesh edges without leaving the Euclidean ball of radius r: a connected,
// geodesically local ball. All radii used (filter cutoffs 2s and the local-maximum radii sigma_i)
// are integer multiples of epsilon; sorted, they form the "levels" of one traversal.
struct FilterBank {
  std::vector<double> level_radius2;   // squared radius of each level, ascending (diagonal = 1)
  std::vector<double> inv_two_sigma2;  // per filter, ascending sigma: 1 / (2 sigma^2)
  std::vector<int> filter_level;       // per filter: level of its cutoff 2 sigma
  std::vector<int> first_filter;       // per level: first filter whose cutoff includes the level
  std::vector<int> fine;               // per scale i: filter index of sigma_i
  std::vector<int> coarse;             // per scale i: filter index of 2 sigma_i
  std::vector<int> scale_level;        // per scale i: level of the radius sigma_i
};

FilterBank make_filter_bank(const SaliencyOptions& o) {
  auto sorted_unique = [](std::vector<int> v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
  };
  auto index_in = [](const std::vector<int>& v, int m) {
    return static_cast<int>(std::lower_bound(v.begin(), v.end(), m) - v.begin());
  };
  // Standard deviations as multiples of epsilon: sigma_i = (i+2) e and 2 sigma_i (Lee: 2e..6e).
  std::vector<int> sigmas;
  for (int i = 0; i < o.num_scales; ++i) {
    sigmas.push_back(i + 2);
    sigmas.push_back(2 * (i + 2));
  }
  sigmas = sorted_unique(sigmas);
  std::vector<int> radii;
  for (int m : sigmas) radii.push_back(2 * m);
  for (int i = 0; i < o.num_scales; ++i) radii.push_back(i + 2);
  radii = sorted_unique(radii);

  FilterBank bank;
  for (int m : radii) {
    const double r = m * o.scale_fraction;
    bank.level_radius2.push_back(r * r);
  }
  for (int m : sigmas) {
    const double s = m * o.scale_fraction;
    bank.inv_two_sigma2.push_back(1.0 / (2.0 * s * s));
    bank.filter_level.push_back(index_in(radii, 2 * m));
  }
  for (std::size_t level = 0; level < radii.size(); ++level) {
    int j = 0;
    while (j < static_cast<int>(sigmas.size()) && bank.filter_level[j] < static_cast<int>(level))
      ++j;
    bank.first_filter.push_back(j);
  }
  for (int i = 0; i < o.num_scales; ++i) {
    bank.fine.push_back(index_in(sigmas, i + 2));
    bank.coarse.push_back(index_in(sigmas, 2 * (i + 2)));
    bank.scale_level.push_back(index_in(radii, i + 2));
  }
  return bank;
}

// The vertex one-rings in one contiguous array (faster to walk than a vector per vertex).
struct CompactAdjacency {
  std::vector<int> offset;    // #V+1: the ring of v is neighbor[offset[v] .. offset[v+1])
  std::vector<int> neighbor;
};

CompactAdjacency compact(const std::vector<std::vector<int>>& adjacency) {
  CompactAdjacency c;
  c.offset.reserve(adjacency.size() + 1);
  c.offset.push_back(0);
  for (const std::vector<int>& ring : adjacency) {
    c.neighbor.insert(c.neighbor.end(), ring.begin(), ring.end());
    c.offset.push_back(static_cast<int>(c.neighbor.size()));
  }
  return c;
}

// One vertex of the ball: the first level at which it joins the neighbourhood and its squared
// Euclidean distance to the centre.
struct BallEntry {
  double dist2;
  int id;
  int level;
};

struct BallScratch {
  std::vector<int> seen;       // seen[u] == centre once u's distance is known for this centre
  std::vector<double> dist2;   // squared distance of u to the centre
  std::vector<int> pending;    // seen, within the largest radius, not yet in the neighbourhood
  std::vector<BallEntry> ball; // the neighbourhood, in level order
};

// Collects the neighbourhood of the largest radius with, for each vertex, the smallest level
// whose neighbourhood contains it: a breadth-first search over mesh edges that accepts a vertex
// only within the current level's radius and parks the others; each new level first admits the
// parked vertices now within its radius, then continues the search. By induction the vertices
// accepted up to level b are exactly those connected to the centre through vertices within radius
// b, i.e. the reference's per-radius traversal, for all radii in one pass.
void collect_ball(int centre, const std::vector<Vec3>& points, const CompactAdjacency& adjacency,
                  const FilterBank& bank, BallScratch& s) {
  s.ball.clear();
  s.pending.clear();
  const Vec3& c = points[centre];
  const double max_radius2 = bank.level_radius2.back();
  s.seen[centre] = centre;
  s.dist2[centre] = 0.0;
  s.ball.push_back({0.0, centre, 0});
  std::size_t head = 0;
  const int num_levels = static_cast<int>(bank.level_radius2.size());
  for (int level = 0; level < num_levels; ++level) {
    const double radius2 = bank.level_radius2[level];
    if (level > 0) {
      std::size_t kept = 0;
      for (int u : s.pending) {
        if (s.dist2[u] <= radius2) s.ball.push_back({s.dist2[u], u, level});
        else s.pending[kept++] = u;
      }
      s.pending.resize(kept);
    }
    while (head < s.ball.size()) {
      const int x = s.ball[head++].id;
      for (int k = adjacency.offset[x]; k < adjacency.offset[x + 1]; ++k) {
        const int u = adjacency.neighbor[k];
        if (s.seen[u] == centre) continue;
        s.seen[u] = centre;
        const double d2 = (points[u] - c).squaredNorm();
        s.dist2[u] = d2;
        if (d2 <= radius2) s.ball.push_back({d2, u, level});
        else if (d2 <= max_radius2) s.pending.push_back(u);
      }
    }
  }
}

// Everything the per-vertex pass produces.
struct ScaleMaps {
  int num_scales = 0;
  std::vector<double> s;               // s[i * nv + v]: S_i(v) = |G(H,2 sigma_i) - G(H,sigma_i)|
  std::vector<std::vector<int>> ball;  // ball[v]: the largest sigma_i-ball of v, in level order
  std::vector<int> ball_count;         // ball_count[v * num_scales + i]: size of the sigma_i-ball
};

ScaleMaps centre_surround(const std::vector<Vec3>& points,
                          const std::vector<std::vector<int>>& adjacency,
                          const std::vector<double>& curvature, const FilterBank& bank) {
  const int nv = static_cast<int>(points.size());
  const int num_scales = static_cast<int>(bank.fine.size());
  const int num_filters = static_cast<int>(bank.inv_two_sigma2.size());
  const int max_scale_level = bank.scale_level.back();
  ScaleMaps maps;
  maps.num_scales = num_scales;
  maps.s.assign(static_cast<std::size_t>(num_scales) * nv, 0.0);
  maps.ball.resize(nv);
  maps.ball_count.assign(static_cast<std::size_t>(num_scales) * nv, 0);

  const CompactAdjacency rings = compact(adjacency);
  tbb::enumerable_thread_specific<BallScratch> scratch_per_thread([nv] {
    BallScratch s;
    s.seen.assign(nv, -1);
    s.dist2.assign(nv, 0.0);
    return s;
  });
  // Each vertex is computed independently and in a fixed order: the result does not depend on
  // the number of threads or the scheduling.
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 64), [&](const tbb::blocked_range<int>& r) {
    BallScratch& scratch = scratch_per_thread.local();
    std::vector<double> num(num_filters), den(num_filters);
    for (int v = r.begin(); v != r.end(); ++v) {
      collect_ball(v, points, rings, bank, scratch);
      std::fill(num.begin(), num.end(), 0.0);
      std::fill(den.begin(), den.end(), 0.0);
      for (const BallEntry& e : scratch.ball) {
        const double h = curvature[e.id];
        for (int j = bank.first_filter[e.level]; j < num_filters; ++j) {
          const double w = std::exp(-e.dist2 * bank.inv_two_sigma2[j]);
          num[j] += w * h;
          den[j] += w;
        }
      }
      // den[j] >= 1: the centre itself (distance 0, weight 1) is in every filter.
      for (int i = 0; i < num_scales; ++i) {
        const int f = bank.fine[i];
        const int c = bank.coarse[i];
        maps.s[static_cast<std::size_t>(i) * nv + v] = std::abs(num[c] / den[c] - num[f] / den[f]);
      }
      std::vector<int>& local = maps.ball[v];
      int* counts = &maps.ball_count[static_cast<std::size_t>(v) * num_scales];
      for (const BallEntry& e : scratch.ball) {
        if (e.level > max_scale_level) break;
        local.push_back(e.id);
      }
      std::size_t k = 0;
      for (int i = 0; i < num_scales; ++i) {
        while (k < local.size() && scratch.ball[k].level <= bank.scale_level[i]) ++k;
        counts[i] = static_cast<int>(k);
      }
    }
  });
  return maps;
}

// Min-max normalisation to [0,1] (Lee et al. Sec. 3, step 1); a constant field maps to all zeros
// (reference spec Sec. 4 step 6). RotoMill addition: the range used is at least `min_range`, so
// a map whose contrast is only estimation noise (a sphere) is not stretched to [0,1].
void normalise_to_unit_range(double* values, int n, double min_range) {
  const auto [lo, hi] = std::minmax_element(values, values + n);
  const double min = *lo;
  const double range = std::max(*hi - min, min_range);
  if (!(range > 0.0)) {
    std::fill(values, values + n, 0.0);
    return;
  }
  for (int v = 0; v < n; ++v) values[v] = std::clamp((values[v] - min) / range, 0.0, 1.0);
}

// Lee et al.'s non-linear suppression of one normalised map (values in [0,1], global maximum M,
// which is 1 unless the contrast floor applied): multiply by (M - m)^2, m the mean of the local
// maxima other than the global maximum (Lee et al. Sec. 3 steps 2-4), so that maps with one
// strong peak are promoted and maps with many comparable peaks are suppressed.
// A local maximum is a vertex with a positive value that is >= every value in its sigma_i-ball
// (ties go to the lowest vertex id, so a plateau is not counted many times over). The global
// maximum excluded is a single vertex: the lowest-id vertex attaining M. Returns the factor.
double suppression_factor(const double* values, int nv, const ScaleMaps& maps, int scale) {
  const int global = static_cast<int>(std::max_element(values, values + nv) - values);
  const double global_max = values[global];
  if (!(global_max > 0.0)) return 1.0;
  double sum = 0.0;
  int count = 0;
  for (int v = 0; v < nv; ++v) {
    const double value = values[v];
    if (v == global || !(value > 0.0)) continue;
    const std::vector<int>& ball = maps.ball[v];
    const int size = maps.ball_count[static_cast<std::size_t>(v) * maps.num_scales + scale];
    bool is_max = true;
    for (int k = 0; k < size && is_max; ++k) {
      const int u = ball[k];
      const double other = values[u];
      is_max = other < value || (other == value && u >= v);
    }
    if (is_max) {
      sum += value;
      ++count;
    }
  }
  const double mean = count > 0 ? sum / count : 0.0;
  const double d = global_max - mean;
  return d * d;
}

// Paper Sec. 3.3.2: "we first propagate the maximum value of each vertex v to its neighborhood,
// repeating this step a fixed number of times" (synchronous: every step reads the previous field).
void propagate_maxima(std::vector<double>& values, const std::vector<std::vector<int>>& adjacency,
                      int steps) {
  std::vector<double> next(values.size());
  for (int step = 0; step < steps; ++step) {
    for (std::size_t v = 0; v < values.size(); ++v) {
      double m = values[v];
      for (int u : adjacency[v]) m = std::max(m, values[u]);
      next[v] = m;
    }
    values.swap(next);
  }
}

// Paper Sec. 3.3.2: "and then perform a Laplacian smoothing": v <- v/2 + mean(1-ring)/2,
// synchronous (reference spec Sec. 4 step 10). Isolated vertices keep their value.
void smooth_laplacian(std::vector<double>& values, const std::vector<std::vector<int>>& adjacency,
                      int steps) {
  std::vector<double> next(values.size());
  for (int step = 0; step < steps; ++step) {
    for (std::size_t v = 0; v < values.size(); ++v) {
      if (adjacency[v].empty()) {
        next[v] = values[v];
        continue;
      }
      double sum = 0.0;
      for (int u : adjacency[v]) sum += values[u];
      next[v] = 0.5 * values[v] + 0.5 * sum / static_cast<double>(adjacency[v].size());
    }
    values.swap(next);
  }
}

}  // namespace

std::vector<double> vertex_saliency(const Mesh& mesh, const SaliencyOptions& options) {
  check_options(options);
  const int nv = mesh.num_vertices();
  std::vector<double> saliency(static_cast<std::size_t>(nv), 0.0);
  if (nv == 0 || mesh.empty()) return saliency;
  const BoundingBox box = bounding_box(mesh);
  const double diagonal = box.diagonal();
  if (!(diagonal > 0.0) || !std::isfinite(diagonal)) return saliency;

  // Work in units where the bounding-box diagonal is 1 (reference spec Sec. 4 step 1), so that
  // epsilon = scale_fraction and curvatures are in 1/diagonal.
  const Vec3 centre = box.center();
  std::vector<Vec3> points(mesh.vertices.size());
  for (std::size_t v = 0; v < points.size(); ++v)
    points[v] = (mesh.vertices[v] - centre) / diagonal;
  const std::vector<std::vector<int>> adjacency = vertex_neighbors(mesh);
  std::vector<double> curvature = vertex_mean_curvature(mesh, options.curvature_rings);
  for (double& h : curvature) h = std::isfinite(h) ? h * diagonal : 0.0;

  const FilterBank bank = make_filter_bank(options);
  ScaleMaps maps = centre_surround(points, adjacency, curvature, bank);

  // Lee et al. Sec. 3: normalise each S_i, suppress it, and add the scales; the paper divides by
  // the number of scales so the sum lies in [0,1].
  double mean_abs_curvature = 0.0;
  for (double h : curvature) mean_abs_curvature += std::abs(h);
  mean_abs_curvature /= nv;
  const double contrast_floor = options.min_contrast * mean_abs_curvature;
  for (int i = 0; i < options.num_scales; ++i) {
    double* s = &maps.s[static_cast<std::size_t>(i) * nv];
    normalise_to_unit_range(s, nv, contrast_floor);
    const double factor = suppression_factor(s, nv, maps, i);
    for (int v = 0; v < nv; ++v) saliency[v] += factor * s[v];
  }
  for (double& value : saliency) value = std::clamp(value / options.num_scales, 0.0, 1.0);

  // Paper Sec. 3.3.2: diffuse the peaks. Both operators keep values within [min, max] of their
  // input, so the field stays in [0,1]; it is deliberately not renormalised, so that the paper's
  // saliency factor d keeps its meaning across meshes.
  propagate_maxima(saliency, adjacency, options.propagation_steps);
  smooth_laplacian(saliency, adjacency, options.smoothing_steps);
  return saliency;
}

std::vector<double> face_saliency(const Mesh& mesh, const std::vector<double>& vertex_values) {
  assert(vertex_values.size() == mesh.vertices.size());
  std::vector<double> out(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& face = mesh.faces[f];
    out[f] = (vertex_values[face[0]] + vertex_values[face[1]] + vertex_values[face[2]]) / 3.0;
  }
  return out;
}

}  // namespace rotomill
