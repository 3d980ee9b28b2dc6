// Private to the pipeline: the tool paths of a plan, grouped into one program per set-up, and
// their outputs (DIR/gcode/, plan.json "programs", the setup sheet's part on them).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/pipeline.h"
#include "rotomill/post.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace rotomill::pipeline_internal {

// Plans every step's tool paths (in parallel; deterministic) and groups them: all side steps in
// one program, each end its own, the mold its own, in milling order ("01_sides", "02_top", ...).
// No flute cuts into `model` (machine frame), where the plan's restored part strays inside it.
[[nodiscard]] std::vector<SetupProgram> plan_programs(const FabricationPlan& plan, const Mesh& model,
                                                      const StockOptions& stock, const PlanOptions& options,
                                                      Progress& progress);

// Estimated run time of a program, seconds: its paths, its A indexes and its tool changes.
[[nodiscard]] double program_seconds(const SetupProgram& program, const Machine& machine);

// File of a program for a post, relative to the plan directory ("gcode/01_sides.ngc").
[[nodiscard]] std::string program_file(const SetupProgram& program, Dialect dialect);

// Writes DIR/gcode/ with every program in every post of options.posts, under a temporary name
// renamed into place (replacing an older one). Throws IoError.
void write_programs(const std::vector<SetupProgram>& programs, const PlanOptions& options,
                    const std::filesystem::path& directory);

// plan.json's "machine", "tools" and "programs" (docs/plan-json.md).
[[nodiscard]] nlohmann::ordered_json programs_json(const std::vector<SetupProgram>& programs, const PlanOptions& options);

// The setup sheet's part on the programs: work zeros, tools, run times, what is left.
[[nodiscard]] std::string programs_sheet(const std::vector<SetupProgram>& programs, const PlanOptions& options);

}  // namespace rotomill::pipeline_internal
