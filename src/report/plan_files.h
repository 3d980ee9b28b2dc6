// Module "report", internal: the plan's files as the report reads them. Nothing is recomputed
// here; the meshes are read as written and the JSON documents kept whole.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/report.h"
#include "rotomill/types.h"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rotomill::report_internal {

// segmentation.ply: the segmented part in the machine frame with its per-face data.
struct SegmentedModel {
  Mesh mesh;
  std::vector<int> chart, label;
  std::vector<double> saliency;  // per face in [0,1]; empty for plans written before it was stored
  std::vector<Rgb> colors;       // per face, as the plan coloured them (by chart)
};

// One step of plan.json "steps" with its meshes, in the step's own frame (tool from +Z).
struct StepMeshes {
  int index = 0;
  std::string kind, name;  // name: the target file's stem without "_target", e.g. "02_side_A90"
  Mesh stock, target;      // stock empty for the mold, or when it is an earlier step's target:
  int stock_from = -1;     // the step whose target this stock is (plan-json.md: a step's target is
                           // the next step's stock), moved into this frame; -1: `stock` itself
  Eigen::Matrix4d machine_to_step = Eigen::Matrix4d::Identity();
};

// verify_deviation.ply (or verify_gcode_deviation.ply): the model with a per-vertex deviation.
struct DeviationModel {
  std::filesystem::path file;
  Mesh mesh;
  std::vector<float> deviation;  // mm, + material left, - gouge
  std::vector<Rgb> colors;       // per vertex, as verify coloured them
};

// The cutting moves of one program step, in that step's frame (the program's coordinates less
// its work offset), as polylines of points; each polyline is one run of consecutive cuts.
struct StepPaths {
  std::string program, step;  // plan.json programs[i].name and programs[i].steps[j].name
  int step_index = -1;        // index into ReportPlan::steps, -1 when no step matches
  std::vector<std::vector<Vec3>> cuts;
  std::size_t points = 0;
};

struct ReportPlan {
  std::filesystem::path dir;
  nlohmann::ordered_json plan;                   // plan.json as written
  std::optional<nlohmann::ordered_json> verify;  // verify.json when present
  std::optional<nlohmann::ordered_json> verify_gcode;
  SegmentedModel segmentation;
  std::vector<StepMeshes> steps;
  std::optional<DeviationModel> deviation;
  Mesh model;                    // the validated input in the machine frame (the brush paints its vertices); may be empty
  std::vector<StepPaths> paths;  // empty without programs
  std::vector<std::string> notes;  // what could not be read and is left out of the report
};

// Reads everything the report shows. Throws InputError naming the file when plan.json is
// missing, unparsable or not a RotoMill plan, or when segmentation.ply or a listed step file
// cannot be read; the optional files (verify, programs, the input mesh) only add notes.
// What `sources` holds is taken from memory instead (checked against plan.json's names and counts;
// whatever does not match is read from the files).
[[nodiscard]] ReportPlan read_report_plan(const std::filesystem::path& dir, const ReportOptions& options,
                                          const ReportSources& sources = {});

// The stock of `step` in its frame (read, or the earlier target moved); empty for the mold.
[[nodiscard]] Mesh stock_of(const std::vector<StepMeshes>& steps, std::size_t step);

// Step frame -> machine frame for the step's meshes.
[[nodiscard]] Mesh to_machine_frame(const Mesh& mesh, const Eigen::Matrix4d& machine_to_step);

}  // namespace rotomill::report_internal
