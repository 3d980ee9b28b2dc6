// SPDX-License-Identifier: GPL-3.0-or-later
// Visibility by ray casting with Embree 3: packets of 16 parallel rays (rtcOccluded16), one per
// face centroid (and optionally per corner sample), back-facing faces skipped before any ray.
#include "rotomill/visibility.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "mesh/embree_scene.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>

namespace rotomill {

int FaceBitset::count() const {
  int total = 0;
  for (std::uint64_t w : words_) total += std::popcount(w);
  return total;
}

struct VisibilityScene::Impl {
  explicit Impl(const Mesh& m) : embree(m, RTC_BUILD_QUALITY_HIGH, "visibility"), scene(embree.scene()), mesh(m) {}
  EmbreeTriangleScene embree;
  RTCScene scene;
  Mesh mesh;
  std::vector<Vec3> normals;
  std::vector<Vec3> centroids;
  std::vector<int> spatial_order;  // faces sorted by the Morton code of their centroid
  double diagonal = 1.0;

  // Casts up to 16 rays; origins[k] is the start point of ray k (count <= 16). free[k] set to
  // true when the ray from origins[k] along d hits nothing.
  void cast(const Vec3& d, const Vec3* origins, int count, bool* is_free) const {
    if (count == 1) {  // a lone ray: the single-ray path is several times cheaper than a packet
      RTCRay ray;
      ray.org_x = static_cast<float>(origins[0].x());
      ray.org_y = static_cast<float>(origins[0].y());
      ray.org_z = static_cast<float>(origins[0].z());
      ray.dir_x = static_cast<float>(d.x());
      ray.dir_y = static_cast<float>(d.y());
      ray.dir_z = static_cast<float>(d.z());
      ray.tnear = 0.0f;
      ray.tfar = std::numeric_limits<float>::infinity();
      ray.time = 0.0f;
      ray.mask = 0xFFFFFFFFu;
      ray.id = 0;
      ray.flags = 0;
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      rtcOccluded1(scene, &context, &ray);
      is_free[0] = ray.tfar >= 0.0f;
      return;
    }
    alignas(64) RTCRay16 rays;
    alignas(64) int valid[16];
    for (int k = 0; k < 16; ++k) {
      const bool on = k < count;
      valid[k] = on ? -1 : 0;
      const Vec3 o = on ? origins[k] : Vec3::Zero();
      rays.org_x[k] = static_cast<float>(o.x());
      rays.org_y[k] = static_cast<float>(o.y());
      rays.org_z[k] = static_cast<float>(o.z());
      rays.dir_x[k] = static_cast<float>(d.x());
      rays.dir_y[k] = static_cast<float>(d.y());
      rays.dir_z[k] = static_cast<float>(d.z());
      rays.tnear[k] = 0.0f;
      rays.tfar[k] = std::numeric_limits<float>::infinity();
      rays.time[k] = 0.0f;
      rays.mask[k] = 0xFFFFFFFFu;
      rays.id[k] = static_cast<unsigned>(k);
      rays.flags[k] = 0;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcOccluded16(valid, scene, &context, &rays);
    for (int k = 0; k < count; ++k) is_free[k] = rays.tfar[k] >= 0.0f;  // occluded rays get tfar = -inf
  }

  // Ray start points of face f: centroid (and corner samples), pushed off the surface.
  int sample_points(int f, const VisibilityOptions& options, Vec3* points) const {
    const Vec3 offset = normals[f] * (options.ray_offset * diagonal);
    points[0] = centroids[f] + offset;
    if (!options.corner_samples) return 1;
    const Face& t = mesh.faces[f];
    const double w = options.corner_weight, r = 0.5 * (1.0 - w);
    for (int i = 0; i < 3; ++i)
      points[1 + i] = w * mesh.vertices[t[i]] + r * (mesh.vertices[t[(i + 1) % 3]] + mesh.vertices[t[(i + 2) % 3]]) + offset;
    return 4;
  }

  // Ray-tests `faces` (all assumed front-facing); writes 1 to out[i] when every sample is free.
  void test(const Vec3& d, std::span<const int> faces, const VisibilityOptions& options, std::uint8_t* out) const {
    Vec3 points[16];
    int owner[16];
    bool is_free[16];
    int filled = 0;
    auto flush = [&]() {
      if (filled == 0) return;
      cast(d, points, filled, is_free);
      for (int k = 0; k < filled; ++k)
        if (!is_free[k]) out[owner[k]] = 0;
      filled = 0;
    };
    for (std::size_t i = 0; i < faces.size(); ++i) {
      out[i] = 1;
      Vec3 samples[4];
      const int n = sample_points(faces[i], options, samples);
      if (filled + n > 16) flush();
      for (int s = 0; s < n; ++s) {
        points[filled] = samples[s];
        owner[filled] = static_cast<int>(i);
        ++filled;
      }
    }
    flush();
  }
};

VisibilityScene::VisibilityScene(const Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {
  Impl& s = *impl_;
  s.normals = face_normals(mesh);
  s.centroids = face_centroids(mesh);
  s.diagonal = std::max(bounding_box(mesh).diagonal(), 1e-12);
  s.spatial_order = morton_order(s.centroids, bounding_box(mesh));
}

VisibilityScene::~VisibilityScene() = default;

int VisibilityScene::num_faces() const { return impl_->mesh.num_faces(); }
const std::vector<Vec3>& VisibilityScene::normals() const { return impl_->normals; }
const std::vector<Vec3>& VisibilityScene::centroids() const { return impl_->centroids; }

double facing_threshold(const VisibilityOptions& options) {
  return std::sin(options.min_angle_deg * std::numbers::pi / 180.0);
}

bool VisibilityScene::faces_towards(int face, const Vec3& d, const VisibilityOptions& options) const {
  return impl_->normals[face].dot(d) > facing_threshold(options);
}

FaceBitset VisibilityScene::visible_faces(const Vec3& d, const VisibilityOptions& options) const {
  const int num = num_faces();
  const double threshold = facing_threshold(options);
  // Packets are filled in spatial (Morton) order so that the 16 parallel rays of a packet start
  // close together and share most of their BVH traversal. Each face writes only its own byte.
  std::vector<std::uint8_t> visible(num, 0);
  const std::vector<int>& order = impl_->spatial_order;
  constexpr std::size_t kChunk = 256;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (order.size() + kChunk - 1) / kChunk), [&](const auto& range) {
    std::vector<int> front;
    std::vector<std::uint8_t> free_flags;
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      front.clear();
      const std::size_t end = std::min(order.size(), (c + 1) * kChunk);
      for (std::size_t k = c * kChunk; k < end; ++k)
        if (impl_->normals[order[k]].dot(d) > threshold) front.push_back(order[k]);
      free_flags.assign(front.size(), 0);
      impl_->test(d, front, options, free_flags.data());
      for (std::size_t i = 0; i < front.size(); ++i) visible[front[i]] = free_flags[i];
    }
  });
  FaceBitset result(num);
  for (int f = 0; f < num; ++f)
    if (visible[f]) result.set(f);
  return result;
}

std::vector<FaceBitset> VisibilityScene::visible_faces(const std::vector<Vec3>& directions,
                                                       const VisibilityOptions& options) const {
  std::vector<FaceBitset> result(directions.size());
  tbb::parallel_for(std::size_t{0}, directions.size(), [&](std::size_t i) { result[i] = visible_faces(directions[i], options); });
  return result;
}

void VisibilityScene::visible_among(const Vec3& d, std::span<const int> faces, const VisibilityOptions& options,
                                    std::vector<std::uint8_t>& out) const {
  out.assign(faces.size(), 0);
  const double threshold = facing_threshold(options);
  std::vector<int> facing, slot;
  for (std::size_t i = 0; i < faces.size(); ++i)
    if (impl_->normals[faces[i]].dot(d) > threshold) {
      facing.push_back(faces[i]);
      slot.push_back(static_cast<int>(i));
    }
  std::vector<std::uint8_t> free(facing.size(), 0);
  impl_->test(d, facing, options, free.data());
  for (std::size_t k = 0; k < facing.size(); ++k) out[slot[k]] = free[k];
}

void VisibilityScene::unoccluded(const Vec3& d, std::span<const int> faces, const VisibilityOptions& options,
                                 std::vector<std::uint8_t>& out) const {
  out.assign(faces.size(), 0);
  impl_->test(d, faces, options, out.data());
}

}  // namespace rotomill
