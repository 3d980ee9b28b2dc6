// RotoMill stage "simulation": verifies a plan by simulating the milling with real cutters.
// A voxel bit grid in the machine frame starts as the stock cylinder; each step (in its own frame,
// tool from +Z) removes every voxel above the swept surface of a ball or flat end mill that is
// dropped onto the step's target (drop-cutter). The result is compared with the model.
// Details, error bounds and the collision rules: docs/simulation.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/machine.h"
#include "rotomill/progress.h"
#include "rotomill/types.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rotomill {

// ---------------------------------------------------------------------------------------------
// Tool model.

enum class CutterShape { ball, flat };

// An end mill: the cutter (flutes) of `diameter` and `flute_length`, then a cylindrical holder.
struct Tool {
  CutterShape shape = CutterShape::ball;  // ball or flat end (--tool ball:1, --tool flat:3)
  double diameter = 1.0;         // cutter diameter, mm (--tool KIND:DIAMETER)
  double flute_length = 20.0;    // length from the tip to the holder, mm (--tool KIND:DIAMETER:FLUTE)
  double holder_diameter = 20.0; // holder cylinder diameter, mm; 0 = no holder (--holder 20x40, --holder none)
  double holder_length = 40.0;   // holder length above the flutes, mm (the spindle above is not modelled)
  [[nodiscard]] double radius() const { return 0.5 * diameter; }
};

// Parses "ball:1", "flat:3" or "ball:1:25" (kind, diameter mm, optional flute length mm) into a
// copy of `tool` (the holder is kept). Throws UsageError naming the bad value.
[[nodiscard]] Tool parse_tool(const std::string& spec, Tool tool = {});
// Parses "20x40" (holder diameter x length, mm) or "none" into a copy of `tool`. Throws UsageError.
[[nodiscard]] Tool parse_holder(const std::string& spec, Tool tool = {});
// Height of the cutter's lower surface above its tip at horizontal distance rho from its axis
// (0 <= rho <= radius): r - sqrt(r^2 - rho^2) for a ball, 0 for a flat end.
[[nodiscard]] double cutter_profile(const Tool& tool, double rho);
// "ball:1:20 holder 20x40" style one-line description.
[[nodiscard]] std::string describe(const Tool& tool);

// ---------------------------------------------------------------------------------------------
// Height maps and the drop-cutter envelope (in a step frame, the tool comes from +Z).

// A regular grid of heights: node (i, j) is at (x0 + i * spacing, y0 + j * spacing).
struct HeightMap {
  static constexpr double empty = -1.0e6;  // "nothing here": the tool may go down without limit
  double x0 = 0.0, y0 = 0.0;  // position of node (0, 0), mm
  double spacing = 0.1;       // node spacing, mm
  int nx = 0, ny = 0;         // node counts
  std::vector<double> z;      // nx * ny heights, node (i, j) at i + nx * j, mm

  [[nodiscard]] double at(int i, int j) const { return z[static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j]; }
  [[nodiscard]] double x(int i) const { return x0 + i * spacing; }
  [[nodiscard]] double y(int j) const { return y0 + j * spacing; }
  // Bilinear interpolation; positions outside the grid are clamped to it. (Inline: the voxel
  // removal samples it once per voxel near the surface.)
  [[nodiscard]] double sample(double px, double py) const {
    double u = (px - x0) / spacing, v = (py - y0) / spacing;
    u = std::clamp(u, 0.0, static_cast<double>(nx - 1));
    v = std::clamp(v, 0.0, static_cast<double>(ny - 1));
    const int i = std::min(static_cast<int>(u), nx - 2 < 0 ? 0 : nx - 2);
    const int j = std::min(static_cast<int>(v), ny - 2 < 0 ? 0 : ny - 2);
    double fu = u - i, fv = v - j;
    // Snap near-integer positions so that axis-aligned steps read the node value exactly.
    if (fu < 1e-9) fu = 0.0;
    if (fu > 1.0 - 1e-9) fu = 1.0;
    if (fv < 1e-9) fv = 0.0;
    if (fv > 1.0 - 1e-9) fv = 1.0;
    const int i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1);
    const double a = fu == 1.0 ? at(i1, j) : (fu == 0.0 ? at(i, j) : (1 - fu) * at(i, j) + fu * at(i1, j));
    const double b = fu == 1.0 ? at(i1, j1) : (fu == 0.0 ? at(i, j1) : (1 - fu) * at(i, j1) + fu * at(i1, j1));
    return fv == 0.0 ? a : (fv == 1.0 ? b : (1 - fv) * a + fv * b);
  }
};

// A grid covering [xmin, xmax] x [ymin, ymax] whose nodes are integer multiples of `spacing`
// (so that grids of different steps and the voxel centres line up), filled with HeightMap::empty.
[[nodiscard]] HeightMap make_height_map(double xmin, double xmax, double ymin, double ymax, double spacing);

// Drop-cutter: sets every node of `tip` to the lowest tool-tip height at which the cutter (with
// its shank going up) touches but does not penetrate any triangle of `target` (exact vertex, edge
// and facet contacts; the triangles are bucketed on the grid so each node tests only nearby ones).
// Nodes that no triangle can reach stay HeightMap::empty. `target` is in the grid's frame. With
// `nodes` (one flag per node), only the flagged nodes are computed; the others keep their value.
void drop_cutter(const Mesh& target, const Tool& tool, HeightMap& tip, const std::vector<char>* nodes = nullptr);

// Swept surface: at each node, the lowest height of the cutter's lower surface over all tool
// positions on the grid (erosion of `tip` by the cutter profile). Everything above it is removed.
[[nodiscard]] HeightMap swept_surface(const HeightMap& tip, const Tool& tool);

// ---------------------------------------------------------------------------------------------
// Material model and simulation.

// The stock cylinder about X centred at the origin (machine frame), as plan.json describes it.
struct SimulationStock {
  double diameter = 60.0;  // mm
  double length = 100.0;   // mm, spans x in [-length/2, length/2]
  double margin = 1.0;     // mm; the held end zones are |x| > length/2 - margin
};

// One milling step, in plan order.
struct SimulationStep {
  int index = 0;               // plan step index
  std::string kind = "side";   // "side", "top" or "bottom" (mold steps are not simulated)
  int label = -1;              // segmentation label (reported only)
  Mat4 machine_to_step = Mat4::Identity();  // rigid: machine frame -> step frame (tool from +Z)
  Mesh target;                 // solid that must remain after the step, step frame, mm
};

struct SimulationOptions {
  double resolution = 0.1;          // voxel size and drop-cutter grid spacing, mm (--resolution)
  double collision_tolerance = -1;  // holder penetrations shallower than this are ignored, mm; < 0 = resolution
};

// A bit grid of voxels in the machine frame, stored in 8x8x8 bricks. Voxel (i, j, k) has its
// centre at ((first[0] + i) * spacing, (first[1] + j) * spacing, (first[2] + k) * spacing).
struct VoxelGrid {
  double spacing = 0.1;                 // mm
  std::array<int, 3> first = {0, 0, 0}; // lattice index of voxel (0, 0, 0)
  std::array<int, 3> size = {0, 0, 0};  // voxels along x, y, z
  std::array<int, 3> bricks = {0, 0, 0};  // bricks along x, y, z (size rounded up to 8)
  std::vector<std::uint64_t> words;     // 8 words per brick (one per z layer), bit x + 8 y

  [[nodiscard]] bool solid(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= size[0] || j >= size[1] || k >= size[2]) return false;
    const std::size_t brick = static_cast<std::size_t>(i >> 3) +
                              static_cast<std::size_t>(bricks[0]) *
                                  (static_cast<std::size_t>(j >> 3) + static_cast<std::size_t>(bricks[1]) * (k >> 3));
    return (words[brick * 8 + (k & 7)] >> ((i & 7) | ((j & 7) << 3))) & 1U;
  }
  [[nodiscard]] Vec3 center(int i, int j, int k) const {
    return Vec3((first[0] + i) * spacing, (first[1] + j) * spacing, (first[2] + k) * spacing);
  }
  [[nodiscard]] long long count() const;  // solid voxels
  [[nodiscard]] double volume() const { return static_cast<double>(count()) * spacing * spacing * spacing; }
  // Trilinear interpolation of the 0/1 occupancy at p (mm); the part surface is the 0.5 level.
  [[nodiscard]] double occupancy(const Vec3& p) const;
};

// The stock cylinder as voxels: every voxel whose centre lies inside it.
[[nodiscard]] VoxelGrid stock_voxels(const SimulationStock& stock, double resolution);

// The material's top seen from +Z in the frame `to_frame` (machine -> frame, rigid) at every node
// of `map` (its grid; z is filled): the highest solid voxel centre met marching down each column
// from above the voxels, plus `lift`; HeightMap::empty where a column meets none.
void voxel_top(const VoxelGrid& voxels, const Mat4& to_frame, double lift, HeightMap& map);

// Removes every solid voxel whose centre lies above `surface` (a height map in the frame
// `to_frame`, bilinear), within the map's extent. Returns the count; `beyond_x`, when given,
// receives those with |x| > x_limit (machine frame: the held stock).
long remove_above(VoxelGrid& voxels, const Mat4& to_frame, const HeightMap& surface, double x_limit = 1e300,
                  long* beyond_x = nullptr);

// Collision points kept per step for the report's 3D view (count).
inline constexpr std::size_t kMaxCollisionPoints = 1500;

// Per-step outcome. A collision is an event the plan must not contain; it is reported, not fixed.
struct StepReport {
  int index = 0;
  std::string kind;
  int label = -1;
  double removed_mm3 = 0.0;              // volume this step removed
  long holder_collisions = 0;            // tool positions where the holder would cut the target
  double holder_collision_area_mm2 = 0;  // those positions' area on the grid
  double holder_max_depth_mm = 0.0;      // deepest holder penetration into the target
  std::vector<Vec3> holder_collision_points;  // where: the holder's face over those positions (step frame, mm), evenly thinned to at most kMaxCollisionPoints
  double end_zone_removed_mm3 = 0.0;     // side steps: volume cut inside the held end zones
  double end_zone_max_depth_mm = 0.0;    // how far into an end zone the tool cut (along X)
  double target_outside_stock_mm = 0.0;  // largest distance of a target vertex outside the stock
  int target_faces = 0;
  double seconds = 0.0;
  [[nodiscard]] bool holder_collided() const { return holder_collisions > 0; }
  [[nodiscard]] bool end_zone_collided() const { return end_zone_removed_mm3 > 0.0; }
};

struct SimulationResult {
  VoxelGrid part;                 // the simulated part after all steps (machine frame)
  double stock_mm3 = 0.0;         // voxelised stock volume
  std::vector<StepReport> steps;  // one per simulated step, in order
  [[nodiscard]] int collision_count() const;  // steps with a holder or end-zone collision (each counted per kind)
};

// Simulates the steps in order on the voxelised stock. Deterministic (independent of the thread
// count). Throws InputError if a step's target is empty or its transform is not rigid.
[[nodiscard]] SimulationResult simulate_plan(const SimulationStock& stock, const std::vector<SimulationStep>& steps,
                                             const Tool& tool, const SimulationOptions& options,
                                             Progress* progress = nullptr);

// Closed, outward-oriented surface of the solid voxels (voxel faces, vertices split where voxels
// touch only along an edge or a corner, then `smoothing_iterations` of Laplacian smoothing that
// keeps every vertex within half a voxel of its lattice corner). Machine frame, mm.
[[nodiscard]] Mesh extract_surface(const VoxelGrid& voxels, int smoothing_iterations = 4);

// ---------------------------------------------------------------------------------------------
// Deviation of the simulated part from the model.

struct DeviationOptions {
  double tolerance = 0.1;     // surface within +-tolerance counts as on target, mm (--tolerance)
  double max_distance = 0.0;  // longest search along a normal, mm; 0 = the stock diameter
};

// Area-weighted statistics of one sign of the deviation (all values >= 0).
struct DeviationStats {
  double mean_mm = 0.0;  // mean over the area of that sign
  double p95_mm = 0.0;   // 95th percentile by area
  double max_mm = 0.0;
  double area_mm2 = 0.0; // model area with this sign (beyond the tolerance or not)
};

struct DeviationReport {
  std::vector<double> vertex_deviation;  // one per model vertex, mm: + material left, - gouge
  std::vector<double> vertex_area;       // one per model vertex, mm2: a third of each face around it
  DeviationStats material_left;          // deviation > 0
  DeviationStats gouge;                  // deviation < 0 (magnitudes)
  double area_mm2 = 0.0;                 // model surface area
  double within_tolerance_mm2 = 0.0;     // area with |deviation| <= tolerance
  double diagonal_mm = 0.0;              // model bounding-box diagonal
  int unresolved_vertices = 0;           // no surface found within max_distance (deviation clamped)
  double model_mm3 = 0.0;                // voxels inside the model
  double left_beyond_model_mm3 = 0.0;    // solid voxels outside the model
  double left_beyond_model_inner_mm3 = 0.0;  // the same, outside the held end zones
  double gouged_mm3 = 0.0;               // empty voxels inside the model
};

// Signed deviation of the simulated part from `model` (machine frame, closed and outward oriented):
// at each vertex, the distance along its normal to the 0.5 level of the voxel occupancy, positive
// when the vertex is inside the simulated solid (material left), negative when outside (gouge).
[[nodiscard]] DeviationReport measure_deviation(const SimulationResult& simulation, const Mesh& model,
                                                const SimulationStock& stock, const DeviationOptions& options);

// ---------------------------------------------------------------------------------------------
// Verifying a plan directory written by `rotomill plan`.

// What the simulation needs from DIR/plan.json (schema in docs/plan-json.md).
struct PlanForVerify {
  std::filesystem::path plan_file;
  std::filesystem::path input_path;  // the input mesh as resolved
  Mat4 transform = Mat4::Identity(); // input -> machine frame
  SimulationStock stock;
  std::vector<SimulationStep> steps; // side, top and bottom steps in plan order, targets loaded
  int mold_steps = 0;                // skipped fixture steps
};

// Reads DIR/plan.json and every step target. Throws InputError (naming the file) for a missing or
// malformed plan.json, a plan without steps, or a missing or unreadable STL; IoError as read_mesh.
[[nodiscard]] PlanForVerify read_plan_for_verify(const std::filesystem::path& dir);

struct VerifyOptions {
  Tool tool;                     // --tool, --holder
  SimulationOptions simulation;  // --resolution
  DeviationOptions deviation;    // --tolerance
};

struct VerifySummary {
  SimulationResult simulation;
  DeviationReport deviation;
  std::vector<std::string> problems;  // one line each: collisions, targets outside the stock
};

// Simulates the plan in DIR and writes DIR/verify.json, DIR/verify_deviation.ply (the model in
// the machine frame with a per-vertex `deviation` property and colours) and DIR/simulated.stl,
// each atomically. Throws as read_plan_for_verify, read_mesh, simulate_plan; IoError on writing.
VerifySummary verify_plan(const std::filesystem::path& dir, const VerifyOptions& options, Progress& progress);

// Writes a binary PLY of `mesh` with a per-vertex float property `deviation` (mm) and per-vertex
// colours: green within +-tolerance, towards red for material left, towards blue for gouges
// (saturated at 10 x tolerance). Atomic. Throws IoError.
void write_deviation_ply(const std::filesystem::path& path, const Mesh& mesh, const std::vector<double>& deviation,
                         double tolerance);

// ---------------------------------------------------------------------------------------------
// Verifying the programs themselves (`rotomill verify DIR --gcode`, docs/simulation.md).
// Every LinuxCNC program of DIR/plan.json "programs" (the mold's, milled from its own block,
// excepted) is read back with read_gcode (post.h) and run on the voxel stock in plan order: each
// linear move sweeps the whole tool assembly (tools from plan.json "tools") through a height map
// of the material as it stands, in the frame that the program's A angle (sides) or its set-up
// (ends) gives. The flutes cut; any other section meeting material, any section on a rapid
// meeting material, and any section entering a held zone is a collision.

struct GcodeVerifyOptions {
  SimulationOptions simulation;  // --resolution: voxel size and height-map spacing, mm
  DeviationOptions deviation;    // --tolerance
};

struct ProgramReport {
  std::string name;                 // "sides", "top", ...
  std::string file;                 // relative to DIR
  long moves = 0;                   // linear moves read
  long positions = 0;               // tool positions checked
  long collisions = 0;              // positions where material meets a section it may not (deeper than the collision tolerance)
  double collision_max_depth_mm = 0.0;
  std::string collision_part;       // the section of the deepest collision ("holder", "rapid cutter", ...)
  int first_collision_line = 0;     // line of the first collision in the program (0: none)
  long zone_entries = 0;            // positions where a section is inside a held zone
  double zone_removed_mm3 = 0.0;    // material cut inside the held stock
  double removed_mm3 = 0.0;         // material the program removed
  double seconds = 0.0;
};

// The programs' deviation against that of the mesh-based verification of the same plan
// (`rotomill verify DIR`: the step meshes milled with its ideal tool), vertex by vertex.
struct MeshAgreement {
  bool compared = false;              // DIR had a verify.json and verify_deviation.ply newer than plan.json
  double bound_mm = 0.0;              // the two simulations' error bounds added
  double agree_fraction = 0.0;        // of the model's area, where the two deviations differ by at most the bound
  double programs_leave_more_mm2 = 0.0;  // area where the programs leave more material than the steps do
  double programs_gouge_more_mm2 = 0.0;  // area where the programs cut deeper
  double max_more_left_mm = 0.0;         // the largest of each, beyond the bound
  double max_more_gouge_mm = 0.0;
};

struct GcodeVerifySummary {
  SimulationResult simulation;          // the part after all programs
  DeviationReport deviation;
  MeshAgreement mesh_agreement;
  std::vector<ProgramReport> programs;
  std::vector<std::string> problems;    // one line each
  [[nodiscard]] long collisions() const;
  [[nodiscard]] long zone_entries() const;
};

// Simulates the programs in DIR and writes DIR/verify_gcode.json, DIR/verify_gcode_deviation.ply
// and DIR/simulated_gcode.stl. Throws InputError naming the file for a missing or malformed plan,
// a plan without programs, or a program the reader refuses.
GcodeVerifySummary verify_gcode(const std::filesystem::path& dir, const GcodeVerifyOptions& options, Progress& progress);

}  // namespace rotomill
