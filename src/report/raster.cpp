// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": the software rasteriser of the PNG pictures.
#include "report/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotomill::report_internal {

BoundingBox bounds_of(const std::vector<const Mesh*>& meshes) {
  BoundingBox box;
  bool first = true;
  for (const Mesh* m : meshes)
    for (const Vec3& p : m->vertices) {
      if (first) box.min = box.max = p, first = false;
      box.min = box.min.cwiseMin(p);
      box.max = box.max.cwiseMax(p);
    }
  return box;
}

Canvas::Canvas(int width, int height, int supersampling, const BoundingBox& bounds, const View& view,
               const Rgb& background)
    : width_(width), height_(height), ss_(std::max(1, supersampling)), sw_(width * ss_), sh_(height * ss_) {
  eye_ = view.toward_eye.normalized();
  up_ = (view.up - view.up.dot(eye_) * eye_).normalized();
  right_ = up_.cross(eye_);
  center_ = bounds.center();
  // Fit the box's eight corners with a margin of 6% on each side.
  double half_w = 1e-9, half_h = 1e-9;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? bounds.max.x() : bounds.min.x(), (c & 2) ? bounds.max.y() : bounds.min.y(),
                      (c & 4) ? bounds.max.z() : bounds.min.z());
    half_w = std::max(half_w, std::abs((corner - center_).dot(right_)));
    half_h = std::max(half_h, std::abs((corner - center_).dot(up_)));
  }
  scale_ = 0.88 * std::min(0.5 * sw_ / half_w, 0.5 * sh_ / half_h);
  // A light above and to the left of the eye, so that faces square to the eye are not all alike.
  light_ = (eye_ + 0.45 * up_ - 0.35 * right_).normalized();
  depth_.assign(static_cast<std::size_t>(sw_) * sh_, -std::numeric_limits<float>::infinity());
  color_.assign(static_cast<std::size_t>(sw_) * sh_, background);
}

Vec3 Canvas::project(const Vec3& p) const {
  const Vec3 d = p - center_;
  return Vec3(0.5 * sw_ + scale_ * d.dot(right_), 0.5 * sh_ - scale_ * d.dot(up_), d.dot(eye_));
}

namespace {

Rgb shade(const Rgb& c, double intensity) {
  Rgb out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<std::uint8_t>(std::clamp(std::lround(c[k] * intensity), 0L, 255L));
  return out;
}

}  // namespace

void Canvas::draw_mesh(const Mesh& mesh, const std::vector<Rgb>& face_colors, const std::vector<Rgb>& vertex_colors,
                       const Rgb& color) {
  const bool per_face = face_colors.size() == mesh.faces.size() && !mesh.faces.empty();
  const bool per_vertex = !per_face && vertex_colors.size() == mesh.vertices.size() && !mesh.vertices.empty();
  std::vector<Vec3> screen(mesh.vertices.size());
  for (std::size_t v = 0; v < screen.size(); ++v) screen[v] = project(mesh.vertices[v]);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& face = mesh.faces[f];
    const Vec3 &a = screen[face[0]], &b = screen[face[1]], &c = screen[face[2]];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    // Screen y points down, so a face turned to the eye winds clockwise here (area < 0). The
    // meshes are closed and outward: faces turned away are hidden and skipped.
    if (area > -1e-12) continue;
    const Vec3 normal = (mesh.vertices[face[1]] - mesh.vertices[face[0]]).cross(mesh.vertices[face[2]] - mesh.vertices[face[0]]);
    const double n = normal.norm();
    if (n <= 0.0) continue;
    const double intensity = 0.32 + 0.68 * std::max(0.0, normal.dot(light_) / n);
    const Rgb flat = shade(per_face ? face_colors[f] : color, intensity);
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(sh_ - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    // Each weight is linear along a row, w = wx * x + w_row; the row's span is where all three are
    // >= 0, found directly, so a long sliver costs its rows, not its bounding box.
    const double inv = 1.0 / area;
    const double w0x = (b.y() - c.y()) * inv, w1x = (c.y() - a.y()) * inv;
    constexpr double eps = -1e-9;  // pixel centres on a shared edge belong to both faces: no cracks
    for (int y = y0; y <= y1; ++y) {
      const double py = y + 0.5;
      const double w0r = ((b.x()) * (c.y() - py) - (b.y() - py) * (c.x())) * inv;
      const double w1r = ((c.x()) * (a.y() - py) - (c.y() - py) * (a.x())) * inv;
      // w2 = 1 - w0 - w1
      const double w2x = -w0x - w1x, w2r = 1.0 - w0r - w1r;
      double lo = 0.0, hi = sw_ - 1.0;
      bool empty = false;
      for (const auto& [wx, wr] : {std::pair{w0x, w0r}, std::pair{w1x, w1r}, std::pair{w2x, w2r}}) {
        // wx * (x + 0.5) + wr >= eps
        if (std::abs(wx) < 1e-300) {
          if (wr < eps) empty = true;
          continue;
        }
        const double x = (eps - wr) / wx - 0.5;
        if (wx > 0) lo = std::max(lo, std::ceil(x));
        else hi = std::min(hi, std::floor(x));
      }
      if (empty || lo > hi) continue;
      for (int x = static_cast<int>(lo); x <= static_cast<int>(hi); ++x) {
        const double px = x + 0.5;
        const double w0 = w0x * px + w0r, w1 = w1x * px + w1r, w2 = 1.0 - w0 - w1;
        if (w0 < eps || w1 < eps || w2 < eps) continue;  // rounding at the span's ends
        const float z = static_cast<float>(w0 * a.z() + w1 * b.z() + w2 * c.z());
        const std::size_t at = static_cast<std::size_t>(y) * sw_ + x;
        if (z <= depth_[at]) continue;
        depth_[at] = z;
        if (per_vertex) {
          Rgb mixed;
          for (int k = 0; k < 3; ++k)
            mixed[k] = static_cast<std::uint8_t>(std::lround(w0 * vertex_colors[face[0]][k] + w1 * vertex_colors[face[1]][k] +
                                                             w2 * vertex_colors[face[2]][k]));
          color_[at] = shade(mixed, intensity);
        } else {
          color_[at] = flat;
        }
      }
    }
  }
}

void Canvas::draw_line(const Vec3& a, const Vec3& b, const Rgb& color, double width) {
  const Vec3 pa = project(a), pb = project(b);
  const double radius = 0.5 * width * ss_;
  const double length = std::hypot(pb.x() - pa.x(), pb.y() - pa.y());
  const int steps = std::max(1, static_cast<int>(std::ceil(length)));
  // A line slightly in front of the surface it runs on still shows: depth bias of one sample.
  const double bias = 1.0 / scale_;
  for (int s = 0; s <= steps; ++s) {
    const Vec3 p = pa + (pb - pa) * (static_cast<double>(s) / steps);
    for (int y = static_cast<int>(std::floor(p.y() - radius)); y <= static_cast<int>(std::ceil(p.y() + radius)); ++y)
      for (int x = static_cast<int>(std::floor(p.x() - radius)); x <= static_cast<int>(std::ceil(p.x() + radius)); ++x) {
        if (x < 0 || y < 0 || x >= sw_ || y >= sh_) continue;
        if (std::hypot(x + 0.5 - p.x(), y + 0.5 - p.y()) > radius) continue;
        const std::size_t at = static_cast<std::size_t>(y) * sw_ + x;
        if (p.z() + bias < depth_[at]) continue;
        color_[at] = color;
      }
  }
}

Image Canvas::resolve() const {
  Image image;
  image.width = width_;
  image.height = height_;
  image.rgb.resize(3 * static_cast<std::size_t>(width_) * height_);
  const int n = ss_ * ss_;
  // Row by row: the samples of one output row are summed in order of memory, then averaged.
  std::vector<int> sum(3 * static_cast<std::size_t>(width_));
  const auto* samples = reinterpret_cast<const std::uint8_t*>(color_.data());
  static_assert(sizeof(Rgb) == 3, "samples are packed RGB");
  for (int y = 0; y < height_; ++y) {
    std::fill(sum.begin(), sum.end(), 0);
    for (int dy = 0; dy < ss_; ++dy) {
      const std::uint8_t* row = samples + 3 * static_cast<std::size_t>(y * ss_ + dy) * sw_;
      for (int x = 0; x < width_; ++x)
        for (int dx = 0; dx < ss_; ++dx)
          for (int k = 0; k < 3; ++k) sum[3 * x + k] += row[3 * (x * ss_ + dx) + k];
    }
    std::uint8_t* out = image.rgb.data() + 3 * static_cast<std::size_t>(y) * width_;
    for (std::size_t i = 0; i < sum.size(); ++i) out[i] = static_cast<std::uint8_t>((sum[i] + n / 2) / n);
  }
  return image;
}

}  // namespace rotomill::report_internal
