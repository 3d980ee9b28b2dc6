// RotoMill stage "visibility": which faces a tool coming from a direction d can reach in a straight
// line (paper 3.2.1 and eq. 4). A face is visible from d when its normal faces d and the ray from
// its centroid towards +d leaves the model without hitting it.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace rotomill {

// A compact set of face ids (one bit per face).
class FaceBitset {
 public:
  FaceBitset() = default;
  explicit FaceBitset(int size) : size_(size), words_((static_cast<std::size_t>(size) + 63) / 64, 0) {}
  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] bool test(int i) const { return (words_[i >> 6] >> (i & 63)) & 1U; }
  void set(int i) { words_[i >> 6] |= std::uint64_t{1} << (i & 63); }
  [[nodiscard]] int count() const;
  [[nodiscard]] std::vector<std::uint64_t>& words() { return words_; }
  [[nodiscard]] const std::vector<std::uint64_t>& words() const { return words_; }
  bool operator==(const FaceBitset&) const = default;

 private:
  int size_ = 0;
  std::vector<std::uint64_t> words_;
};

struct VisibilityOptions {
  double min_angle_deg = 0.0;   // n.d must exceed sin(min_angle): 0 = any front-facing face; >0 rejects grazing faces
  bool corner_samples = false;  // also cast rays from 3 points near the corners; all rays must be free
  double corner_weight = 0.8;   // barycentric weight of the corner for those samples (1 = the corner itself)
  double ray_offset = 1e-6;     // ray start offset along the normal, as a fraction of the bbox diagonal
};

// The n.d threshold above which a face counts as facing d: sin(min_angle_deg).
[[nodiscard]] double facing_threshold(const VisibilityOptions& options);

// An Embree scene over one mesh, built once and queried for many directions (thread-safe queries).
class VisibilityScene {
 public:
  // Builds the ray-tracing structure. The mesh is copied (single precision inside Embree).
  explicit VisibilityScene(const Mesh& mesh);
  ~VisibilityScene();
  VisibilityScene(const VisibilityScene&) = delete;
  VisibilityScene& operator=(const VisibilityScene&) = delete;

  [[nodiscard]] int num_faces() const;
  [[nodiscard]] const std::vector<Vec3>& normals() const;
  [[nodiscard]] const std::vector<Vec3>& centroids() const;

  // Faces visible from unit direction d (tool comes from +d). Parallel (TBB), deterministic.
  [[nodiscard]] FaceBitset visible_faces(const Vec3& d, const VisibilityOptions& options = {}) const;

  // One bitset per direction; directions in parallel.
  [[nodiscard]] std::vector<FaceBitset> visible_faces(const std::vector<Vec3>& directions,
                                                      const VisibilityOptions& options = {}) const;

  // Ray test only (no normal test) for the given faces: out[i] = 1 when face faces[i] is unoccluded
  // from d. Serial; for callers that parallelise at a coarser grain (the axis search).
  void unoccluded(const Vec3& d, std::span<const int> faces, const VisibilityOptions& options,
                  std::vector<std::uint8_t>& out) const;

  // The visibility test of visible_faces for the given faces only: out[i] = 1 when face faces[i]
  // faces d and its rays are free (rays are cast for the facing ones only). Serial, like
  // unoccluded.
  void visible_among(const Vec3& d, std::span<const int> faces, const VisibilityOptions& options,
                     std::vector<std::uint8_t>& out) const;

  // True when n.d exceeds the options' facing threshold.
  [[nodiscard]] bool faces_towards(int face, const Vec3& d, const VisibilityOptions& options) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rotomill
