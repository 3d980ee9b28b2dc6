// RotoMill: normalisation of the model into the stock, in the machine frame.
// Machine frame: the rotation axis is the X axis through the origin; the stock is a cylinder of
// the given diameter and length centred at the origin.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <vector>

namespace rotomill {

struct StockOptions {
  double diameter = 60.0;  // cylinder diameter, mm (--stock-diameter)
  double length = 100.0;   // cylinder length along X, mm (--stock-length)
  double margin = 1.0;     // clearance kept to the cylinder surface and to both ends, mm (--stock-margin)
};

enum class ScaleMode {
  fit_stock,     // largest uniform scale that fits the stock (default)
  model_length,  // the model's extent along the axis becomes ScaleOptions::model_length mm (--model-length)
  none,          // input units are millimetres (--no-scale)
};

struct ScaleOptions {
  ScaleMode mode = ScaleMode::fit_stock;
  double model_length = 0.0;  // mm, for ScaleMode::model_length
};

// The model's silhouette about an axis, computed from its convex hull.
struct AxisExtent {
  double length = 0.0;      // extent along the axis (input units)
  double radius = 0.0;      // radius of the smallest circle enclosing the projection (input units)
  Vec3 center = Vec3::Zero();  // centre of that circle and of the axial extent (input coordinates)
};

// How the model sits in the stock for one axis.
struct Placement {
  Mat4 transform = Mat4::Identity();  // input coordinates -> machine frame (rotate, scale, centre)
  double scale = 1.0;                 // uniform scale factor (mm per input unit)
  double model_length = 0.0;          // extent along X in the machine frame, mm
  double model_radius = 0.0;          // largest distance from the X axis, mm
  double radial_clearance = 0.0;      // stock radius - model radius, mm (>= margin when it fits)
  double axial_clearance = 0.0;       // per end: (stock length - model length) / 2, mm
  bool fits = false;                  // clearances respect the margin
};

// Precomputes the convex-hull points of `mesh` (CGAL), so that per-axis fit tests are cheap.
class StockFitter {
 public:
  StockFitter(const Mesh& mesh, const StockOptions& stock, const ScaleOptions& scale);

  // Length and enclosing radius of the model about unit axis d.
  [[nodiscard]] AxisExtent extent(const Vec3& d) const;
  // Placement for axis d: rotation taking d to +X, scale by the mode, centring on the axis.
  [[nodiscard]] Placement place(const Vec3& d) const;
  // True when the model fits along d at the requested scale.
  [[nodiscard]] bool fits(const Vec3& d) const { return place(d).fits; }
  // Largest model length (mm along the axis) that would fit for axis d.
  [[nodiscard]] double max_model_length(const Vec3& d) const;
  [[nodiscard]] const std::vector<Vec3>& hull_points() const { return hull_; }

 private:
  std::vector<Vec3> hull_;
  StockOptions stock_;
  ScaleOptions scale_;
};

// Vertices of the convex hull of `points` (CGAL quickhull).
[[nodiscard]] std::vector<Vec3> convex_hull_points(const std::vector<Vec3>& points);
// Indices (ascending) of the points that are vertices of their convex hull.
[[nodiscard]] std::vector<int> convex_hull_vertex_indices(const std::vector<Vec3>& points);

// Proper rotation taking unit vector d to +X (the minimal rotation; a half turn about Z for -X).
[[nodiscard]] Mat3 rotation_to_x(const Vec3& d);

// Smallest enclosing circle of 2D points (Welzl, deterministic shuffle): centre and radius.
struct Circle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
};
[[nodiscard]] Circle smallest_enclosing_circle(std::vector<Eigen::Vector2d> points);

}  // namespace rotomill
