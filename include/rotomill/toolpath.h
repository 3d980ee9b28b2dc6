// RotoMill module "toolpath": holder-safe roughing and finishing tool paths for every step, in the
// step's frame (tool from +Z; side steps keep the rotary axis on X through the origin).
//
// Each step is planned on height maps seen from +Z: the material as it stands (the top of the
// step's stock, lowered by every pass as it is planned), the target, and the tool-tip heights
// that keep each section of the tool assembly (machine.h) out of what it may not touch:
//   * roughing (T1): z-level clearing of stock minus target, leaving `stock_allowance`; passes
//     one way (climb milling with a clockwise spindle), entries from open air or by ramps, links
//     lifted over the material, the holder kept above the material as it stands at that level;
//   * finishing (T2): a raster over the surface the step exposes, step-over from the scallop
//     height, drop-cutter against the target; the sections wider than the cutter are kept out of
//     the material the roughing left, and where the neck would meet a wall's allowance taller than
//     the flutes the tool comes down onto the node from above, flutes first.
// No tool position lets a non-cutting section touch material or any section enter a held zone;
// what the assembly cannot reach is left and measured (area, volume, thickest), never gouged.
// Method: docs/toolpath.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/fabrication.h"
#include "rotomill/machine.h"
#include "rotomill/progress.h"
#include "rotomill/simulation.h"
#include "rotomill/types.h"

#include <functional>
#include <string>
#include <vector>

namespace rotomill {

struct ToolpathOptions {
  double stock_allowance = 0.3;     // mm roughing leaves on the target (--stock-allowance)
  double scallop = 0.01;            // mm cusp height between finishing passes: sets their step-over (--scallop)
  double finish_margin = 0.5;       // mm the finishing raster reaches beyond the surface the step exposes
  double roughing_grid = 0.4;       // mm, largest spacing of the roughing height maps; the one taken divides T1's step-over (below 2 x the allowance: nothing is gouged between nodes)
  double finishing_grid = 0.1;      // mm spacing of the finishing height maps and of the points along a pass
  double link_clearance = 1.0;      // mm links keep above the material as it stands
  double stay_down_length = 40.0;   // mm: roughing moves between passes of a level at the level, through what it cleared, up to this long (0: always link over the material)
  double simplify_tolerance = 0.003; // mm: a finishing pass is drawn as lines that stay within this above the exact tip heights
  int finishing_rest_rasters = 8;   // rasters after the first, each over the nodes whose tip the flutes' cuts before it let come lower (terraces beside the neck)
  double finishing_walk = 3.0;      // mm: a finishing pass goes on to the next over the surface, not up and over, when it starts this close
  double min_cut_depth = 0.02;      // mm: material thinner than this under a pass is not worth a pass
  double material_resolution = 0.1;  // mm voxels of the material as the programs before a step really leave it (as fine as verify --gcode: a thinner wall would slip between coarser voxels)
};

enum class MoveKind { rapid, feed };

// One straight move of the tool tip to `tip` (step frame, mm).
struct Move {
  MoveKind kind = MoveKind::feed;
  Vec3 tip = Vec3::Zero();
  double feed = 0.0;  // mm/min for feed moves, 0 for rapids
};

struct Toolpath {
  std::string operation;           // "roughing" or "finishing"
  int tool = 1;                    // ToolAssembly::number
  std::vector<Move> moves;         // starts and ends at the step's safe height
  double cut_length = 0.0;         // mm of feed moves
  double rapid_length = 0.0;       // mm of rapid moves
  double slot_length = 0.0;        // mm of roughing passes that engage the full width (first pass into closed material)
  double ramp_length = 0.0;        // mm of ramped entries
  int passes = 0;                  // cutting passes
  int plunges = 0;                 // finishing: nodes come down onto from above (beside walls taller than the flutes)
};

// Surface of the step's target that the tool assembly cannot reach (left standing, never gouged).
struct Unreached {
  double area = 0.0;       // mm2 of the finishing region (projected) where the finisher stays above the target by more than the scallop
  double volume = 0.0;     // mm3 left above the target there
  double max_depth = 0.0;  // mm, thickest
  double stick_out_needed = 0.0;  // mm: the finisher's stick-out at which its holder would clear the material over all of the exposed surface
};

struct StepToolpaths {
  int step_index = 0;              // FabricationStep::index
  std::string name;                // FabricationStep::name
  StepKind kind = StepKind::side;
  double a_deg = 0.0;              // rotary angle of side steps
  Mat4 machine_to_step = Mat4::Identity();
  double safe_z = 0.0;             // step frame, mm: retract height, above the stock by the machine's safe clearance
  std::vector<Toolpath> paths;     // roughing, then finishing
  Unreached unreached;             // finishing's reach
  double roughing_left_max = 0.0;  // mm: thickest material the roughing leaves above target + allowance
  std::vector<std::string> warnings;
  HeightMap removal;               // step frame: lowest surface the flutes reach over each node of the finishing grid (1e6 where they never pass)
};

// The tool paths of one step (side, top, bottom or mold) from `stock` (step frame). `material`,
// when given, is the material as the programs before this step really leave it (voxels, machine
// frame): the paths keep out of whichever of the two stands higher, so that what an earlier step
// could not reach is met as material, not as air. `zones` are in the machine frame and apply to
// side steps. `model_to_keep`, when given, is a solid (machine frame, closed and outward: the model) that
// no flute cuts into, whatever the target: where the plan's target strays inside the model, the
// paths leave the model's surface standing. What the assembly cannot reach is reported in the
// result. Deterministic.
[[nodiscard]] StepToolpaths plan_step_toolpaths(const FabricationStep& step, const Mesh& stock, const ToolSet& tools,
                                                const Machine& machine, const std::vector<HeldZone>& zones,
                                                double stock_radius, const ToolpathOptions& options,
                                                const VoxelGrid* material = nullptr, const Mesh* model_to_keep = nullptr);

// The tool paths of every step, in milling order, each from the material the steps before it
// leave: `material` (voxels, machine frame) starts as the stock and is cut by each step's
// removal surface in turn (mold steps are cut from their own `stocks[s]` and leave it alone).
// `stocks[s]` is the step's stock mesh (step frame). `step_done` is called after each step.
// `model_to_keep` as for plan_step_toolpaths (mold steps ignore it). The same result as
// plan_step_toolpaths step by step; deterministic.
[[nodiscard]] std::vector<StepToolpaths> plan_toolpaths(const std::vector<FabricationStep>& steps,
                                                        const std::vector<const Mesh*>& stocks, const ToolSet& tools,
                                                        const Machine& machine, const std::vector<HeldZone>& zones,
                                                        double stock_radius, const ToolpathOptions& options,
                                                        VoxelGrid& material, const std::function<void()>& step_done = {},
                                                        const Mesh* model_to_keep = nullptr);

// Finishing step-over of a ball (or the corner of a flat) of `radius` for a cusp of `scallop`, mm.
[[nodiscard]] double scallop_step_over(double radius, double scallop);

// Estimated run time of a path, seconds: feed moves at their feed, rapids at the machine's rapid.
[[nodiscard]] double estimated_seconds(const Toolpath& path, const Machine& machine);

}  // namespace rotomill
