// SPDX-License-Identifier: GPL-3.0-or-later
// Step frames, the stock cylinder and the workshop's one-line description of a step.
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/segmentation.h"

#include <cmath>
#include <sstream>

namespace rotomill {

Mat4 step_transform(int label, int side_count) {
  Mat4 t = Mat4::Identity();
  if (is_side_label(label, side_count)) {
    // R_x(theta) turns d = (0, sin theta, cos theta) into +Z (segmentation.h).
    const double theta = label_angle_deg(label, side_count) * M_PI / 180.0;
    const double c = std::cos(theta), s = std::sin(theta);
    t.block<3, 3>(0, 0) << 1, 0, 0, 0, c, -s, 0, s, c;
  } else if (label == top_label(side_count)) {
    t.block<3, 3>(0, 0) << 0, 0, -1, 0, 1, 0, 1, 0, 0;  // quarter turn about Y: +X -> +Z
  } else if (label == bottom_label(side_count)) {
    t.block<3, 3>(0, 0) << 0, 0, 1, 0, 1, 0, -1, 0, 0;  // quarter turn about Y: -X -> +Z
  } else {
    throw Error("step_transform: label out of range");
  }
  return t;
}

Mesh stock_cylinder(const StockOptions& stock, int segments) {
  if (segments < 16 || !(stock.diameter > 0.0) || !(stock.length > 0.0))
    throw InputError("stock: the cylinder needs a positive diameter and length and at least 16 segments");
  const double r = 0.5 * stock.diameter, a = 0.5 * stock.length;
  Mesh m;
  for (int side = 0; side < 2; ++side)
    for (int i = 0; i < segments; ++i) {
      // Half a segment off the axes: no stock vertex on the planes y = 0 or z = 0 of the step frames.
      const double phi = 2.0 * M_PI * (i + 0.5) / segments;
      m.vertices.emplace_back(side == 0 ? -a : a, r * std::cos(phi), r * std::sin(phi));
    }
  const int left_centre = m.num_vertices();
  m.vertices.emplace_back(-a, 0.0, 0.0);
  const int right_centre = m.num_vertices();
  m.vertices.emplace_back(a, 0.0, 0.0);
  for (int i = 0; i < segments; ++i) {
    const int next = (i + 1) % segments;
    const int l0 = i, l1 = next, r0 = segments + i, r1 = segments + next;
    m.faces.push_back({l0, r1, r0});
    m.faces.push_back({l0, l1, r1});
    m.faces.push_back({right_centre, r0, r1});
    m.faces.push_back({left_centre, l1, l0});
  }
  return m;
}

const char* step_kind_name(StepKind kind) {
  switch (kind) {
    case StepKind::side: return "side";
    case StepKind::top: return "top";
    case StepKind::bottom: return "bottom";
    case StepKind::mold: return "mold";
  }
  return "side";
}

std::string setup_line(const FabricationStep& step, FirstEnd first_end) {
  std::ostringstream line;
  const std::string target = step.name + "_target.stl", stock = step.name + "_stock.stl";
  switch (step.kind) {
    case StepKind::side:
      line << "rotate A to " << step.a_deg << " deg, mill " << target << " from stock " << stock;
      break;
    case StepKind::top:
    case StepKind::bottom: {
      const bool first = (step.kind == StepKind::top) == (first_end == FirstEnd::top);
      line << "take the part off the rotary axis, stand it with its " << (step.kind == StepKind::top ? "+X" : "-X")
           << " end up " << (first ? "(held by the stock left at the other end)" : "in the mold")
           << ", mill " << target << " from stock " << stock;
      break;
    }
    case StepKind::mold:
      line << "mill the mold " << step.name << ".stl from a separate block; it holds the finished "
           << (first_end == FirstEnd::top ? "+X" : "-X") << " end for the last step";
      break;
  }
  return line.str();
}

}  // namespace rotomill
