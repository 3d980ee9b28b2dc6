// SPDX-License-Identifier: GPL-3.0-or-later
#include "support/hard_cases.h"

#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "support/shapes.h"

#include <cmath>

namespace rotomill::test {

namespace {

Mesh moved(Mesh mesh, const Vec3& offset) {
  for (Vec3& p : mesh.vertices) p += offset;
  return mesh;
}

// A capsule of radius r whose axis runs from a to b.
Mesh capsule_between(const Vec3& a, const Vec3& b, double r) {
  return moved(make_capsule(b - a, r, (b - a).norm(), 32, 8), 0.5 * (a + b));
}

Mesh joined(const std::vector<Mesh>& parts, const std::string& what) {
  Mesh result = parts.front();
  for (std::size_t i = 1; i < parts.size(); ++i) result = mesh_union(result, parts[i], what);
  return result;
}

}  // namespace

Mesh make_quadruped() {
  std::vector<Mesh> parts;
  parts.push_back(capsule_between(Vec3(-25, 0, 30), Vec3(25, 0, 30), 12));  // body
  for (const double x : {-24.0, 22.0})
    for (const double y : {-7.0, 7.0}) parts.push_back(capsule_between(Vec3(x, y, 31), Vec3(x + 1.5, y, 3), 4.2));
  parts.push_back(capsule_between(Vec3(30, 0, 36), Vec3(40, 0, 48), 6));  // neck
  parts.push_back(moved(make_sphere(Vec3::Zero(), 9, 32, 16), Vec3(44, 0, 52)));  // head
  return joined(parts, "hard case quadruped");
}

Mesh make_arm_across_chest() {
  std::vector<Mesh> parts;
  parts.push_back(capsule_between(Vec3(0, 0, -25), Vec3(0, 0, 25), 13));  // torso
  parts.push_back(moved(make_sphere(Vec3::Zero(), 9, 32, 16), Vec3(0, 0, 47)));  // head
  parts.push_back(capsule_between(Vec3(0, 0, 36), Vec3(0, 0, 40), 5));  // neck
  // Right arm: the upper arm hangs at the side, the forearm comes across the chest, 4 in front of it.
  parts.push_back(capsule_between(Vec3(15, 0, 20), Vec3(16, -4, 0), 4.5));
  parts.push_back(capsule_between(Vec3(16, -4, 0), Vec3(2, -21, 6), 4.0));
  parts.push_back(capsule_between(Vec3(2, -21, 6), Vec3(-11, -20, 10), 3.8));
  // Left arm, down at the side.
  parts.push_back(capsule_between(Vec3(-15, 0, 20), Vec3(-17, 1, -10), 4.5));
  return joined(parts, "hard case arm across chest");
}

Mesh make_deep_fold() {
  Mesh block = make_subdivided_box(Vec3(-30, -20, -20), Vec3(30, 20, 20), 12);
  // The slot: 4 wide, 20 deep, across the top (along y), a little off the middle.
  block = mesh_difference(block, make_box(Vec3(3, -25, 0), Vec3(7, 25, 25)), "hard case deep fold (slot)");
  // The groove: a cylinder of radius 5 along x, its axis 3 inside the -y side (an undercut: the
  // groove is 8 wide at the side, 10 inside).
  block = mesh_difference(block, make_cylinder(Vec3(0, -17, -6), Vec3::UnitX(), 5, 70, 32, 8),
                          "hard case deep fold (groove)");
  return block;
}

std::vector<std::string> hard_case_names() { return {"quadruped", "arm_across_chest", "deep_fold"}; }

Mesh make_hard_case(const std::string& name) {
  if (name == "quadruped") return make_quadruped();
  if (name == "arm_across_chest") return make_arm_across_chest();
  if (name == "deep_fold") return make_deep_fold();
  throw Error("no hard case named " + name);
}

}  // namespace rotomill::test
