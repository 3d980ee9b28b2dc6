// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": display meshes (simplification with meshoptimizer, packing for the page).
#include "report/display_mesh.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

namespace rotomill::report_internal {

DisplayMesh simplify_for_display(const Mesh& mesh, const std::vector<int>& face_group, int max_faces) {
  const bool grouped = !face_group.empty();
  // One vertex per (input vertex, group): the group borders become mesh borders, which the
  // simplifier is told to keep.
  std::vector<int> source;
  std::vector<int> group;
  std::vector<unsigned int> indices;
  indices.reserve(3 * mesh.faces.size());
  {
    std::vector<std::vector<std::pair<int, unsigned int>>> copies(mesh.vertices.size());  // (group, copy)
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const int g = grouped ? face_group[f] : 0;
      for (int v : mesh.faces[f]) {
        auto& list = copies[v];
        auto it = std::find_if(list.begin(), list.end(), [g](const auto& p) { return p.first == g; });
        if (it == list.end()) {
          list.emplace_back(g, static_cast<unsigned int>(source.size()));
          source.push_back(v);
          group.push_back(g);
          it = list.end() - 1;
        }
        indices.push_back(it->second);
      }
    }
  }
  std::vector<float> xyz(3 * source.size());
  for (std::size_t i = 0; i < source.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = static_cast<float>(mesh.vertices[source[i]][k]);

  std::vector<unsigned int> kept = indices;
  if (max_faces > 0 && indices.size() > 3 * static_cast<std::size_t>(max_faces)) {
    std::vector<unsigned int> out(indices.size());
    const std::size_t n = meshopt_simplify(out.data(), indices.data(), indices.size(), xyz.data(), source.size(),
                                           3 * sizeof(float), 3 * static_cast<std::size_t>(max_faces), 0.005f,
                                           grouped ? static_cast<unsigned int>(meshopt_SimplifyLockBorder) : 0u, nullptr);
    out.resize(n);
    kept = std::move(out);
  }
  // Compact the vertices in order of first use.
  DisplayMesh d;
  std::vector<int> remap(source.size(), -1);
  d.faces.reserve(kept.size() / 3);
  for (std::size_t i = 0; i + 2 < kept.size(); i += 3) {
    std::array<std::uint32_t, 3> face{};
    for (int k = 0; k < 3; ++k) {
      const unsigned int v = kept[i + k];
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(d.positions.size());
        d.positions.push_back(mesh.vertices[source[v]]);
        d.vertex_source.push_back(source[v]);
        d.vertex_group.push_back(group[v]);
      }
      face[k] = static_cast<std::uint32_t>(remap[v]);
    }
    d.faces.push_back(face);
  }
  return d;
}

std::vector<double> vertex_values_from_faces(const Mesh& mesh, const std::vector<int>& face_group,
                                             const std::vector<double>& face_value, const DisplayMesh& display) {
  // Sum per (source vertex, group) over the input faces, then read it off for each display vertex.
  std::map<std::pair<int, int>, std::pair<double, int>> sums;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const int g = face_group.empty() ? 0 : face_group[f];
    for (int v : mesh.faces[f]) {
      auto& s = sums[{v, g}];
      s.first += face_value[f];
      ++s.second;
    }
  }
  std::vector<double> out(display.positions.size(), 0.0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto it = sums.find({display.vertex_source[i], display.vertex_group[i]});
    if (it != sums.end() && it->second.second > 0) out[i] = it->second.first / it->second.second;
  }
  return out;
}

std::string base64(const void* data, std::size_t size) {
  static constexpr char table[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const unsigned v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (i < size) {
    const unsigned v = (p[i] << 16) | (i + 1 < size ? p[i + 1] << 8 : 0);
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += i + 1 < size ? table[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

namespace {

template <class T>
std::string little_endian_base64(const std::vector<T>& values) {
  // x86 and ARM Linux are little-endian, as the page's typed arrays read them.
  return base64(values.data(), values.size() * sizeof(T));
}

}  // namespace

nlohmann::ordered_json mesh_json(const std::vector<Vec3>& positions, const std::vector<std::array<std::uint32_t, 3>>& faces) {
  Vec3 lo = Vec3::Constant(0.0), hi = Vec3::Constant(0.0);
  if (!positions.empty()) {
    lo = hi = positions.front();
    for (const Vec3& p : positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  const Vec3 step = ((hi - lo) / 65535.0).cwiseMax(Vec3::Constant(1e-12));
  std::vector<std::uint16_t> q(3 * positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (int k = 0; k < 3; ++k)
      q[3 * i + k] = static_cast<std::uint16_t>(std::clamp(std::lround((positions[i][k] - lo[k]) / step[k]), 0L, 65535L));
  nlohmann::ordered_json out = {{"vertices", positions.size()}, {"faces", faces.size()},
                                {"min", {lo.x(), lo.y(), lo.z()}}, {"step", {step.x(), step.y(), step.z()}},
                                {"positions", little_endian_base64(q)}};
  if (!faces.empty()) {
    if (positions.size() < 65536) {
      std::vector<std::uint16_t> idx;
      idx.reserve(3 * faces.size());
      for (const auto& f : faces)
        for (std::uint32_t v : f) idx.push_back(static_cast<std::uint16_t>(v));
      out["index_bytes"] = 2;
      out["indices"] = little_endian_base64(idx);
    } else {
      std::vector<std::uint32_t> idx;
      idx.reserve(3 * faces.size());
      for (const auto& f : faces) idx.insert(idx.end(), f.begin(), f.end());
      out["index_bytes"] = 4;
      out["indices"] = little_endian_base64(idx);
    }
  }
  return out;
}

std::string bytes_base64(const std::vector<double>& values, double lo, double hi) {
  std::vector<std::uint8_t> b(values.size());
  const double span = hi > lo ? hi - lo : 1.0;
  for (std::size_t i = 0; i < values.size(); ++i)
    b[i] = static_cast<std::uint8_t>(std::clamp(std::lround(255.0 * (values[i] - lo) / span), 0L, 255L));
  return little_endian_base64(b);
}

std::string uint32_base64(const std::vector<std::uint32_t>& values) { return little_endian_base64(values); }

std::string float32_base64(const std::vector<double>& values) {
  std::vector<float> f(values.begin(), values.end());
  return little_endian_base64(f);
}

std::string uint16_base64(const std::vector<int>& values) {
  std::vector<std::uint16_t> u(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) u[i] = static_cast<std::uint16_t>(std::clamp(values[i], 0, 65535));
  return little_endian_base64(u);
}

}  // namespace rotomill::report_internal
