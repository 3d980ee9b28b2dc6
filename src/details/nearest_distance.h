// Private helper shared by the stages that measure distances to a mesh (Embree point queries in
// distance_embree.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <vector>

namespace rotomill::details_internal {

// Distance from each point to the nearest point of `mesh` (which must have faces).
std::vector<double> nearest_distances(const Mesh& mesh, const std::vector<Vec3>& points);
// The nearest point of `mesh` (which must have faces) to each point.
std::vector<Vec3> nearest_points(const Mesh& mesh, const std::vector<Vec3>& points);
// The face of `mesh` nearest to each point (-1 when `mesh` has no face that is not degenerate).
std::vector<int> nearest_faces(const Mesh& mesh, const std::vector<Vec3>& points);

}  // namespace rotomill::details_internal
