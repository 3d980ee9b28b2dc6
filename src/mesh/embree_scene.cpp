// SPDX-License-Identifier: GPL-3.0-or-later
#include "mesh/embree_scene.h"

#include "rotomill/errors.h"

#include <string>

namespace rotomill {

EmbreeTriangleScene::EmbreeTriangleScene(const Mesh& mesh, RTCBuildQuality quality, const char* what) {
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw Error(std::string(what) + ": cannot create the Embree device");
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, quality);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    for (int c = 0; c < 3; ++c) vertices[3 * v + c] = static_cast<float>(mesh.vertices[v][c]);
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.faces.size()));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) indices[3 * f + c] = static_cast<unsigned>(mesh.faces[f][c]);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
}

EmbreeTriangleScene::~EmbreeTriangleScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

}  // namespace rotomill
