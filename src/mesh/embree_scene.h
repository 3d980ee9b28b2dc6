// Private helper of the stages that query a mesh with Embree 3 (visibility's rays, the nearest
// points of details): the mesh as one committed triangle scene on its own device.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <embree3/rtcore.h>

namespace rotomill {

// Owns an Embree device and a scene holding `mesh`'s triangles (float copies of the vertices).
// `what` names the caller in the error thrown when Embree cannot start.
class EmbreeTriangleScene {
 public:
  EmbreeTriangleScene(const Mesh& mesh, RTCBuildQuality quality, const char* what);
  ~EmbreeTriangleScene();
  EmbreeTriangleScene(const EmbreeTriangleScene&) = delete;
  EmbreeTriangleScene& operator=(const EmbreeTriangleScene&) = delete;

  [[nodiscard]] RTCScene scene() const { return scene_; }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

}  // namespace rotomill
