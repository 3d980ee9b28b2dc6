// RotoMill stage "fabrication" (paper section 3.5): embeds every chart in the stock, orders the
// steps to limit the surface milled from a wrong direction (eqs. 6-8), chains the stock through
// exact Booleans, mills the two ends and makes the mold that holds the part for the second end.
// Method, frames and limits: docs/fabrication.md.
//
// Removal region of a step. In the step frame the tool comes from +Z. A step removes
// R = {z >= H(x, y)} minus the part, where H is the lower envelope of
//   * cones of half-angle `wall_angle` opening upwards from every point of the step's charts
//     (the tilted walls of paper Fig. 10b: the tool reaches every chart point, border included);
//   * the clearance envelope: every column is cleared down to the centre of a ball of radius
//     `clearance` dropped onto the part (its offset surface), so the stock between walls (the
//     wedges the reference leaves, spec 12) comes off without the tool touching surfaces of other
//     charts; each step in the milling order keeps `clearance_step` more than the one before;
// raised back over the surfaces of other charts that their own direction mills (`protected`
// faces), so a wall steeper than the cones never exposes them to the wrong direction (3.5.2).
// The target of a step is stock ∩ (part ∪ K) with K = {z <= S}, S an adaptive triangulation that
// stays within small bands around H (height_grid_solid), so the part itself is never cut.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/charts.h"
#include "rotomill/placement.h"
#include "rotomill/progress.h"
#include "rotomill/types.h"

#include <string>
#include <utility>
#include <vector>

namespace rotomill {

enum class FirstEnd { larger, top, bottom };  // which end region is milled first (--first-end)
enum class StepKind { side, top, bottom, mold };

struct FabricationOptions {
  double wall_angle_deg = 25.0;      // degrees in [1, 80]: walls lean this far from the milling direction (paper Fig. 10b, --wall-angle)
  double grid_spacing = 0.25;        // mm > 0: spacing of the height grid that carries each step's walls and clearance (--fabrication-grid)
  double clearance = 0.5;            // mm > 0: a step stays this far (sideways and above) from surfaces it does not mill (--clearance)
  double floor_offset = 0.05;        // mm > 0: chart floors of the removal region sit this far inside the part, so the part's own surface is what remains
  double protect_offset = 0.05;      // mm > 0: surfaces of other charts that their own direction mills stay covered by this much stock
  double conflict_tolerance = 0.02;  // mm, below both offsets: a face counts as milled by a step when its centroid lies within this of the step's removal region
  double surface_tolerance = 0.01;   // mm, below floor_offset - conflict_tolerance: the removal solids' top stays this close to H where it shapes the part
  double floor_sink = 0.5;           // mm >= 0: under chart floors the removal solids' top may sink this far into the part at the chart's border (never past half its thickness)
  double floor_sink_slope = 6.0;     // mm per mm >= 0: and this much deeper per mm away from the border, where no triangle reaching across the border can dip into a neighbouring chart (the deeper surface meets fewer faces of the part in the unions)
  double clearance_tolerance = 0.04; // mm >= 0: where the clearance decides H, the removal solids' top stays this close to it
  double clearance_step = 0.1;       // mm >= 0: each step in the milling order keeps this much more clearance than the one before; above 2 * clearance_tolerance their clearance surfaces never cross
  double pad = 2.0;                  // mm > 0: the removal solids reach this far beyond the stock on every side
  bool exact_booleans = false;       // true: the stock chain on exact rational coordinates throughout (about 1.5x slower); false: exact predicates with points rounded to doubles after each Boolean, falling back to exact coordinates if rounding ever breaks a solid (--exact-booleans)
  bool local_booleans = true;        // true: each rounded Boolean corefines only the faces whose boxes meet the other operand's (the same solids; kitten: a median 20% of the faces); false: the whole operands (--whole-booleans)
  int stock_segments = 256;          // >= 16: facets around the stock cylinder (256 on a 60 mm stock: 0.002 mm chord error)
  FirstEnd first_end = FirstEnd::larger;  // --first-end top|bottom; larger = the end region of larger area first
};

// Proper rotation (as a 4x4 transform) from the machine frame to the frame of the step milling
// `label` (segmentation.h labels): side labels rotate about X by their A angle, so the rotary axis
// stays X; the top (+X) and bottom (-X) are turned to +Z by a quarter turn about Y.
[[nodiscard]] Mat4 step_transform(int label, int side_count);

// The stock cylinder along X centred at the origin, closed and outward oriented: `segments` sides
// around, in rings along the length (side faces at most ten times longer than wide).
[[nodiscard]] Mesh stock_cylinder(const StockOptions& stock, int segments);

// The axis-aligned box [lo, hi], closed and outward oriented (12 triangles).
[[nodiscard]] Mesh box_mesh(const Vec3& lo, const Vec3& hi);

// A height field z = H(x, y) on a regular grid; between grid points it is the piecewise-linear
// surface of the cells split along their (i, j)-(i+1, j+1) diagonal.
struct HeightGrid {
  double x0 = 0.0, y0 = 0.0;  // position of grid point (0, 0), mm
  double spacing = 1.0;       // mm
  int nx = 0, ny = 0;         // grid points along x and y (>= 2 each)
  std::vector<double> z;      // nx * ny heights, index i + nx * j
  // Empty, or nx * ny each: a surface standing for H may pass grid point p anywhere in
  // [z_low[p], z_high[p]] (which holds z[p]) and still remove what the step must, mm.
  std::vector<double> z_low, z_high;
  [[nodiscard]] double at(int i, int j) const { return z[static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j]; }
  // The height at (x, y), clamped into the grid.
  [[nodiscard]] double height(double x, double y) const;
};

// Where a step may remove material, in the step frame.
struct RemovalDomain {
  double x_min = 0.0, x_max = 0.0;  // grid extent, mm (the stock plus pad)
  double y_min = 0.0, y_max = 0.0;
  double z_bottom = 0.0;            // bottom of the target solid (below the stock), mm
  double z_top = 0.0;               // top of the target solid (above the stock), mm
  double clear_x_min = 0.0, clear_x_max = 0.0;  // the clearance envelope applies only to these columns
  double clear_floor = 0.0;         // the clearance envelope never goes below this height (z), mm
  double clearance_extra = 0.0;     // mm >= 0: this step keeps options.clearance plus this from the part
  double phase_x = 0.0, phase_y = 0.0;  // in [0, 1): the grid's shift off the centred position, in cells
};

// The parts of a step's H that its clearance does not change, on a square grid of 2^k + 1 points
// a side covering the domain (what the adaptive removal solid needs): cones from the faces
// `floor_faces` of `part` (already in the step frame), the cover over `protected_faces`, per the
// header comment, and where the stock is (`stock` in the step frame; may be null).
struct RemovalField {
  HeightGrid walls;                // max(cones, cover): H without the clearance, which decides what the step reaches
  std::vector<double> cone;        // per grid point: lower envelope of the wall cones, mm (+inf where none)
  std::vector<double> cover;       // highest protected surface, mm (-inf where none)
  std::vector<double> floor;       // highest chart floor, mm (-inf where none)
  std::vector<double> under;       // highest part surface below the floor, mm (-inf where none)
  std::vector<double> ceiling;     // highest stock within a cell, mm (-inf where none); empty without a stock
  std::vector<double> border_distance;  // horizontal distance to the nearest chart border, mm (+inf without one)
};
[[nodiscard]] RemovalField removal_field(const Mesh& part, const std::vector<int>& floor_faces,
                                         const std::vector<int>& protected_faces, const RemovalDomain& domain,
                                         const FabricationOptions& options, const Mesh* stock = nullptr);
// The cover of `faces` (protected faces of `part`, in the step frame of `field`) between the grid
// points too: H is interpolated between them, so the cover at the points alone lets it cut
// through a steep protected face whose footprint holds no grid point, and the step mills a face
// that its own step mills later. Each grid point within a cell of such a face's footprint and
// not within a cell of the step's own faces (`own_faces`, whose reach must not shrink) is raised
// to the most the face reaches over the four cells around it. Changes field.cover only.
void cover_between_grid_points(RemovalField& field, const Mesh& part, const std::vector<int>& own_faces,
                               const std::vector<int>& faces);
// H for a step: the field and the clearance envelope of the whole part (options.clearance plus
// domain.clearance_extra). The bands say how far a surface may stray from H: `surface_tolerance`
// where walls and floors decide, `clearance_tolerance` where clearance or cover do, `floor_sink`
// (plus `floor_sink_slope` times the distance to the chart border)
// down into the part under the chart floors, and anything above the stock. Deterministic.
[[nodiscard]] HeightGrid removal_heights(const RemovalField& field, const Mesh& part, const RemovalDomain& domain,
                                         const FabricationOptions& options);
// H kept off the centroids of protected faces at chart borders (keep_off_centroids.cpp). Faces
// are often larger than the grid's cells, and a steep protected face next to the step's own floor
// has a footprint narrower than a cell: H, interpolated between a grid point on the floor and one
// on the face, passes below the face's centroid, and the step mills a face of the neighbouring
// chart first (the wrong-direction area, paper 3.5.3). `centroids`: per face of `part`, in the
// step frame. For every face of `protect` whose centroid the bottoms of the bands leave within
// options.conflict_tolerance of the removal region, the corners of the grid triangle holding it
// are raised, one at a time (most headroom first), until the bands' bottoms there lie
// options.protect_offset above it, each at most to the face's highest vertex plus that offset;
// a face for which that falls short leaves the grid as it was. Headroom: every face of `keep` that
// the step may reach (judged by the bands' bottoms) holds the corners of its grid triangle, whose
// bands' tops at its centroid may rise only while it still counts as reached. Raised points get
// the band +- options.surface_tolerance. Faces are taken in the order given (the result depends
// on it, not on threads). Returns the number of faces kept off.
[[nodiscard]] int keep_off_protected_centroids(HeightGrid& heights, const Mesh& part, const std::vector<Vec3>& centroids,
                                               const std::vector<int>& protect, const std::vector<int>& keep,
                                               const RemovalDomain& domain, const FabricationOptions& options);
// Both at once.
[[nodiscard]] HeightGrid removal_heights(const Mesh& part, const std::vector<int>& floor_faces,
                                         const std::vector<int>& protected_faces, const RemovalDomain& domain,
                                         const FabricationOptions& options, const Mesh* stock = nullptr);

// The removal solid {z_bottom <= z <= S(x, y)} of a square grid (2^k + 1 points a side): S is the
// coarsest right-triangulated irregular network over the grid points (a binary triangle
// hierarchy without T-junctions) whose plane at every grid point lies within its band (exactly
// H where the grid has no bands); vertical walls and a flat bottom close it. Closed, outward
// oriented, free of self-intersections. Requires H > z_bottom everywhere.
struct HeightSolid {
  Mesh solid;          // closed, outward oriented
  HeightGrid surface;  // S at the grid points (no bands): what the solid's top removes
};
[[nodiscard]] HeightSolid height_grid_solid(const HeightGrid& grid, double z_bottom);

// Greedy chart order of paper eq. 8: repeatedly take the step c minimising the sum of M(c, d) over
// the steps d not yet placed; ties (within 1e-9 of the total) go to the largest sum of M(d, c),
// then to the lowest index. M is square, M(c, c) ignored.
[[nodiscard]] std::vector<int> conflict_order(const std::vector<std::vector<double>>& conflicts);
// Cost of an order, eq. 7: the sum of M(c_i, c_j) over i < j.
[[nodiscard]] double order_cost(const std::vector<std::vector<double>>& conflicts, const std::vector<int>& order);

// Exact Booleans (CGAL corefinement). Inputs must be closed, outward-oriented and free of
// self-intersections; `what` names the operation in the error. Throws Error.
[[nodiscard]] Mesh mesh_union(const Mesh& a, const Mesh& b, const std::string& what);
[[nodiscard]] Mesh mesh_intersection(const Mesh& a, const Mesh& b, const std::string& what);
[[nodiscard]] Mesh mesh_difference(const Mesh& a, const Mesh& b, const std::string& what);
// For each point, whether it lies inside the closed solid `solid` (CGAL side-of-mesh test).
[[nodiscard]] std::vector<char> points_inside(const Mesh& solid, const std::vector<Vec3>& points);
// True when `mesh` bounds a volume: closed, manifold, no self-intersections, outward oriented.
[[nodiscard]] bool is_valid_solid(const Mesh& mesh, std::string* problem = nullptr);

// What round_to_float_solid did.
struct FloatRounding {
  int collapsed = 0;        // edges collapsed (sub-micrometre ones the rounding turned over)
  int flipped = 0;          // caps whose long edge was flipped
  int defective_faces = 0;  // faces still crossing another one after the mending (0 when it worked)
};
// Rounds a valid solid's coordinates to single precision, as a binary STL stores them, and mends
// what the rounding turns over: crossing faces at sub-micrometre features lose their short edge,
// caps their long one, until the rounded solid is valid again (checked exactly near such
// features). Apply in the frame the solid is written in.
[[nodiscard]] Mesh round_to_float_solid(Mesh solid, FloatRounding* report = nullptr);

struct FabricationStep {
  int index = 0;                  // position in the milling order, from 0
  StepKind kind = StepKind::side;
  int label = -1;                 // milling label (segmentation.h), -1 for the mold
  std::vector<int> charts;        // chart ids milled in this step, ascending
  double a_deg = 0.0;             // A angle of side steps, degrees (0 for the others)
  Vec3 direction = Vec3::UnitZ(); // milling direction in the machine frame (the tool comes from +direction)
  Mat4 machine_to_step = Mat4::Identity();
  std::string name;               // file stem, e.g. "03_side_A132"
  Mesh stock;                     // step frame: the solid before the step (empty for the mold)
  Mesh target;                    // step frame: the solid after the step (the mold itself for the mold)
  double clearance = 0.0;         // mm this step keeps from surfaces it does not mill (grows along the order; 0 for the mold)
  double clearing_x_min = 0.0, clearing_x_max = 0.0;  // side steps: the machine-frame x range, mm, along which the step clears the stock around the part (stops a little earlier at each end, step by step); 0 for the others
  double volume_removed = 0.0;    // mm3
  double chips_volume = 0.0;      // mm3 of the removed volume that the step cuts free in loose pieces (they fall away)
  int chips = 0;                  // how many such pieces
  double voids_filled = 0.0;      // mm3 of cavities closed inside the target, filled (the material stays, as on the machine)
  double own_area = 0.0;          // mm2 of its charts' surface that this step mills
  double wrong_direction_area = 0.0;  // mm2 of other charts' surface this step mills first (paper 3.5.3)
  int kept_off_faces = 0;         // side steps: faces of other charts at chart borders whose centroids the step's H was raised over (keep_off_protected_centroids)
};

struct FabricationPlan {
  std::vector<FabricationStep> steps;             // milling order; the mold comes right before the second end
  std::vector<int> side_labels;                   // label of each side group (rows of `conflicts`)
  std::vector<std::vector<double>> conflicts;     // M of eq. 6 between side groups, mm2
  double order_cost = 0.0;                        // eq. 7 of the chosen order, mm2
  double wrong_direction_area = 0.0;              // total over the steps, mm2
  double unmilled_area = 0.0;                     // part surface no step reaches (hidden), mm2
  double surface_area = 0.0;                      // part surface, mm2
  Mesh final_part;                                // machine frame: what is left after the last step
  double model_volume = 0.0;                      // mm3
  double final_volume = 0.0;                      // mm3
  double waste_volume = 0.0;                      // final - model, mm3 (stock left on the part)
  double waste_max_thickness = 0.0;               // largest distance from the final part to the model, mm
  FirstEnd first_end = FirstEnd::top;             // the end milled first (top or bottom)
  FloatRounding float_rounding;                   // totals over the step meshes, rounded for their STL files
  bool exact_chain = false;                       // the stock chain ran on exact coordinates (asked for, or rounding broke a solid)
  std::vector<std::pair<std::string, double>> timings;  // sub-stage -> seconds (checks and visibility, walls, order, solids and chain, unions, steps, float rounding, waste)
  double seconds = 0.0;
};

// The whole fabrication sequence for `part` (machine frame, mm, closed) with one label per face
// and its charts, from the cylinder of `stock` or, when given, from `stock_mesh` (a closed solid
// in the machine frame; `stock.margin` still applies). Throws InfeasibleError (exit 4) when the
// part does not fit the stock with the margin, saying by how much, InputError for a stock mesh
// that is not a valid solid, Error (exit 1) naming the step when a Boolean fails.
[[nodiscard]] FabricationPlan plan_fabrication(const Mesh& part, const std::vector<int>& face_label,
                                               const std::vector<Chart>& charts, int side_count,
                                               const StockOptions& stock, const FabricationOptions& options,
                                               Progress* progress = nullptr, const Mesh* stock_mesh = nullptr);

[[nodiscard]] const char* step_kind_name(StepKind kind);
// One line for the workshop, e.g. "rotate A to 132 deg, mill 03_side_A132_target.stl from stock 03_side_A132_stock.stl".
[[nodiscard]] std::string setup_line(const FabricationStep& step, FirstEnd first_end);

}  // namespace rotomill
