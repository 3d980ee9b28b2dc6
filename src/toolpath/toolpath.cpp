// SPDX-License-Identifier: GPL-3.0-or-later
// The tool paths of one step: its maps, roughing with T1, finishing with T2, and what is left.
#include "rotomill/errors.h"
#include "rotomill/mesh.h"
#include "rotomill/toolpath.h"
#include "toolpath/toolpath_detail.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

#include <exception>
#include <optional>
#include <stdexcept>

namespace rotomill {

using toolpath_detail::StepGrid;

double scallop_step_over(double radius, double scallop) {
  if (!(scallop > 0.0) || !(radius > 0.0)) throw UsageError("--scallop: the scallop height must be positive");
  const double h = std::min(scallop, radius);
  return 2.0 * std::sqrt(h * (2.0 * radius - h));
}

double estimated_seconds(const Toolpath& path, const Machine& machine) {
  double minutes = 0.0;
  Vec3 at = Vec3::Zero();
  bool started = false;
  for (const Move& m : path.moves) {
    if (started) {
      const double length = (m.tip - at).norm();
      const double speed = m.kind == MoveKind::rapid ? machine.rapid_feed : std::min(m.feed, machine.max_feed);
      if (speed > 0.0) minutes += length / speed;
    }
    at = m.tip;
    started = true;
  }
  return 60.0 * minutes;
}

namespace {

StepGrid make_grid(const BoundingBox& box, double spacing) {
  StepGrid grid;
  grid.shape = make_height_map(box.min.x(), box.max.x(), box.min.y(), box.max.y(), spacing);
  grid.shape.z.clear();
  return grid;
}

// The voxels' top seen from the step, on a map as fine as the voxels (the finest grid's
// spacing at most) over the step's box: grown by half a voxel diagonal up and sideways, so never
// below or inside the material it stands for.
HeightMap voxel_map(const VoxelGrid& material, const Mat4& to_step, const BoundingBox& box, double finest) {
  const double grow = 0.5 * std::sqrt(3.0) * material.spacing;
  HeightMap map = make_height_map(box.min.x(), box.max.x(), box.min.y(), box.max.y(), std::min(finest, material.spacing));
  voxel_top(material, to_step, grow, map);
  StepGrid grid;
  grid.shape = map;
  map.z = toolpath_detail::disc_max(map.z, grid, grow);
  return map;
}

// The material's top over the grid: the stock mesh's, raised to the highest voxel top within half
// a cell diagonal of each node (a wall thinner than the grid's spacing stands between its nodes:
// the nodes beside it see it).
std::vector<double> standing_top(std::vector<double> top, const HeightMap* voxels, const StepGrid& grid) {
  if (!voxels) return top;
  const double reach = 0.5 * std::sqrt(2.0) * grid.shape.spacing + 1e-9;
  const double h = voxels->spacing;
  for (int j = 0; j < grid.shape.ny; ++j)
    for (int i = 0; i < grid.shape.nx; ++i) {
      const double x = grid.x(i), y = grid.y(j);
      const int i0 = std::max(0, static_cast<int>(std::floor((x - reach - voxels->x0) / h)));
      const int i1 = std::min(voxels->nx - 1, static_cast<int>(std::ceil((x + reach - voxels->x0) / h)));
      const int j0 = std::max(0, static_cast<int>(std::floor((y - reach - voxels->y0) / h)));
      const int j1 = std::min(voxels->ny - 1, static_cast<int>(std::ceil((y + reach - voxels->y0) / h)));
      double& t = top[grid.id(i, j)];
      for (int b = j0; b <= j1; ++b)
        for (int a = i0; a <= i1; ++a) t = std::max(t, voxels->at(a, b));
    }
  return top;
}

// Where the flutes went: the roughing's lowered material and the finisher's swept surface over
// the nodes its passes go through, on the finishing grid.
HeightMap removal_surface(const std::vector<double>& roughed, const std::vector<double>& before,
                          const toolpath_detail::FinishingResult& finishing, const StepGrid& fine,
                          const ToolAssembly& finisher) {
  constexpr double kNever = 1.0e6;
  HeightMap removal = fine.shape;
  removal.z.resize(roughed.size());
  for (std::size_t k = 0; k < roughed.size(); ++k) removal.z[k] = roughed[k] < before[k] ? roughed[k] : kNever;
  HeightMap tip = fine.shape;
  tip.z.assign(fine.size(), kNever);
  for (std::size_t k = 0; k < fine.size(); ++k)
    if (finishing.visited[k]) tip.z[k] = finishing.tip[k];
  Tool ball;
  ball.shape = finisher.kind == CutterKind::ball ? CutterShape::ball : CutterShape::flat;
  ball.diameter = finisher.diameter;
  ball.holder_diameter = 0.0;
  const HeightMap swept = swept_surface(tip, ball);
  for (std::size_t k = 0; k < fine.size(); ++k) removal.z[k] = std::min(removal.z[k], swept.z[k]);
  return removal;
}

// The surface no flute may cut into, in the step frame: the faces of the target, and of `model_to_keep`,
// that face the tool (n.z >= 0). A cutter coming down meets a closed solid first on its lower
// half, where the solid's normal points up, and the highest point of a closed solid over a spot
// lies on such a face too: the faces turned away change no drop, and no top but within the
// rasteriser's half-micrometre tolerance beside a silhouette (and they are a good part of a
// step's target: the stock's underside).
Mesh protected_surface(const Mesh& target, const Mesh* model_to_keep, const Mat4& to_step) {
  Mesh out;
  const auto add = [&](const Mesh& solid) {
    const int base = static_cast<int>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), solid.vertices.begin(), solid.vertices.end());
    for (const Face& f : solid.faces) {
      const Vec3& a = solid.vertices[f[0]];
      const Vec3 n = (solid.vertices[f[1]] - a).cross(solid.vertices[f[2]] - a);
      if (n.z() >= 0.0) out.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    }
  };
  add(target);
  if (model_to_keep) add(transformed(*model_to_keep, to_step));
  return out;
}

}  // namespace

namespace {

// What a step's tool paths need of its stock, target, tools and zones alone: everything but
// the material as the steps before it leave it, so that it can be made ahead, while the step
// before is planned.
struct PreparedStep {
  StepToolpaths out;  // identity and safe height filled
  BoundingBox box;
  StepGrid rough, fine;
  double finest = 0.0;
  std::vector<double> rough_zones, rough_floor, rough_stock_top;
  std::vector<double> fine_zones, fine_stock_top;
  std::vector<char> removed;  // fine nodes where the step exposes the target
  toolpath_detail::FinishingMaps finishing;
};

PreparedStep prepare_step(const FabricationStep& step, const Mesh& stock, const ToolSet& tools, const Machine& machine,
                          const std::vector<HeldZone>& zones, double stock_radius, const ToolpathOptions& options,
                          const VoxelGrid* material, const Mesh* model_to_keep) {
  if (step.target.empty() || stock.empty())
    throw InputError("tool paths: step " + step.name + " has no stock or no target");
  PreparedStep prep;
  StepToolpaths& out = prep.out;
  out.step_index = step.index;
  out.name = step.name;
  out.kind = step.kind;
  out.a_deg = step.a_deg;
  out.machine_to_step = step.machine_to_step;

  BoundingBox box = bounding_box(stock);
  const BoundingBox target_box = bounding_box(step.target);
  box.min = box.min.cwiseMin(target_box.min);
  box.max = box.max.cwiseMax(target_box.max);
  // The material as it stands may reach beyond the step's stock mesh (a held ring of the stock
  // that the plan's stock for an end step leaves out): the maps cover all of it, or a wide
  // section near it would not see it. (Only the voxels' extent is read: it never changes.)
  if (material && !material->words.empty()) {
    const Mat3 rot = step.machine_to_step.topLeftCorner<3, 3>();
    const Vec3 shift = step.machine_to_step.topRightCorner<3, 1>();
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner = material->center((c & 1) ? material->size[0] - 1 : 0, (c & 2) ? material->size[1] - 1 : 0,
                                           (c & 4) ? material->size[2] - 1 : 0);
      const Vec3 p = rot * corner + shift;
      box.min = box.min.cwiseMin(p);
      box.max = box.max.cwiseMax(p);
    }
  }
  double top = step.kind == StepKind::side ? std::max(box.max.z(), stock_radius) : box.max.z();
  // A side step's retracts, links and moves between paths also clear the chuck and the tailstock
  // (a chuck wider than the stock stands above the stock's top: a tool crossing near its face at
  // the stock's safe height would meet it).
  if (step.kind == StepKind::side)
    for (const HeldZone& zone : zones) top = std::max(top, zone.radius);
  out.safe_z = top + machine.safe_clearance;
  const double grow = std::max(tools.roughing.radius(), tools.finishing.radius()) + 1.0;
  box.min -= Vec3(grow, grow, 0.0);
  box.max += Vec3(grow, grow, 0.0);
  prep.box = box;
  const std::vector<HeldZone> no_zones;
  const std::vector<HeldZone>& step_zones = step.kind == StepKind::side ? zones : no_zones;

  // Roughing with T1 on its grid; finishing with T2 on a grid of half its step-over (or finer).
  // The roughing's passes run on its grid's lines, a whole number of them a step-over apart: the
  // grid's spacing divides the step-over (the largest such spacing up to roughing_grid).
  const double step_over_rough = tools.roughing.cutting.step_over;
  prep.rough = make_grid(box, step_over_rough / std::ceil(step_over_rough / options.roughing_grid - 1e-9));
  const double step_over = scallop_step_over(tools.finishing.radius(), options.scallop);
  prep.finest = std::min(options.finishing_grid, 0.5 * step_over);
  prep.fine = make_grid(box, prep.finest);
  const StepGrid& fine = prep.fine;
  const Mesh surface = protected_surface(step.target, step.kind == StepKind::mold ? nullptr : model_to_keep, step.machine_to_step);
  tbb::parallel_invoke(
      [&] {
        prep.rough_zones = toolpath_detail::zones_floor(step_zones, prep.rough, tools.roughing, step.machine_to_step);
        prep.rough_floor = toolpath_detail::cutter_floor(surface, tools.roughing, options.stock_allowance, prep.rough);
        prep.rough_stock_top = toolpath_detail::top_of(stock, prep.rough);
      },
      [&] {
        // The surface the step exposes is the plan's (stock above target); the material the
        // finisher meets is what the roughing leaves of whatever stands.
        prep.fine_stock_top = toolpath_detail::top_of(stock, fine);
        const std::vector<double> target_top = toolpath_detail::top_of(surface, fine);
        prep.removed.resize(fine.size());
        for (std::size_t k = 0; k < fine.size(); ++k)
          prep.removed[k] = prep.fine_stock_top[k] > HeightMap::empty &&
                            prep.fine_stock_top[k] > target_top[k] + options.min_cut_depth;
        prep.fine_zones = toolpath_detail::zones_floor(step_zones, fine, tools.finishing, step.machine_to_step);
        prep.finishing = toolpath_detail::finishing_maps(surface, target_top, prep.removed, fine, tools.finishing, options);
      });
  return prep;
}

// The material as it stands, seen from the step (none for a step cut from its own block).
HeightMap standing_voxels_of(const PreparedStep& prep, const FabricationStep& step, const VoxelGrid* material) {
  return material ? voxel_map(*material, step.machine_to_step, prep.box, prep.finest) : HeightMap{};
}

// The step's tool paths from its preparation and the material as it stands (`voxels`, from
// standing_voxels_of; empty: the stock mesh alone).
StepToolpaths finish_step(PreparedStep&& prep, const FabricationStep& step, const ToolSet& tools,
                          const ToolpathOptions& options, const HeightMap& voxels) {
  StepToolpaths out = std::move(prep.out);
  const StepGrid& rough = prep.rough;
  const StepGrid& fine = prep.fine;
  const HeightMap* standing_voxels = voxels.z.empty() ? nullptr : &voxels;
  std::vector<double> standing;
  toolpath_detail::RoughingResult roughing;
  tbb::parallel_invoke(
      [&] {
        const std::vector<double> rough_top = standing_top(std::move(prep.rough_stock_top), standing_voxels, rough);
        roughing = toolpath_detail::plan_roughing(step.target, prep.rough_floor, rough_top, rough, tools.roughing,
                                                  prep.rough_zones, out.safe_z, options);
      },
      [&] { standing = standing_top(std::move(prep.fine_stock_top), standing_voxels, fine); });

  // What the roughing's passes leave of the material, on the finishing grid (their stadiums
  // replayed there: the coarse map knows the material at its nodes only).
  std::vector<double> left = standing;
  toolpath_detail::lower_under_level_moves(left, fine, roughing.path, tools.roughing.radius());
  toolpath_detail::FinishingResult finishing = toolpath_detail::plan_finishing(
      prep.finishing, left, prep.removed, fine, tools.finishing, prep.fine_zones, out.safe_z, options);
  out.unreached = finishing.unreached;
  out.roughing_left_max = std::max(0.0, finishing.thickest_cut - options.stock_allowance);

  if (roughing.path.slot_length > 0.0) {
    std::ostringstream w;
    w.precision(0);
    w << std::fixed << "roughing slots " << roughing.path.slot_length << " mm at full width (first passes into closed material)";
    out.warnings.push_back(w.str());
  }
  if (out.unreached.area > 0.0) {
    std::ostringstream w;
    w.precision(2);
    w << std::fixed << "the finishing assembly cannot reach " << out.unreached.area << " mm2 (" << out.unreached.volume
      << " mm3 left, up to " << out.unreached.max_depth << " mm thick)";
    if (out.unreached.stick_out_needed > tools.finishing.stick_out)
      w << "; a finisher sticking out " << std::ceil(out.unreached.stick_out_needed) << " mm would clear its holder";
    out.warnings.push_back(w.str());
  }
  out.removal = removal_surface(left, standing, finishing, fine, tools.finishing);
  if (!roughing.path.moves.empty()) out.paths.push_back(std::move(roughing.path));
  if (!finishing.path.moves.empty()) out.paths.push_back(std::move(finishing.path));
  return out;
}

}  // namespace

StepToolpaths plan_step_toolpaths(const FabricationStep& step, const Mesh& stock, const ToolSet& tools,
                                  const Machine& machine, const std::vector<HeldZone>& zones, double stock_radius,
                                  const ToolpathOptions& options, const VoxelGrid* material, const Mesh* model_to_keep) {
  PreparedStep prep = prepare_step(step, stock, tools, machine, zones, stock_radius, options, material, model_to_keep);
  const HeightMap voxels = standing_voxels_of(prep, step, material);
  return finish_step(std::move(prep), step, tools, options, voxels);
}

std::vector<StepToolpaths> plan_toolpaths(const std::vector<FabricationStep>& steps, const std::vector<const Mesh*>& stocks,
                                          const ToolSet& tools, const Machine& machine, const std::vector<HeldZone>& zones,
                                          double stock_radius, const ToolpathOptions& options, VoxelGrid& material,
                                          const std::function<void()>& step_done, const Mesh* model_to_keep) {
  if (stocks.size() != steps.size()) throw std::invalid_argument("plan_toolpaths: one stock per step");
  std::vector<StepToolpaths> paths(steps.size());
  if (steps.empty()) return paths;
  const auto material_of = [&](std::size_t s) -> VoxelGrid* { return steps[s].kind == StepKind::mold ? nullptr : &material; };
  const auto prepare = [&](std::size_t s) {
    return prepare_step(steps[s], *stocks[s], tools, machine, zones, stock_radius, options, material_of(s), model_to_keep);
  };
  // Step after step, each from the material the ones before it leave. Each step's preparation
  // (which reads the voxels' extent only) is made while an earlier step is planned: the next
  // one, and the one after it too when the next is a mold (planned in no time, it would leave
  // the cores idle while its successor is prepared). The material's map of a step is made first,
  // on every core, and the preparations start after it.
  std::vector<std::optional<PreparedStep>> prepared(steps.size());
  prepared[0] = prepare(0);
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const HeightMap voxels = standing_voxels_of(*prepared[s], steps[s], material_of(s));
    std::vector<std::size_t> wanted;
    for (std::size_t t = s + 1; t < steps.size() && t <= s + 2; ++t) {
      if (!prepared[t]) wanted.push_back(t);
      if (steps[t].kind != StepKind::mold) break;
    }
    std::vector<std::optional<PreparedStep>> made(wanted.size());
    std::exception_ptr failure;
    tbb::task_group ahead;
    if (!wanted.empty())
      ahead.run([&] {
        try {
          for (std::size_t w = 0; w < wanted.size(); ++w) made[w] = prepare(wanted[w]);
        } catch (...) {
          failure = std::current_exception();
        }
      });
    try {
      paths[s] = finish_step(std::move(*prepared[s]), steps[s], tools, options, voxels);
      prepared[s].reset();
      if (VoxelGrid* cut = material_of(s)) (void)remove_above(*cut, steps[s].machine_to_step, paths[s].removal);
    } catch (...) {
      ahead.wait();
      throw;
    }
    ahead.wait();
    if (failure) std::rethrow_exception(failure);
    for (std::size_t w = 0; w < wanted.size(); ++w) prepared[wanted[w]] = std::move(made[w]);
    paths[s].removal = HeightMap{};
    if (step_done) step_done();
  }
  return paths;
}

}  // namespace rotomill
