// SPDX-License-Identifier: GPL-3.0-or-later
// The outer envelope of a messy closed surface (--repair): a narrow-band level set with OpenVDB,
// whose sign comes from a flood from outside, so that surfaces crossing themselves, overlapping
// shells and pockets closed off inside all become one solid; its zero surface meshed back.
#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <mutex>

namespace rotomill {

Mesh outer_envelope(const Mesh& mesh, double voxel) {
  static std::once_flag initialised;
  std::call_once(initialised, [] { openvdb::initialize(); });
  if (!(voxel > 0.0)) throw Error("outer_envelope: the voxel size must be positive");
  std::vector<openvdb::Vec3s> points;
  points.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices)
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces)
    triangles.emplace_back(static_cast<openvdb::Index32>(f[0]), static_cast<openvdb::Index32>(f[1]),
                           static_cast<openvdb::Index32>(f[2]));
  const openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxel);
  const openvdb::FloatGrid::Ptr grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*transform, points, triangles, 3.0f);
  std::vector<openvdb::Vec3s> out_points;
  std::vector<openvdb::Vec3I> out_triangles;
  std::vector<openvdb::Vec4I> out_quads;
  openvdb::tools::volumeToMesh(*grid, out_points, out_triangles, out_quads, 0.0, 0.0);
  Mesh envelope;
  envelope.vertices.reserve(out_points.size());
  for (const openvdb::Vec3s& p : out_points) envelope.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const openvdb::Vec3I& t : out_triangles)
    envelope.faces.push_back({static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2])});
  for (const openvdb::Vec4I& q : out_quads) {
    envelope.faces.push_back({static_cast<int>(q[0]), static_cast<int>(q[1]), static_cast<int>(q[2])});
    envelope.faces.push_back({static_cast<int>(q[0]), static_cast<int>(q[2]), static_cast<int>(q[3])});
  }
  if (signed_volume(envelope) < 0.0) flip_orientation(envelope);
  return envelope;
}

}  // namespace rotomill
