// SPDX-License-Identifier: GPL-3.0-or-later
// Closed surface of a voxel bit grid: the boundary faces of the solid voxels, with vertices split
// where solid voxels meet only along an edge or at a corner, then a clamped Laplacian smoothing.
#include "rotomill/simulation.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

namespace rotomill {
namespace {

// comp[mask][cell]: the face-connected component (0..3) of `cell` among the solid cells of a
// 2x2x2 block (bit c = dx + 2 dy + 4 dz), or -1 when the cell is empty.
std::array<std::array<std::int8_t, 8>, 256> component_table() {
  std::array<std::array<std::int8_t, 8>, 256> table{};
  for (int mask = 0; mask < 256; ++mask) {
    auto& comp = table[mask];
    comp.fill(-1);
    std::int8_t next = 0;
    for (int seed = 0; seed < 8; ++seed) {
      if (!((mask >> seed) & 1) || comp[seed] >= 0) continue;
      int stack[8], top = 0;
      stack[top++] = seed;
      comp[seed] = next;
      while (top) {
        const int c = stack[--top];
        for (int axis = 0; axis < 3; ++axis) {
          const int n = c ^ (1 << axis);
          if (((mask >> n) & 1) && comp[n] < 0) {
            comp[n] = next;
            stack[top++] = n;
          }
        }
      }
      ++next;
    }
  }
  return table;
}

struct Quad {
  int i, j, k;
  int dir;  // axis * 2 + (positive ? 0 : 1)
};

}  // namespace

Mesh extract_surface(const VoxelGrid& g, int smoothing_iterations) {
  static const auto table = component_table();
  const std::size_t nb = g.words.size() / 8;
  const auto word = [&](int bi, int bj, int bk, int z) -> std::uint64_t {
    if (bi < 0 || bj < 0 || bk < 0 || bi >= g.bricks[0] || bj >= g.bricks[1] || bk >= g.bricks[2]) return 0;
    return g.words[(static_cast<std::size_t>(bi) + static_cast<std::size_t>(g.bricks[0]) *
                    (static_cast<std::size_t>(bj) + static_cast<std::size_t>(g.bricks[1]) * bk)) * 8 + z];
  };
  constexpr std::uint64_t col0 = 0x0101010101010101ULL, col7 = 0x8080808080808080ULL;
  // Boundary-face masks of one brick layer, per direction +x, -x, +y, -y, +z, -z.
  const auto faces_of = [&](std::size_t b, int z, std::array<std::uint64_t, 6>& out) {
    const int bi = static_cast<int>(b % g.bricks[0]);
    const int bj = static_cast<int>((b / g.bricks[0]) % g.bricks[1]);
    const int bk = static_cast<int>(b / (static_cast<std::size_t>(g.bricks[0]) * g.bricks[1]));
    const std::uint64_t w = g.words[b * 8 + z];
    if (!w) {
      out.fill(0);
      return;
    }
    const std::uint64_t xp = ((w >> 1) & ~col7) | ((word(bi + 1, bj, bk, z) & col0) << 7);
    const std::uint64_t xm = ((w << 1) & ~col0) | ((word(bi - 1, bj, bk, z) & col7) >> 7);
    const std::uint64_t yp = (w >> 8) | (word(bi, bj + 1, bk, z) << 56);
    const std::uint64_t ym = (w << 8) | (word(bi, bj - 1, bk, z) >> 56);
    const std::uint64_t zp = z < 7 ? g.words[b * 8 + z + 1] : word(bi, bj, bk + 1, 0);
    const std::uint64_t zm = z > 0 ? g.words[b * 8 + z - 1] : word(bi, bj, bk - 1, 7);
    out = {w & ~xp, w & ~xm, w & ~yp, w & ~ym, w & ~zp, w & ~zm};
  };
  std::vector<long> start(nb + 1, 0);
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    long n = 0;
    std::array<std::uint64_t, 6> f;
    for (int z = 0; z < 8; ++z) {
      faces_of(b, z, f);
      for (const std::uint64_t m : f) n += std::popcount(m);
    }
    start[b + 1] = n;
  });
  for (std::size_t b = 0; b < nb; ++b) start[b + 1] += start[b];
  std::vector<Quad> quads(static_cast<std::size_t>(start[nb]));
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    long at = start[b];
    if (start[b + 1] == at) return;
    const int bi = static_cast<int>(b % g.bricks[0]);
    const int bj = static_cast<int>((b / g.bricks[0]) % g.bricks[1]);
    const int bk = static_cast<int>(b / (static_cast<std::size_t>(g.bricks[0]) * g.bricks[1]));
    std::array<std::uint64_t, 6> f;
    for (int z = 0; z < 8; ++z) {
      faces_of(b, z, f);
      for (int d = 0; d < 6; ++d)
        for (std::uint64_t m = f[d]; m; m &= m - 1) {
          const int bit = std::countr_zero(m);
          quads[at++] = {bi * 8 + (bit & 7), bj * 8 + (bit >> 3), bk * 8 + z, d};
        }
    }
  });
  // Corner keys: lattice corner and the component of the quad's voxel in the corner's block.
  const long long sx = g.size[0] + 1, sy = g.size[1] + 1;
  std::vector<std::int64_t> keys(quads.size() * 4);
  tbb::parallel_for(std::size_t{0}, quads.size(), [&](std::size_t q) {
    const Quad& quad = quads[q];
    const int axis = quad.dir / 2;
    const bool positive = quad.dir % 2 == 0;
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    static constexpr int offsets[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const std::array<int, 3> v = {quad.i, quad.j, quad.k};
    for (int c = 0; c < 4; ++c) {
      const int oc = positive ? c : 3 - c;
      std::array<int, 3> corner = v;
      corner[axis] += positive ? 1 : 0;
      corner[a1] += offsets[oc][0];
      corner[a2] += offsets[oc][1];
      int mask = 0, cell = 0;
      for (int n = 0; n < 8; ++n) {
        const int dx = n & 1, dy = (n >> 1) & 1, dz = (n >> 2) & 1;
        const int x = corner[0] - 1 + dx, y = corner[1] - 1 + dy, zz = corner[2] - 1 + dz;
        if (g.solid(x, y, zz)) mask |= 1 << n;
        if (x == v[0] && y == v[1] && zz == v[2]) cell = n;
      }
      const int comp = table[mask][cell];
      keys[q * 4 + c] = ((static_cast<std::int64_t>(corner[2]) * sy + corner[1]) * sx + corner[0]) * 4 + comp;
    }
  });
  std::vector<std::int64_t> unique_keys = keys;
  tbb::parallel_sort(unique_keys.begin(), unique_keys.end());
  unique_keys.erase(std::unique(unique_keys.begin(), unique_keys.end()), unique_keys.end());
  Mesh mesh;
  mesh.vertices.resize(unique_keys.size());
  tbb::parallel_for(std::size_t{0}, unique_keys.size(), [&](std::size_t v) {
    std::int64_t key = unique_keys[v] / 4;
    const long long ci = key % sx;
    key /= sx;
    const long long cj = key % sy, ck = key / sy;
    mesh.vertices[v] = Vec3((g.first[0] + ci - 0.5) * g.spacing, (g.first[1] + cj - 0.5) * g.spacing,
                            (g.first[2] + ck - 0.5) * g.spacing);
  });
  std::vector<int> ids(keys.size());
  tbb::parallel_for(std::size_t{0}, keys.size(), [&](std::size_t k) {
    ids[k] = static_cast<int>(std::lower_bound(unique_keys.begin(), unique_keys.end(), keys[k]) - unique_keys.begin());
  });
  keys.clear();
  keys.shrink_to_fit();
  unique_keys.clear();
  unique_keys.shrink_to_fit();
  // Clamped Laplacian smoothing over the quad edges.
  const std::vector<Vec3> anchor = mesh.vertices;
  const double half = 0.5 * g.spacing;
  std::vector<Vec3> sum(mesh.vertices.size());
  std::vector<int> count(mesh.vertices.size());
  for (int it = 0; it < smoothing_iterations; ++it) {
    std::fill(sum.begin(), sum.end(), Vec3::Zero());
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t q = 0; q < quads.size(); ++q)
      for (int c = 0; c < 4; ++c) {
        const int a = ids[q * 4 + c], b = ids[q * 4 + (c + 1) % 4];
        sum[a] += mesh.vertices[b];
        sum[b] += mesh.vertices[a];
        ++count[a];
        ++count[b];
      }
    tbb::parallel_for(std::size_t{0}, mesh.vertices.size(), [&](std::size_t v) {
      if (!count[v]) return;
      const Vec3 target = sum[v] / count[v];
      mesh.vertices[v] = target.cwiseMax(anchor[v] - Vec3::Constant(half)).cwiseMin(anchor[v] + Vec3::Constant(half));
    });
  }
  mesh.faces.resize(quads.size() * 2);
  tbb::parallel_for(std::size_t{0}, quads.size(), [&](std::size_t q) {
    const int* v = &ids[q * 4];
    mesh.faces[q * 2] = {v[0], v[1], v[2]};
    mesh.faces[q * 2 + 1] = {v[0], v[2], v[3]};
  });
  return mesh;
}

}  // namespace rotomill
