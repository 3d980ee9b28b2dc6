// Module "report", internal: meshes made small for the page. A mesh is split along its groups
// (charts), simplified with meshoptimizer with the split edges locked, so that every chart keeps
// its exact outline, and packed as base64 of 16-bit quantised positions and 16/32-bit indices.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace rotomill::report_internal {

struct DisplayMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<int> vertex_source;  // per display vertex: the vertex of the input mesh it is
  std::vector<int> vertex_group;   // per display vertex: its group (all 0 without groups)
};

// `mesh` with at most about `max_faces` faces (a simplification stops short of the target when
// going further would move the surface by more than half a percent of its size). With
// `face_group` (one id >= 0 per face) vertices are duplicated between groups and the group
// borders do not move. Deterministic.
[[nodiscard]] DisplayMesh simplify_for_display(const Mesh& mesh, const std::vector<int>& face_group, int max_faces);

// Per display vertex, the mean of `face_value` over the input faces of its group around its
// source vertex (a per-face field shown smoothly, e.g. the saliency).
[[nodiscard]] std::vector<double> vertex_values_from_faces(const Mesh& mesh, const std::vector<int>& face_group,
                                                           const std::vector<double>& face_value,
                                                           const DisplayMesh& display);

// Standard base64 (RFC 4648, with padding).
[[nodiscard]] std::string base64(const void* data, std::size_t size);

// The JSON object the page decodes (report.js `decode_mesh`): {"vertices", "faces", "min",
// "step", "positions", "indices"} with positions as base64 of uint16 x y z quantised over the
// bounding box (p = min + q * step) and indices as base64 of uint16 (fewer than 65536 vertices)
// or uint32, little-endian. Without faces, only the points.
[[nodiscard]] nlohmann::ordered_json mesh_json(const std::vector<Vec3>& positions,
                                    const std::vector<std::array<std::uint32_t, 3>>& faces);

// base64 of one byte per value (value in [lo, hi] mapped to 0..255), for per-vertex fields.
[[nodiscard]] std::string bytes_base64(const std::vector<double>& values, double lo, double hi);
// base64 of little-endian uint32 values.
[[nodiscard]] std::string uint32_base64(const std::vector<std::uint32_t>& values);
// base64 of little-endian float32 values.
[[nodiscard]] std::string float32_base64(const std::vector<double>& values);
// base64 of little-endian uint16 values.
[[nodiscard]] std::string uint16_base64(const std::vector<int>& values);

}  // namespace rotomill::report_internal
