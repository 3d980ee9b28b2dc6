// SPDX-License-Identifier: GPL-3.0-or-later
// The fabrication sequence (paper 3.5): removal regions per milling direction, conflict matrix and
// order (3.5.2), the stock chain of exact Booleans, the two ends and the mold (3.5.3).
#include "details/nearest_distance.h"
#include "fabrication/stock_chain.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/mesh.h"
#include "rotomill/segmentation.h"
#include "rotomill/visibility.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <sstream>

namespace rotomill {
namespace {

// Runs build(i) once for each i, on whichever thread asks first: build_or_wait(i) returns when it
// is done (building it itself if nobody has started), build_ahead(i) builds it unless somebody has. A build runs
// isolated, so that its own parallel loops never pick up a waiting task that needs the build.
class OnceEach {
 public:
  OnceEach(std::size_t count, std::function<void(std::size_t)> build) : state_(count), failure_(count), build_(std::move(build)) {}

  void build_or_wait(std::size_t i) {
    if (!claim(i)) wait(i);
    if (failure_[i]) std::rethrow_exception(failure_[i]);
  }
  void build_ahead(std::size_t i) { claim(i); }

 private:
  enum : int { kFree, kBuilding, kDone };

  // Builds i if nobody has claimed it; false when somebody had.
  bool claim(std::size_t i) {
    int expected = kFree;
    if (!state_[i].compare_exchange_strong(expected, kBuilding)) return false;
    try {
      tbb::this_task_arena::isolate([&] { build_(i); });
    } catch (...) {
      failure_[i] = std::current_exception();  // build_or_wait(i) rethrows it
    }
    state_[i].store(kDone);
    state_[i].notify_all();
    return true;
  }
  void wait(std::size_t i) {
    for (int s = state_[i].load(); s != kDone; s = state_[i].load()) state_[i].wait(s);
  }

  std::vector<std::atomic<int>> state_;
  std::vector<std::exception_ptr> failure_;
  std::function<void(std::size_t)> build_;
};

// All the charts milled from one direction: one step.
struct Group {
  int label = 0;
  StepKind kind = StepKind::side;
  std::vector<int> charts;
  std::vector<int> faces;
  Mat4 to_step = Mat4::Identity();
  RemovalDomain domain;
  RemovalField field;  // walls, floors and cover, until the solid is made
  HeightGrid heights;  // the top of `solid` sampled on the grid
  Mesh solid;          // machine frame: what the step keeps, {z <= H} in its own frame
  std::vector<char> reached;  // per part face: lies in this step's removal region and is exposed to it
  int kept_off = 0;           // faces of other charts whose centroids keep_off_protected_centroids kept out of reach
};

std::string format_angle(double degrees) {
  std::ostringstream out;
  const double rounded = std::round(degrees * 10.0) / 10.0;
  if (rounded == std::round(rounded)) out << static_cast<long>(std::round(rounded));
  else out << rounded;
  return out.str();
}

// The stock as the chain starts from it, with the extent the removal grids must cover.
struct StockShape {
  Mesh mesh;                 // machine frame, closed
  double radius = 0.0;       // largest distance of the stock from the X axis, mm
  double half_length = 0.0;  // largest |x| of the stock, mm
};

StockShape stock_shape(const StockOptions& stock, const Mesh* stock_mesh, int segments) {
  StockShape shape;
  shape.mesh = stock_mesh ? *stock_mesh : stock_cylinder(stock, segments);
  for (const Vec3& p : shape.mesh.vertices) {
    shape.radius = std::max(shape.radius, std::hypot(p.y(), p.z()));
    shape.half_length = std::max(shape.half_length, std::abs(p.x()));
  }
  return shape;
}

// A stock given as a mesh must hold every part vertex at least `margin` inside.
void check_fits_mesh(const Mesh& part, const Mesh& stock, double margin) {
  const std::vector<char> inside = points_inside(stock, part.vertices);
  const std::vector<double> clearance = details_internal::nearest_distances(stock, part.vertices);
  double worst = 0.0;  // how far the part falls short of the margin, mm
  for (std::size_t v = 0; v < part.vertices.size(); ++v)
    worst = std::max(worst, inside[v] ? margin - clearance[v] : margin + clearance[v]);
  if (worst > 1e-9) {
    std::ostringstream msg;
    msg.precision(3);
    msg << std::fixed << "the model does not fit the stock mesh with the " << margin << " mm margin: it misses it by "
        << worst << " mm";
    throw InfeasibleError(msg.str());
  }
}

void check_fits(const Mesh& part, const StockOptions& stock) {
  double radius = 0.0, x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  for (const Vec3& p : part.vertices) {
    radius = std::max(radius, std::hypot(p.y(), p.z()));
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
  }
  const double radial = radius - (0.5 * stock.diameter - stock.margin);
  const double axial = std::max(x_max, -x_min) - (0.5 * stock.length - stock.margin);
  if (radial > 1e-9 || axial > 1e-9) {
    std::ostringstream msg;
    msg.precision(3);
    msg << std::fixed << "the model does not fit the stock with the " << stock.margin << " mm margin: it exceeds";
    if (radial > 1e-9) msg << " the radius by " << radial << " mm";
    if (radial > 1e-9 && axial > 1e-9) msg << " and";
    if (axial > 1e-9) msg << " the length by " << axial << " mm at one end";
    throw InfeasibleError(msg.str());
  }
}

// Lowest height, in the step frame, of the border of an end region: the level beyond which its
// step clears all the stock around the part ("remove the volume around", paper 3.5.3).
double end_level(const Mesh& step_part, const std::vector<std::array<int, 3>>& adjacency,
                 const std::vector<int>& face_label, const std::vector<int>& faces) {
  double level = std::numeric_limits<double>::infinity();
  for (int f : faces)
    for (int k = 0; k < 3; ++k) {
      const int g = adjacency[f][k];
      if (g >= 0 && face_label[g] == face_label[f]) continue;
      level = std::min({level, step_part.vertices[step_part.faces[f][k]].z(), step_part.vertices[step_part.faces[f][(k + 1) % 3]].z()});
    }
  if (level == std::numeric_limits<double>::infinity())
    for (int f : faces)
      for (int v : step_part.faces[f]) level = std::min(level, step_part.vertices[v].z());
  return level;
}

// A removal grid centred on the axis of the step frame, `pad` beyond the half extents given.
RemovalDomain centred_domain(double half_x, double half_y, double half_z, double pad) {
  RemovalDomain d;
  d.x_min = -half_x - pad;
  d.x_max = half_x + pad;
  d.y_min = -half_y - pad;
  d.y_max = half_y + pad;
  d.z_bottom = -half_z - pad;
  d.z_top = half_z + pad;
  return d;
}

RemovalDomain side_domain(const StockShape& stock, const FabricationOptions& o, double part_x_min, double part_x_max) {
  // Side frames keep the rotary axis on X: the stock is long in x and round in y, z.
  RemovalDomain d = centred_domain(stock.half_length, stock.radius, stock.radius, o.pad);
  // Side steps clear around the part only along its length: beyond it the stock holds the part.
  d.clear_x_min = part_x_min;
  d.clear_x_max = part_x_max;
  // Each side clears down to just below its axis plane; the opposite sides do the rest. Below,
  // not at: the planes of all sides would share the axis, and every triple of them meeting on one
  // line makes the exact Booleans fall back to slow exact arithmetic.
  d.clear_floor = -o.clearance;
  return d;
}

RemovalDomain end_domain(const StockShape& stock, const FabricationOptions& o, double level) {
  // End frames turn the axis to Z: the stock is round in x, y and long in z.
  RemovalDomain d = centred_domain(stock.radius, stock.radius, stock.half_length, o.pad);
  d.clear_x_min = -std::numeric_limits<double>::infinity();
  d.clear_x_max = std::numeric_limits<double>::infinity();
  // Slightly below the level, so the stub comes off entirely and no face of the cut lies in the
  // plane of a flat end face.
  d.clear_floor = level - o.clearance;
  return d;
}

// The two ends in milling order (paper 3.5.3): the larger end region first unless asked
// otherwise; -1 for an end without a group.
struct EndOrder {
  int first = -1, second = -1;  // group indices
  FirstEnd first_end = FirstEnd::top;
};
EndOrder order_ends(const std::vector<Group>& groups, const std::vector<int>& end_groups, const std::vector<double>& areas,
                    FirstEnd asked) {
  int top = -1, bottom = -1;
  for (int k : end_groups) (groups[k].kind == StepKind::top ? top : bottom) = k;
  auto area_of = [&](int k) {
    double s = 0.0;
    if (k >= 0)
      for (int f : groups[k].faces) s += areas[f];
    return s;
  };
  bool top_first = asked == FirstEnd::top || (asked == FirstEnd::larger && area_of(top) >= area_of(bottom));
  if (top < 0) top_first = false;
  if (bottom < 0) top_first = true;
  return {top_first ? top : bottom, top_first ? bottom : top, top_first ? FirstEnd::top : FirstEnd::bottom};
}

// Staggered clearing ends. A side step clears only along the part's length, so its clearance
// ends in a cliff across the stock at each end of the part. At the same x for every side step,
// these near-vertical sheets lie within a grid cell of each other and the bounding boxes of their
// faces overlap everywhere (kitten: two thirds of the chain's box overlaps), which corefinement
// pays for pair by pair. The side step at position i of the order therefore stops its clearing
// i * 2 cells inside the part's ends: the cliffs of two steps are then two cells apart and their
// boxes disjoint. The end steps clear all the stock beyond their end region's level anyway, so the
// stagger stays between the part's end and that level (without an end step at that end, none).
struct ClearingStagger {
  double bottom = 0.0, top = 0.0;  // mm per side position, inward from the part's -x and +x ends
};
ClearingStagger clearing_stagger(const std::vector<Group>& groups, const std::vector<int>& end_groups, std::size_t side_count,
                                 double part_x_min, double part_x_max, const FabricationOptions& options) {
  ClearingStagger stagger;
  if (side_count < 2) return stagger;
  const double most = 2.0 * options.grid_spacing;
  const double positions = static_cast<double>(side_count - 1);
  for (int k : end_groups) {
    const double level = groups[k].domain.clear_floor + options.clearance;  // in the end's frame: z = +x (top), -x (bottom)
    if (groups[k].kind == StepKind::top) stagger.top = std::clamp((part_x_max - level) / positions, 0.0, most);
    else stagger.bottom = std::clamp((-level - part_x_min) / positions, 0.0, most);
  }
  return stagger;
}

Vec3 group_direction(const Group& g) {
  // The step frame's +Z, in the machine frame.
  return g.to_step.block<3, 3>(0, 0).transpose().col(2);
}


// File stem of a step: "03_side_A132", "05_top", "06_mold".
std::string step_name(int index, StepKind kind, double a_deg) {
  std::ostringstream name;
  name.width(2);
  name.fill('0');
  name << index;
  name.width(0);
  name << '_' << step_kind_name(kind);
  if (kind == StepKind::side) name << "_A" << format_angle(a_deg);
  return name.str();
}

// The mold of the first end (paper 3.5.3): the stock's square section beyond that end's level,
// minus the part, in the second end's frame, where it sits under the part.
Mesh mold_target(const Group& first, const Group& second, const Mesh& part, const StockShape& stock,
                 const FabricationOptions& options) {
  const double a = stock.half_length, r = stock.radius;
  const double level = first.domain.clear_floor + options.clearance;  // first end's level, its step-frame height
  const Vec3 lo = first.kind == StepKind::top ? Vec3(level, -r, -r) : Vec3(-a, -r, -r);
  const Vec3 hi = first.kind == StepKind::top ? Vec3(a, r, r) : Vec3(-level, r, r);
  return transformed(mesh_difference(box_mesh(lo, hi), part, "mold of the first end"), second.to_step);
}

// The mold's step, milled before the second end, around its solid (mold_target).
FabricationStep make_mold(const Group& second, Mesh target, int index) {
  FabricationStep mold;
  mold.index = index;
  mold.kind = StepKind::mold;
  mold.label = -1;
  mold.direction = group_direction(second);
  mold.machine_to_step = second.to_step;
  mold.name = step_name(index, StepKind::mold, 0.0);
  mold.target = std::move(target);
  return mold;
}

}  // namespace

FabricationPlan plan_fabrication(const Mesh& part, const std::vector<int>& face_label, const std::vector<Chart>& charts,
                                 int side_count, const StockOptions& stock_options, const FabricationOptions& options,
                                 Progress* progress, const Mesh* stock_mesh) {
  const auto start = std::chrono::steady_clock::now();
  FabricationPlan plan;
  auto lap = [&plan, last = start](const char* name) mutable {  // nullptr: only restarts the clock
    const auto now = std::chrono::steady_clock::now();
    if (name) plan.timings.emplace_back(name, std::chrono::duration<double>(now - last).count());
    last = now;
  };
  if (static_cast<int>(face_label.size()) != part.num_faces())
    throw Error("plan_fabrication: one label per face is required");
  // The part must be a valid solid for the Booleans: checked alongside the stock's fit and the
  // visibility, which do not need it.
  std::string problem;
  bool part_valid = true;
  tbb::task_group part_check;
  part_check.run([&] { part_valid = is_valid_solid(part, &problem); });
  auto check_part = [&] {
    part_check.wait();
    if (!part_valid) throw Error("fabrication: the part cannot be milled as a solid: " + problem);
  };
  struct WaitOnExit {  // no task may outlive the part it checks, whatever throws first
    tbb::task_group& tasks;
    ~WaitOnExit() {
      try {
        tasks.wait();
      } catch (...) {  // check_part() reports the check's own failure; here another error is on its way
      }
    }
  } wait_on_exit{part_check};
  if (stock_mesh) {
    std::string why;
    if (!is_valid_solid(*stock_mesh, &why)) throw InputError("the stock mesh cannot be used: " + why);
    check_fits_mesh(part, *stock_mesh, stock_options.margin);
  } else {
    check_fits(part, stock_options);
  }
  const StockShape stock = stock_shape(stock_options, stock_mesh, options.stock_segments);
  const BoundingBox box = bounding_box(part);

  // One group per milling direction in use; end groups last.
  std::vector<Group> groups;
  auto group_of = [&](int label) -> Group& {
    for (Group& g : groups)
      if (g.label == label) return g;
    Group g;
    g.label = label;
    g.kind = is_side_label(label, side_count) ? StepKind::side
             : label == top_label(side_count) ? StepKind::top
                                              : StepKind::bottom;
    g.to_step = step_transform(label, side_count);
    groups.push_back(std::move(g));
    return groups.back();
  };
  for (const Chart& c : charts) group_of(c.label).charts.push_back(c.id);
  std::stable_sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.label < b.label; });
  for (int f = 0; f < part.num_faces(); ++f) {
    for (Group& g : groups)
      if (g.label == face_label[f]) {
        g.faces.push_back(f);
        break;
      }
  }

  const auto adjacency = face_adjacency(part);
  // Visibility of every face from every step's direction (machine frame).
  const VisibilityScene scene(part);
  const std::vector<double> areas = face_areas(part);
  std::vector<FaceBitset> visible(groups.size());
  for (std::size_t k = 0; k < groups.size(); ++k) visible[k] = scene.visible_faces(group_direction(groups[k]));
  std::vector<char> seen_by_own(part.num_faces(), 0);
  for (std::size_t k = 0; k < groups.size(); ++k)
    for (int f : groups[k].faces) seen_by_own[f] = visible[k].test(f);
  check_part();
  lap("checks and visibility");

  // Faces a step mills: exposed to its direction and inside its removal region {z >= H}.
  auto reached_faces = [&](const Group& g, const HeightGrid& heights, const FaceBitset& seen) {
    std::vector<char> reached(part.num_faces(), 0);
    const Mat3 r = g.to_step.block<3, 3>(0, 0);
    for (int f = 0; f < part.num_faces(); ++f) {
      if (!seen.test(f)) continue;
      const Vec3 c = r * scene.centroids()[f];
      reached[f] = c.z() >= heights.height(c.x(), c.y()) - options.conflict_tolerance;
    }
    return reached;
  };
  std::vector<int> side_groups, end_groups;
  for (int k = 0; k < static_cast<int>(groups.size()); ++k)
    (groups[k].kind == StepKind::side ? side_groups : end_groups).push_back(k);
  const EndOrder ends = order_ends(groups, end_groups, areas, options.first_end);
  const int first_group = ends.first, second_group = ends.second;
  plan.first_end = ends.first_end;
  // The milling order: the sides first, in the order of their conflicts (known once their walls
  // are), then the first and the second end.
  std::vector<int> sequence(side_groups.size(), -1);
  if (first_group >= 0) sequence.push_back(first_group);
  if (second_group >= 0) sequence.push_back(second_group);
  auto position_of = [&](int k) { return static_cast<std::size_t>(std::find(sequence.begin(), sequence.end(), k) - sequence.begin()); };
  ClearingStagger stagger;  // once the sides' walls are known (clearing_stagger)
  std::vector<char> reached_by_own_walls(part.num_faces(), 0);  // a side face its own step's walls reach (then too)

  // The removal solids, by position in the order. Nested clearances: each step keeps
  // clearance_step more clearance than the one before, so that the clearance surfaces of two
  // steps over the same region are offsets of the part at different distances, which never cross
  // (crossing copies of one offset make the chain's Booleans cut them into countless pieces), and
  // each lies above what the earlier steps left, which the Boolean then passes by.
  auto build_solid = [&](std::size_t i) {
    Group& g = groups[sequence[i]];
    g.domain.clearance_extra = options.clearance_step * static_cast<double>(i);
    if (g.kind == StepKind::side) {
      g.domain.clear_x_min += static_cast<double>(i) * stagger.bottom;
      g.domain.clear_x_max -= static_cast<double>(i) * stagger.top;
    }
    const Mesh step_part = transformed(part, g.to_step);
    // A side step also covers, between its grid points, the faces of other charts that their own
    // step reaches (the ends' solids are built before that is known): else it mills their steep
    // faces first. Faces their own step does not reach stay open to it.
    if (g.kind == StepKind::side) {
      std::vector<int> reached_elsewhere;
      for (int f = 0; f < part.num_faces(); ++f)
        if (face_label[f] != g.label && seen_by_own[f] && reached_by_own_walls[f]) reached_elsewhere.push_back(f);
      cover_between_grid_points(g.field, step_part, g.faces, reached_elsewhere);
    }
    HeightGrid heights = removal_heights(g.field, step_part, g.domain, options);
    if (g.kind == StepKind::side) {
      // The centroids of the faces of other charts that their own step mills stay out of this
      // side's reach, where the grid lets them (keep_off_protected_centroids); what the side
      // reaches otherwise, it keeps reaching. Not the ends: they come last, and what they mill of
      // other charts no other step would.
      const Mat3 r = g.to_step.block<3, 3>(0, 0);
      const FaceBitset& seen = visible[sequence[i]];
      std::vector<Vec3> centroids(part.num_faces(), Vec3::Zero());
      std::vector<int> protect, keep;
      for (int f = 0; f < part.num_faces(); ++f) {
        if (!seen.test(f)) continue;
        centroids[f] = r * scene.centroids()[f];
        const bool guarded = face_label[f] != g.label && seen_by_own[f] && reached_by_own_walls[f];
        (guarded ? protect : keep).push_back(f);
      }
      g.kept_off = keep_off_protected_centroids(heights, step_part, centroids, protect, keep, g.domain, options);
    }
    const HeightSolid kept = height_grid_solid(heights, g.domain.z_bottom);
    g.field = {};
    g.heights = kept.surface;
    g.solid = transformed(kept.solid, g.to_step.inverse());
    // What the step really mills, for the accounting of each step.
    g.reached = reached_faces(g, g.heights, visible[sequence[i]]);
    if (progress) progress->advance();
  };
  OnceEach solids(sequence.size(), build_solid);

  // Four ticks a step: walls, solid, chain, union.
  if (progress) progress->start_bar(static_cast<long>(4 * groups.size()));
  tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t k) {
    Group& g = groups[k];
    const Mesh step_part = transformed(part, g.to_step);
    g.domain = g.kind == StepKind::side
                   ? side_domain(stock, options, box.min.x(), box.max.x())
                   : end_domain(stock, options, end_level(step_part, adjacency, face_label, g.faces));
    // Each step's grid sits at its own fraction of a cell (golden-ratio steps), so that no two
    // removal solids, nor a solid and the stock's round coordinates, share vertex coordinates:
    // coincidences make corefinement slow.
    g.domain.phase_x = std::fmod(0.3819 + 0.6180 * static_cast<double>(k), 1.0);
    g.domain.phase_y = std::fmod(0.2361 + 0.7549 * static_cast<double>(k), 1.0);
    // Surfaces of other charts that their own step mills stay covered; the rest (hidden from
    // their own direction) may be milled from here rather than not at all (paper 3.5.3).
    std::vector<int> covered;
    for (int f = 0; f < part.num_faces(); ++f)
      if (face_label[f] != g.label && seen_by_own[f]) covered.push_back(f);
    const Mesh step_stock = transformed(stock.mesh, g.to_step);
    g.field = removal_field(step_part, g.faces, covered, g.domain, options, &step_stock);
    if (progress) progress->advance();
    // The ends' places in the order do not depend on the sides' conflicts: their solids are built
    // right away, on a core that the walls of the last sides would leave idle.
    if (g.kind != StepKind::side) solids.build_ahead(position_of(static_cast<int>(k)));
  });
  lap("walls");

  // Which faces each side reaches, for the order: the clearance keeps every step away from the
  // faces it does not mill, so the walls, floors and cover alone decide.
  for (int k : side_groups) groups[k].reached = reached_faces(groups[k], groups[k].field.walls, visible[k]);
  for (int k : side_groups)
    for (int f : groups[k].faces) reached_by_own_walls[f] = groups[k].reached[f];
  // An end step clears all around its region: its faces that its axial direction sees count as
  // reached by it (its walls are not kept until then; covering them from the sides left the
  // unmilled area unchanged on every shared model).
  for (int k : end_groups)
    for (int f : groups[k].faces) reached_by_own_walls[f] = seen_by_own[f];

  plan.surface_area = 0.0;
  for (double a : areas) plan.surface_area += a;
  // Conflict matrix of eq. 6 between the side groups, compared by label (spec 12.4).
  const int n = static_cast<int>(side_groups.size());
  plan.conflicts.assign(n, std::vector<double>(n, 0.0));
  for (int c = 0; c < n; ++c) {
    plan.side_labels.push_back(groups[side_groups[c]].label);
    for (int d = 0; d < n; ++d) {
      if (c == d) continue;
      const Group& gc = groups[side_groups[c]];
      const int label_d = groups[side_groups[d]].label;
      for (int f = 0; f < part.num_faces(); ++f)
        if (gc.reached[f] && face_label[f] == label_d) plan.conflicts[c][d] += areas[f];
    }
  }
  const std::vector<int> side_order = conflict_order(plan.conflicts);
  plan.order_cost = order_cost(plan.conflicts, side_order);

  lap("order");
  for (std::size_t c = 0; c < side_order.size(); ++c) sequence[c] = side_groups[side_order[c]];

  // The sides' clearing ends, staggered by position (the end steps clear beyond their levels).
  stagger = clearing_stagger(groups, end_groups, side_order.size(), box.min.x(), box.max.x(), options);

  // The chain (sequential) starts as soon as the first solid is made: the others are built ahead
  // of it by the other cores, or by the chain itself when it gets to one first.
  tbb::task_group ahead;
  for (std::size_t i = 1; i < sequence.size(); ++i) ahead.run([&solids, i] { solids.build_ahead(i); });
  // The floats of the STL files: every mesh is rounded in the frame it is written in, and mended
  // where the rounding turned faces over, so that what the plan holds is what the files hold.
  // Each is rounded as soon as it exists (the chain's results as they come), on the cores the
  // chain leaves idle.
  const std::size_t step_count = sequence.size();
  std::vector<FloatRounding> target_rounding(step_count), stock_rounding(step_count);
  FloatRounding mold_rounding;
  auto in_step_frame = [&](const Mesh& solid, std::size_t i, FloatRounding* report) {
    return round_to_float_solid(transformed(solid, groups[sequence[i]].to_step), report);
  };
  std::vector<Mesh> step_stocks(step_count), step_targets(step_count);
  ahead.run([&] { step_stocks[0] = in_step_frame(stock.mesh, 0, &stock_rounding[0]); });
  // The mold needs only the part and the first end: it is made alongside too.
  Mesh mold;
  if (first_group >= 0 && second_group >= 0)
    ahead.run([&] {
      mold = round_to_float_solid(mold_target(groups[first_group], groups[second_group], part, stock, options), &mold_rounding);
    });
  // One solid per step: each target keeps the shell around the part (a cavity the union with the
  // part closes is filled: no tool could open it), and is then copied into the frames of its two
  // files (this step's target, the next step's stock).
  std::vector<ShellCleanup> closed_shells(step_count);
  std::vector<double> result_volumes(step_count);
  double waste_max_thickness = 0.0;
  auto result_ready = [&](std::size_t i, Mesh& result) {
    closed_shells[i] = keep_main_shell(result);
    result_volumes[i] = signed_volume(result);
    tbb::parallel_invoke([&] { step_targets[i] = in_step_frame(result, i, &target_rounding[i]); },
                         [&] {
                           if (i + 1 < step_count) {
                             step_stocks[i + 1] = in_step_frame(result, i + 1, &stock_rounding[i + 1]);
                           } else if (!result.vertices.empty()) {  // the final part: how thick its waste is
                             waste_max_thickness = 0.0;
                             for (double d : details_internal::nearest_distances(part, result.vertices))
                               waste_max_thickness = std::max(waste_max_thickness, d);
                           }
                         });
  };

  // The stock chain (paper 3.5.3, stock_chain.cpp): result_i = part ∪ (stock ∩ K_0 ∩ ... ∩ K_i).
  auto removal_solid = [&](std::size_t i) -> const Mesh& {
    solids.build_or_wait(i);
    return groups[sequence[i]].solid;
  };
  auto step_what = [&](std::size_t i, const char* operation) {
    const Group& g = groups[sequence[i]];
    return std::string("fabrication step ") + std::to_string(i) + " (" + step_kind_name(g.kind) + ", label " +
           std::to_string(g.label) + "): " + operation;
  };
  fabrication_internal::StockChain chain;
  try {
    chain = fabrication_internal::stock_chain(stock.mesh, sequence.size(), removal_solid, part, options.exact_booleans,
                                              options.local_booleans, step_what, progress, result_ready);
  } catch (...) {
    ahead.wait();  // no task may outlive the groups it builds
    throw;
  }
  ahead.wait();
  plan.exact_chain = chain.exact;
  plan.timings.emplace_back("solids and chain", chain.chain_seconds);
  plan.timings.emplace_back("unions", chain.union_tail_seconds);
  lap(nullptr);  // the chain timed itself, split at its last intersection
  std::vector<Mesh>& results = chain.results;
  auto add_rounding = [&plan](const FloatRounding& r) {
    plan.float_rounding.collapsed += r.collapsed;
    plan.float_rounding.flipped += r.flipped;
    plan.float_rounding.defective_faces += r.defective_faces;
  };
  for (std::size_t i = 0; i < step_count; ++i) add_rounding(target_rounding[i]), add_rounding(stock_rounding[i]);
  add_rounding(mold_rounding);

  std::vector<char> milled(part.num_faces(), 0);
  double previous_volume = signed_volume(stock.mesh);
  double carried_loose = 0.0;
  int carried_pieces = 0;
  int index = 0;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const int k = sequence[i];
    const Group& g = groups[k];
    if (k == second_group && first_group >= 0) {
      plan.steps.push_back(make_mold(g, std::move(mold), index));
      ++index;
    }
    FabricationStep step;
    step.index = index;
    step.kind = g.kind;
    step.label = g.label;
    step.charts = g.charts;
    std::sort(step.charts.begin(), step.charts.end());
    step.a_deg = g.kind == StepKind::side ? label_angle_deg(g.label, side_count) : 0.0;
    step.direction = group_direction(g);
    step.machine_to_step = g.to_step;
    step.name = step_name(index, g.kind, step.a_deg);
    step.kept_off_faces = g.kept_off;
    for (int f = 0; f < part.num_faces(); ++f) {
      if (!g.reached[f] || milled[f]) continue;
      milled[f] = 1;
      (face_label[f] == g.label ? step.own_area : step.wrong_direction_area) += areas[f];
    }
    plan.wrong_direction_area += step.wrong_direction_area;
    const ShellCleanup& closed = closed_shells[i];
    step.chips = chain.cut_free[i].loose + closed.loose;
    step.chips_volume = chain.cut_free[i].loose_volume + closed.loose_volume;
    if (chain.exact) {
      // the exact chain carries the pieces on: those of the steps before come back, cut further
      step.chips_volume = std::max(0.0, closed.loose_volume - carried_loose);
      step.chips = std::max(0, closed.loose - carried_pieces);
      carried_loose = closed.loose_volume;
      carried_pieces = closed.loose;
    }
    step.voids_filled = closed.void_volume + chain.cut_free[i].void_volume;
    const double result_volume = result_volumes[i];
    step.clearance = options.clearance + g.domain.clearance_extra;
    if (g.kind == StepKind::side) {  // side frames keep machine x
      step.clearing_x_min = g.domain.clear_x_min;
      step.clearing_x_max = g.domain.clear_x_max;
    }
    step.volume_removed = previous_volume - result_volume;
    step.stock = std::move(step_stocks[i]);
    step.target = std::move(step_targets[i]);
    previous_volume = result_volume;
    plan.steps.push_back(std::move(step));
    ++index;
  }
  for (int f = 0; f < part.num_faces(); ++f)
    if (!milled[f]) plan.unmilled_area += areas[f];

  lap("steps");
  if (!results.empty()) plan.final_part = std::move(results.back());
  plan.model_volume = signed_volume(part);
  plan.final_volume = previous_volume;
  plan.waste_volume = plan.final_volume - plan.model_volume;
  plan.waste_max_thickness = waste_max_thickness;
  lap("waste");
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return plan;
}

}  // namespace rotomill
