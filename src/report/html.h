// Module "report", internal: the report page, one self-contained HTML file.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "report/plan_files.h"

#include <string>
#include <vector>

namespace rotomill::report_internal {

// The page: three.js and the page's script and style inline, the plan's documents and the
// display meshes as one JSON block, and the tables as HTML. `images` are the pictures' names
// under images/ (listed, not loaded). Deterministic for the same plan files.
[[nodiscard]] std::string build_page(const ReportPlan& plan, const ReportOptions& options,
                                     const std::vector<std::string>& images);

}  // namespace rotomill::report_internal
