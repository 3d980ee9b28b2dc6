// Module "report", internal: a small software rasteriser for the PNG pictures. Orthographic
// views, a z-buffer, flat or per-vertex colours shaded by a light near the eye, lines with depth,
// supersampled and box-filtered. No display, no GPU, the same pixels on every machine.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "report/png.h"
#include "rotomill/types.h"

#include <vector>

namespace rotomill::report_internal {

// Where the eye looks from (unit vector from the scene towards the eye) and which way is up.
struct View {
  Vec3 toward_eye = Vec3::UnitZ();
  Vec3 up = Vec3::UnitY();
};

class Canvas {
 public:
  // A picture of width x height pixels that frames the box `bounds` seen from `view`.
  Canvas(int width, int height, int supersampling, const BoundingBox& bounds, const View& view, const Rgb& background);

  // Draws `mesh` with one colour per face (face_colors.size() == #F), or per vertex
  // (vertex_colors.size() == #V, interpolated), or all in `color` when both are empty.
  void draw_mesh(const Mesh& mesh, const std::vector<Rgb>& face_colors, const std::vector<Rgb>& vertex_colors,
                 const Rgb& color = {200, 200, 200});
  // Draws a segment `width` output pixels wide, hidden where a surface is in front of it.
  void draw_line(const Vec3& a, const Vec3& b, const Rgb& color, double width);

  // The picture, each output pixel the mean of its samples.
  [[nodiscard]] Image resolve() const;

 private:
  [[nodiscard]] Vec3 project(const Vec3& p) const;  // sample-space x, y (down) and depth toward the eye

  int width_, height_, ss_, sw_, sh_;
  Vec3 right_, up_, eye_;
  Vec3 center_;
  double scale_ = 1.0;  // samples per mm
  Vec3 light_;
  std::vector<float> depth_;
  std::vector<Rgb> color_;
};

// The bounding box of some meshes.
[[nodiscard]] BoundingBox bounds_of(const std::vector<const Mesh*>& meshes);

}  // namespace rotomill::report_internal
