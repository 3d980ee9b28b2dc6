// Module "report", internal: the PNG pictures of a plan (docs/report.md lists them).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "report/plan_files.h"
#include "report/png.h"

#include <string>
#include <utility>
#include <vector>

namespace rotomill::report_internal {

// (file name, picture) in a fixed order: the segmentation from A 0, 90, 180, 270 and from both
// ends, each step's target in its own frame, the final part, and the deviation when verified.
[[nodiscard]] std::vector<std::pair<std::string, Image>> render_pictures(const ReportPlan& plan,
                                                                        const ReportOptions& options);

}  // namespace rotomill::report_internal
