// Internal helpers of the toolpath module shared between its translation units.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/simulation.h"
#include "rotomill/toolpath.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace rotomill::toolpath_detail {

// The grid every map of a step shares, in the step frame.
struct StepGrid {
  HeightMap shape;  // x0, y0, spacing, nx, ny; z unused
  [[nodiscard]] std::size_t size() const { return static_cast<std::size_t>(shape.nx) * shape.ny; }
  [[nodiscard]] std::size_t id(int i, int j) const { return static_cast<std::size_t>(i) + static_cast<std::size_t>(shape.nx) * j; }
  [[nodiscard]] double x(int i) const { return shape.x(i); }
  [[nodiscard]] double y(int j) const { return shape.y(j); }
};

// The highest point of `mesh` over each node (HeightMap::empty where none): the material's top
// as a tool from +Z meets it.
[[nodiscard]] std::vector<double> top_of(const Mesh& mesh, const StepGrid& grid);

// Lowest tip height over each node at which `cutter` (its cutting section with the straight side
// going up) does not cut into `mesh`, raised by `offset` after a drop with the radius grown by
// `offset` (the mesh offset by `offset`, conservatively). HeightMap::empty where nothing is near
// (and off `nodes`, when given).
[[nodiscard]] std::vector<double> cutter_floor(const Mesh& mesh, const ToolAssembly& cutter, double offset,
                                               const StepGrid& grid, const std::vector<char>* nodes = nullptr);

// Disc maximum of `field` over `radius` (mm): by default conservative, each row of the lattice
// disc rounded up by up to a node (discs of 16 nodes or more on blocks of nodes, reaching up to
// 2% of the radius further); with `exact`, the nodes within the radius only.
// `block` (mm, without `exact`) asks for blocks at least that wide whatever the radius.
[[nodiscard]] std::vector<double> disc_max(const std::vector<double>& field, const StepGrid& grid, double radius,
                                           bool exact = false, double block = 0.0);

// Lowest tip height at each node at which the sections of `tool` from height `from_height` up
// (each taken at its largest radius; tapers split in bands) stay out of the material `top`;
// only the bands whose radius lies in (min_radius, max_radius] count. With `in_cut`, sections no
// wider than the cutter see the exact lattice disc of their radius, the nodes the cutter itself
// cuts (they follow in its cut); without, and for wider sections, every section is taken half a
// cell diagonal wider (material between nodes within their radius then lies under a node).
[[nodiscard]] std::vector<double> sections_floor(const std::vector<double>& top, const StepGrid& grid,
                                                 const ToolAssembly& tool, double from_height, double min_radius = -1.0,
                                                 double max_radius = 1e9, bool in_cut = true, double block = 0.0);

// Nodes as bits, rows of 64-bit words: the roughing's per-level tests (is there material above
// this height within that radius?) as thresholds and dilations, 64 nodes per operation.
struct NodeMask {
  int nx = 0, ny = 0, words = 0;  // words per row
  std::vector<std::uint64_t> bits;
  [[nodiscard]] bool test(int i, int j) const {
    return (bits[static_cast<std::size_t>(words) * j + (i >> 6)] >> (i & 63)) & 1U;
  }
};
// The nodes where `field` > z.
[[nodiscard]] NodeMask above(const std::vector<double>& field, const StepGrid& grid, double z);
// The nodes within `radius` (mm) of a node of `mask`: the lattice disc of disc_max (without
// `exact`, rounded up; with it, the nodes within the radius only), so that
// dilate(above(f, z), r)[k] == (disc_max(f, r)[k] > z) exactly.
[[nodiscard]] NodeMask dilate(const NodeMask& mask, const StepGrid& grid, double radius, bool exact = false);
// The nodes where a section of `tool` from `from_height` up (as sections_floor takes it) meets
// `top` with the tip at height z: sections_floor(top, ...)[k] > z, without the blocks that
// sections_floor takes wide discs on (so never more nodes than that).
[[nodiscard]] NodeMask sections_hit(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool,
                                    double from_height, double z, bool in_cut = true);

// The lowest tip height over (x, y) at which every section of `tool` (as sections_floor takes
// them from the tip, without `in_cut`) stays out of `top`: a link's descent may be rapid down to it.
// `from_height` and `max_radius` restrict it to the sections from that height up, no wider.
[[nodiscard]] double clear_at(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool, double x,
                              double y, double from_height = 0.0, double max_radius = 1e9);

// The same for every position of the tip along the segment a-b (in xy): the lowest height at
// which the tip may move level along it.
[[nodiscard]] double clear_along(const std::vector<double>& top, const StepGrid& grid, const ToolAssembly& tool,
                                 const Vec3& a, const Vec3& b, double from_height = 0.0, double max_radius = 1e9);

// The highest value of `field` at the nodes within `radius` of the segment a-b (in xy), or
// HeightMap::empty where there is none.
[[nodiscard]] double max_in_stadium(const std::vector<double>& field, const StepGrid& grid, const Vec3& a, const Vec3& b,
                                    double radius);

// Lowest tip height at each node at which no section of `tool` enters a held zone (cylinders
// about X; `to_step` maps the machine frame to the step frame, a rotation about X for the sides).
[[nodiscard]] std::vector<double> zones_floor(const std::vector<HeldZone>& zones, const StepGrid& grid,
                                              const ToolAssembly& tool, const Mat4& to_step);

// Lowers `material` (on `grid`) to the height of the level move a-b wherever a flat cutter of
// `radius` passed during it (the exact swept stadium on the lattice).
void lower_under_segment(std::vector<double>& material, const StepGrid& grid, const Vec3& a, const Vec3& b, double radius);
// The same for every level feed move of `path`.
void lower_under_level_moves(std::vector<double>& material, const StepGrid& grid, const Toolpath& path, double radius);

// Appends moves to a path and keeps its lengths.
class PathWriter {
 public:
  explicit PathWriter(Toolpath& path) : path_(path) {}
  void rapid(const Vec3& p);
  void feed(const Vec3& p, double feed);
  [[nodiscard]] const Vec3& position() const { return position_; }
  [[nodiscard]] bool started() const { return started_; }
  // Goes from the current position to `start` over the material: up to the highest `clear`
  // height met on the way (plus `clearance`, at most `safe_z`), across, rapid down to
  // `clearance` above the tool's lowest free height over `start` (`free_over`, as the caller
  // knows it there; else clear(start)), then down to `start` at `plunge`. `clear` is a map on `grid`.
  void link(const Vec3& start, const std::vector<double>& clear, const StepGrid& grid, double clearance,
            double safe_z, double plunge, std::optional<double> free_over = std::nullopt);
  void retract(double safe_z);

 private:
  Toolpath& path_;
  Vec3 position_ = Vec3::Zero();
  bool started_ = false;
};

// Bilinear-free lookup: the map's value at the node nearest (x, y), clamped into the grid.
[[nodiscard]] double nearest(const std::vector<double>& field, const StepGrid& grid, double x, double y);
// The largest value of `field` at the nodes within one node of the segment p-q (xy).
[[nodiscard]] double max_along(const std::vector<double>& field, const StepGrid& grid, const Vec3& p, const Vec3& q);

struct RoughingResult {
  Toolpath path;
  std::vector<double> material;  // the material's top after the roughing, on the roughing grid
};
// `floor` is cutter_floor(target, tool, options.stock_allowance, grid).
[[nodiscard]] RoughingResult plan_roughing(const Mesh& target, const std::vector<double>& floor,
                                           const std::vector<double>& stock_top, const StepGrid& grid,
                                           const ToolAssembly& tool, const std::vector<double>& zone_floor, double safe_z,
                                           const ToolpathOptions& options);

struct FinishingResult {
  Toolpath path;
  Unreached unreached;
  double thickest_cut = 0.0;  // mm of material the finisher meets above the target at most
  std::vector<double> tip;    // the finisher's tip height per node
  std::vector<char> visited;  // the nodes the passes go through
};
// What the finishing needs of the target alone (so it can be made while the roughing runs):
// the cutter's drop-cutter floor over the nodes the passes may visit, the target's top grown by
// the allowance, and the raster's region (the exposed nodes grown by the cutter and the margin).
struct FinishingMaps {
  std::vector<double> drop;         // ball's tip on the target; HeightMap::empty off `near_region`
  std::vector<double> target_near;  // target's top, disc maximum over the allowance and a node
  std::vector<char> in_reach;       // the exposed nodes grown by the cutter's radius and the margin
};
// `target_top` is top_of(target, grid), `removed` flags the nodes where the step exposes it.
[[nodiscard]] FinishingMaps finishing_maps(const Mesh& target, const std::vector<double>& target_top,
                                           const std::vector<char>& removed, const StepGrid& grid,
                                           const ToolAssembly& tool, const ToolpathOptions& options);
// `material` is the top of the material the finishing starts from (on `grid`).
[[nodiscard]] FinishingResult plan_finishing(const FinishingMaps& maps, const std::vector<double>& material,
                                             const std::vector<char>& removed, const StepGrid& grid,
                                             const ToolAssembly& tool, const std::vector<double>& zone_floor,
                                             double safe_z, const ToolpathOptions& options);

}  // namespace rotomill::toolpath_detail
