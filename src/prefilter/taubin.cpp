// SPDX-License-Identifier: GPL-3.0-or-later
// Taubin lambda|mu smoothing (G. Taubin, "A signal processing approach to fair surface design",
// SIGGRAPH 1995), the low-pass prefilter of paper section 3.1.
#include "rotomill/mesh.h"
#include "rotomill/prefilter.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace rotomill {
namespace {

// Compressed one-ring adjacency for cache-friendly umbrella steps.
struct Rings {
  std::vector<int> offsets;
  std::vector<int> neighbors;
};

Rings compress(const std::vector<std::vector<int>>& rings) {
  Rings out;
  out.offsets.reserve(rings.size() + 1);
  out.offsets.push_back(0);
  for (const auto& ring : rings) {
    out.neighbors.insert(out.neighbors.end(), ring.begin(), ring.end());
    out.offsets.push_back(static_cast<int>(out.neighbors.size()));
  }
  return out;
}

// One synchronous umbrella step: p <- p + weight * (mean of one-ring - p). Each vertex is
// computed from the previous positions only, so the result is thread-count independent.
void umbrella_step(const Rings& rings, double weight, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, in.size(), 2048), [&](const auto& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const int begin = rings.offsets[v], end = rings.offsets[v + 1];
      if (begin == end) {
        out[v] = in[v];
        continue;
      }
      Vec3 mean = Vec3::Zero();
      for (int k = begin; k < end; ++k) mean += in[rings.neighbors[k]];
      mean /= static_cast<double>(end - begin);
      out[v] = in[v] + weight * (mean - in[v]);
    }
  }, tbb::static_partitioner());
}

Vec3 volume_centroid(const Mesh& mesh) {
  // Centroid of the enclosed solid (sum of tetrahedra against the bounding-box centre).
  const Vec3 c = bounding_box(mesh).center();
  Vec3 weighted = Vec3::Zero();
  double six_volume = 0.0;
  for (const Face& t : mesh.faces) {
    const Vec3 a = mesh.vertices[t[0]] - c, b = mesh.vertices[t[1]] - c, d = mesh.vertices[t[2]] - c;
    const double v = a.dot(b.cross(d));
    six_volume += v;
    weighted += v * (a + b + d) / 4.0;
  }
  return std::abs(six_volume) > 0.0 ? Vec3(c + weighted / six_volume) : c;
}

}  // namespace

Mesh taubin_smooth(const Mesh& mesh, const PrefilterOptions& options) {
  Mesh out = mesh;
  if (options.smooth_iterations <= 0 || mesh.vertices.empty()) return out;
  const Rings rings = compress(vertex_neighbors(mesh));
  std::vector<Vec3> scratch(mesh.vertices.size());
  for (int i = 0; i < options.smooth_iterations; ++i) {
    umbrella_step(rings, options.lambda, out.vertices, scratch);
    umbrella_step(rings, options.mu, scratch, out.vertices);
  }
  if (options.preserve_volume) {
    const double before = signed_volume(mesh), after = signed_volume(out);
    if (before > 0.0 && after > 0.0) {
      const double scale = std::cbrt(before / after);
      const Vec3 c = volume_centroid(out);
      for (Vec3& p : out.vertices) p = c + scale * (p - c);
    }
  }
  return out;
}

Mesh prefilter(const Mesh& mesh, const PrefilterOptions& options) {
  if (options.remesh_edge > 0.0) return taubin_smooth(isotropic_remesh(mesh, options.remesh_edge), options);
  return taubin_smooth(mesh, options);
}

}  // namespace rotomill
