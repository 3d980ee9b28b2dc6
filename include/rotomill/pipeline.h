// RotoMill: the planning pipeline as the paper's Figure 1 chains it, one stage after another, with
// plain data between the stages.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/axis.h"
#include "rotomill/boundary_smoothing.h"
#include "rotomill/charts.h"
#include "rotomill/details.h"
#include "rotomill/fabrication.h"
#include "rotomill/machine.h"
#include "rotomill/post.h"
#include "rotomill/toolpath.h"
#include "rotomill/mesh.h"
#include "rotomill/placement.h"
#include "rotomill/prefilter.h"
#include "rotomill/progress.h"
#include "rotomill/saliency.h"
#include "rotomill/segmentation.h"
#include "rotomill/types.h"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace rotomill {

struct PlanOptions {
  ValidationOptions validation;  // --repair, --largest-component
  PrefilterOptions prefilter;    // --smooth-iterations, --remesh-edge (mm)
  AxisOptions axis;              // --axis-candidates
  StockOptions stock;            // --stock-diameter, --stock-length, --stock-margin
  std::filesystem::path stock_file;         // a closed stock mesh used instead of the cylinder (--stock FILE); the cylinder still sets the fit
  Mat4 stock_transform = Mat4::Identity();  // stock file coordinates -> machine frame (--stock-transform, 16 numbers row by row)
  ScaleOptions scale;            // --model-length, --no-scale
  SaliencyOptions saliency;      // automatic saliency (Lee et al. 2005)
  bool auto_saliency = true;     // compute the automatic field (--no-auto-saliency turns it off)
  std::filesystem::path user_saliency;  // per-face or per-vertex values for the input mesh (--saliency FILE)
  SegmentationOptions segmentation;     // --side-directions, --compactness, --saliency-factor
  ChartOptions charts;                  // --min-chart-area
  bool reaim_charts = true;             // after clean-up, turn side charts to the direction that sees them (--no-reaim)
  double reaim_max_turn_deg = 30.0;     // largest turn of a chart's direction when re-aiming, degrees
  bool smooth_boundaries = true;        // --no-boundary-smoothing turns it off
  BoundarySmoothingOptions boundary;    // boundary smoothing (paper 3.3.3)
  bool recover_details = true;          // bring back the prefiltered detail (--no-detail-recovery)
  DetailOptions details;                // detail recovery (paper 3.4), --min-draft-angle
  bool segment_only = false;     // stop before the fabrication sequence (--segment-only)
  FabricationOptions fabrication;  // fabrication sequence (paper 3.5): --wall-angle, --first-end, ...
  bool wall_angle_from_tools = true;  // --wall-angle not given: the walls lean at least 1 deg more than the tools need (wall_angle_needed_deg), never less than fabrication.wall_angle_deg
  bool programs = true;            // tool paths and G-code for every set-up (--no-gcode turns them off)
  Machine machine = default_machine();  // --machine FILE
  ToolSet tools = default_tools();      // --tools FILE, --material
  ToolpathOptions toolpath;             // --stock-allowance, --scallop
  std::vector<Dialect> posts{Dialect::linuxcnc};  // --post NAME[,NAME] or all
  PostOptions post;                     // --coolant
  double max_memory_mb = 0.0;           // refuse an input whose estimated peak memory exceeds this, MB (--max-memory; 0: what the system has available when the plan starts)
};

// The peak memory a plan of a mesh with `faces` faces is expected to need, MB: a base for the
// voxel stock and tool maps, a cost per face of the working mesh (measured on whole inputs:
// kitten subdivided to 148K faces 559 MB, BU subdivided to 1.16M faces 2.69 GB; the estimate says
// 711 MB and 2.83 GB) and a smaller one per face of the input beyond `max_working_faces` (0: the
// plan works on the input itself).
[[nodiscard]] double estimated_plan_memory_mb(std::size_t faces, int max_working_faces = 0);

// Face kinds of the coarse three-region partition (paper 3.2.1), as reported in plan.json.
enum class RegionKind : int { top = 0, bottom = 1, side = 2 };

// Everything the pipeline computed, in the machine frame unless said otherwise.
struct PlanResult {
  std::filesystem::path input_path;
  FabricationOptions fabrication_options;  // as the fabrication used them (the wall angle the tools need)
  double wall_angle_needed_deg = 0.0;      // the larger of the two tools' wall_angle_needed_deg
  int input_vertices = 0;
  int input_faces = 0;
  int planning_faces = 0;      // faces of the copy the decisions were taken on (the input's when not simplified)
  double planning_error = 0.0; // how far that copy's surface lies from the input's at most, input units (0: the input itself)
  bool planning_simplified = false;  // the decisions were taken on a copy (simplified, --max-working-faces, or remeshed)
  bool planning_remeshed = false;    // that copy is a regular remesh of an input with slivers or long edges (--regular-edge)
  std::vector<std::string> warnings;

  Mesh model;    // validated input, scaled into the machine frame (mm)
  Mesh working;  // prefiltered working copy in the machine frame (mm); decisions are taken on it
  Mesh detail;   // the working connectivity with unsmoothed positions (the model, or the remeshed model)

  Vec3 axis_input = Vec3::UnitX();  // chosen rotation axis in input coordinates (unit)
  AxisResult axis;                  // search result (directions in input coordinates)
  Placement placement;              // input -> machine frame
  double max_model_length = 0.0;    // mm, largest model length along the chosen axis that would fit

  EndRegions regions;               // on `working`, machine frame: top along +X, bottom along -X
  std::vector<int> face_region;     // RegionKind per face of `working`

  std::vector<double> face_saliency;  // per face of `working`, in [0,1] (automatic max user)
  bool user_saliency_used = false;
  double surface_mean_saliency = 0.0;   // area-weighted mean face saliency
  double boundary_mean_saliency = 0.0;  // length-weighted mean saliency along the chart boundaries (before smoothing)
  Segmentation segmentation;          // graph-cut labels on `working` (before chart clean-up)
  CleanupResult cleanup;              // small-chart removal
  ReaimResult reaim;                  // chart re-aiming after the clean-up
  RescueResult rescue;                // surface the clean-up hid, given back after the re-aiming
  RescueResult final_rescue;          // the same on the final geometry (after boundary smoothing and detail recovery); its charts index `charts`
  int boundary_pieces_kept = 0;       // pieces of faces the smoothed boundary handed to a chart that cannot see them, kept on their face's label
  int fragments_merged = 0;           // side pieces below the rescue area that boundary smoothing cut off, merged into a neighbour

  // The final segmentation: `working` refined along the smoothed chart boundaries (or `working`
  // itself without boundary smoothing), one label and one chart per face.
  SmoothedCharts charted;
  std::vector<int> face_label;        // label per face of charted.mesh (segmentation.h labels)
  std::vector<Chart> charts;          // charts of charted.mesh, ids as in charted.face_chart
  std::vector<double> chart_hidden_area;  // per chart, area not visible from its own direction (mm2)
  HiddenFloor hidden_floor;               // on `restored`: what no allowed direction sees at all (mm2)

  // Detail recovery (paper 3.4): the final geometry, charted.mesh's connectivity.
  Mesh restored;                      // = charted.mesh when detail recovery is off
  DetailResult details;
  SurfaceDistance smoothed_distance;  // working (smoothed) vs model, mm
  SurfaceDistance restored_distance;  // restored vs model, mm

  // Fabrication sequence (paper 3.5); empty with segment_only.
  FabricationPlan fabrication;
  bool fabricated = false;
  std::vector<SetupProgram> programs;  // one per set-up, in milling order; empty without programs

  std::vector<std::pair<std::string, double>> timings;  // stage name -> seconds, in order
};

// Runs the pipeline as far as it exists on the mesh file `input`.
// Throws InputError/IoError for bad input, InfeasibleError when no plan exists.
[[nodiscard]] PlanResult run_plan(const std::filesystem::path& input, const PlanOptions& options, Progress& progress);

// Writes DIR/plan.json, DIR/segmentation.ply and, when fabricated, DIR/steps/*.stl and
// DIR/setup.md (creating DIR). Every file is written atomically; the steps directory is written
// under a temporary name and renamed into place; plan.json, the manifest, comes last.
void write_plan(const PlanResult& result, const PlanOptions& options, const std::filesystem::path& directory);

// The plan.json document as a string (for tests and tools).
[[nodiscard]] std::string plan_json(const PlanResult& result, const PlanOptions& options);

}  // namespace rotomill
