// SPDX-License-Identifier: GPL-3.0-or-later
// Fit of the model into the cylindrical stock for a given axis.
#include "rotomill/placement.h"

#include "rotomill/errors.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace rotomill {

Mat3 rotation_to_x(const Vec3& d_in) {
  const Vec3 d = d_in.normalized();
  const Vec3 x = Vec3::UnitX();
  const double c = d.dot(x);
  if (c < -1.0 + 1e-12) return Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitZ()).toRotationMatrix();
  return Eigen::Quaterniond::FromTwoVectors(d, x).toRotationMatrix();
}

namespace {

using Vec2 = Eigen::Vector2d;

Circle circle_from(const Vec2& a, const Vec2& b) { return {0.5 * (a + b), 0.5 * (a - b).norm()}; }

Circle circle_from(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 ab = b - a, ac = c - a;
  const double d = 2.0 * (ab.x() * ac.y() - ab.y() * ac.x());
  if (std::abs(d) < 1e-300) {  // collinear: the circle on the farthest pair
    Circle best = circle_from(a, b);
    for (const Circle& k : {circle_from(a, c), circle_from(b, c)})
      if (k.radius > best.radius) best = k;
    return best;
  }
  const double ab2 = ab.squaredNorm(), ac2 = ac.squaredNorm();
  const Vec2 center = a + Vec2(ac.y() * ab2 - ab.y() * ac2, ab.x() * ac2 - ac.x() * ab2) / d;
  return {center, (center - a).norm()};
}

bool inside(const Circle& c, const Vec2& p) { return (p - c.center).norm() <= c.radius * (1.0 + 1e-12) + 1e-12; }

}  // namespace

Circle smallest_enclosing_circle(std::vector<Vec2> points) {
  if (points.empty()) return {};
  // Welzl's algorithm in its iterative form; expected linear time after a shuffle. A fixed seed
  // and our own Fisher-Yates keep the result identical on every platform.
  std::mt19937_64 random(0x5eedULL);
  for (std::size_t i = points.size(); i > 1; --i) std::swap(points[i - 1], points[random() % i]);
  Circle c{points[0], 0.0};
  for (std::size_t i = 1; i < points.size(); ++i) {
    if (inside(c, points[i])) continue;
    c = {points[i], 0.0};
    for (std::size_t j = 0; j < i; ++j) {
      if (inside(c, points[j])) continue;
      c = circle_from(points[i], points[j]);
      for (std::size_t k = 0; k < j; ++k)
        if (!inside(c, points[k])) c = circle_from(points[i], points[j], points[k]);
    }
  }
  return c;
}

StockFitter::StockFitter(const Mesh& mesh, const StockOptions& stock, const ScaleOptions& scale)
    : hull_(convex_hull_points(mesh.vertices)), stock_(stock), scale_(scale) {
  if (!(stock.diameter > 0.0) || !(stock.length > 0.0)) throw InputError("stock diameter and length must be positive");
  if (!(stock.margin >= 0.0)) throw InputError("stock margin must be non-negative");
  if (2.0 * stock.margin >= stock.diameter / 2.0 || 2.0 * stock.margin >= stock.length)
    throw InputError("stock margin leaves no room in the stock");
  if (scale.mode == ScaleMode::model_length && !(scale.model_length > 0.0))
    throw InputError("--model-length must be positive");
}

AxisExtent StockFitter::extent(const Vec3& d) const {
  const Mat3 rotation = rotation_to_x(d);
  std::vector<Eigen::Vector2d> projected;
  projected.reserve(hull_.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3& p : hull_) {
    const Vec3 q = rotation * p;
    lo = std::min(lo, q.x());
    hi = std::max(hi, q.x());
    projected.emplace_back(q.y(), q.z());
  }
  const Circle circle = smallest_enclosing_circle(std::move(projected));
  AxisExtent e;
  e.length = hi - lo;
  e.radius = circle.radius;
  e.center = rotation.transpose() * Vec3(0.5 * (lo + hi), circle.center.x(), circle.center.y());
  return e;
}

double StockFitter::max_model_length(const Vec3& d) const {
  const AxisExtent e = extent(d);
  const double radius_room = stock_.diameter / 2.0 - stock_.margin;
  const double length_room = stock_.length - 2.0 * stock_.margin;
  if (e.radius <= 0.0) return length_room;
  return std::min(length_room, radius_room * e.length / e.radius);
}

Placement StockFitter::place(const Vec3& d) const {
  const AxisExtent e = extent(d);
  const double radius_room = stock_.diameter / 2.0 - stock_.margin;
  const double length_room = stock_.length - 2.0 * stock_.margin;
  Placement p;
  switch (scale_.mode) {
    case ScaleMode::fit_stock:
      p.scale = std::min(e.radius > 0.0 ? radius_room / e.radius : std::numeric_limits<double>::infinity(),
                         e.length > 0.0 ? length_room / e.length : std::numeric_limits<double>::infinity());
      break;
    case ScaleMode::model_length:
      p.scale = e.length > 0.0 ? scale_.model_length / e.length : 1.0;
      break;
    case ScaleMode::none:
      p.scale = 1.0;
      break;
  }
  const Mat3 rotation = rotation_to_x(d);
  p.transform.setIdentity();
  p.transform.topLeftCorner<3, 3>() = p.scale * rotation;
  p.transform.topRightCorner<3, 1>() = -p.scale * (rotation * e.center);
  p.model_length = p.scale * e.length;
  p.model_radius = p.scale * e.radius;
  p.radial_clearance = stock_.diameter / 2.0 - p.model_radius;
  p.axial_clearance = 0.5 * (stock_.length - p.model_length);
  // A relative tolerance absorbs the rounding of the scale computed to touch the margin exactly.
  const double tol = 1e-9 * std::max(stock_.diameter, stock_.length);
  p.fits = p.radial_clearance + tol >= stock_.margin && p.axial_clearance + tol >= stock_.margin;
  return p;
}

}  // namespace rotomill
