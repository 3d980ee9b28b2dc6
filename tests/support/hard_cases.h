// Hard cases for the segmentation (issue 18), built from primitives with exact Booleans: the
// shapes that make a real model hard (legs under a body, an arm across a chest, a deep fold),
// with nothing else in the way. Each is one closed, outward solid.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <string>
#include <vector>

namespace rotomill::test {

// A four-legged animal: a capsule body (80 long), four legs under it, a neck and a head.
Mesh make_quadruped();
// A standing figure whose forearm lies across its chest with a gap behind it (a fold the
// forearm hides from the front), a head on top.
Mesh make_arm_across_chest();
// A block (60 x 40 x 40) with a narrow slot 4 wide and 20 deep across its top, and a
// undercut groove along one side.
Mesh make_deep_fold();

// The names of the hard cases, and the shape of one of them by name (throws on an unknown name).
std::vector<std::string> hard_case_names();
Mesh make_hard_case(const std::string& name);

}  // namespace rotomill::test
