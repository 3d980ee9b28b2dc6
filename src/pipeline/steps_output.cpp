// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/steps_output.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

namespace rotomill::pipeline_internal {
namespace {

std::string fixed(double value, int digits) {
  std::ostringstream out;
  out.precision(digits);
  out << std::fixed << value;
  return out.str();
}

// The workshop sheet: one numbered line per step, in order, with what to load into the CAM.
std::string setup_sheet(const FabricationPlan& plan) {
  std::ostringstream out;
  out << "# Setup sheet\n\n"
      << "Units: millimetres. Every STL is in its step's frame: the tool comes from +Z. Side steps keep the\n"
      << "rotary axis on X through the origin; load the stock and target of a step as the stock and the model\n"
      << "of any 3-axis CAM program.\n\n";
  for (const FabricationStep& step : plan.steps) {
    out << step.index + 1 << ". " << setup_line(step, plan.first_end);
    if (step.kind != StepKind::mold)
      out << " (removes " << fixed(step.volume_removed, 0) << " mm3, keeps " << fixed(step.clearance, 2)
          << " mm off the surfaces of other steps"
          << (step.wrong_direction_area > 0.0 ? "; mills " + fixed(step.wrong_direction_area, 1) + " mm2 of other charts" : "")
          << (step.chips > 0 ? "; cuts " + std::to_string(step.chips) + " loose piece(s) free, " + fixed(step.chips_volume, 1) +
                                   " mm3 in all: they fall away"
                             : "")
          << ")";
    out << "\n";
  }
  out << "\nLeft on the part after the last step: " << fixed(plan.waste_volume, 0) << " mm3 of stock ("
      << fixed(100.0 * plan.waste_volume / plan.model_volume, 2) << "% of the model volume), at most "
      << fixed(plan.waste_max_thickness, 2) << " mm thick, along the chart borders: remove it by hand.\n";
  return out.str();
}

}  // namespace

std::string step_stock_file(const FabricationStep& step) {
  return step.kind == StepKind::mold ? std::string() : "steps/" + step.name + "_stock.stl";
}

std::string step_target_file(const FabricationStep& step) {
  return step.kind == StepKind::mold ? "steps/" + step.name + ".stl" : "steps/" + step.name + "_target.stl";
}

namespace {

nlohmann::ordered_json rows(const Mat4& m) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (int i = 0; i < 4; ++i) out.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return out;
}

const char* first_end_name(FirstEnd end) {
  return end == FirstEnd::top ? "top" : end == FirstEnd::bottom ? "bottom" : "larger";
}

}  // namespace

nlohmann::ordered_json steps_json(const FabricationPlan& plan) {
  nlohmann::ordered_json steps = nlohmann::ordered_json::array();
  for (const FabricationStep& s : plan.steps) {
    nlohmann::ordered_json step = {{"index", s.index},
                                   {"kind", step_kind_name(s.kind)},
                                   {"label", s.label},
                                   {"charts", s.charts},
                                   {"a_deg", s.a_deg},
                                   {"direction", {s.direction.x(), s.direction.y(), s.direction.z()}},
                                   {"transform", rows(s.machine_to_step)},
                                   {"stock", s.kind == StepKind::mold ? nlohmann::ordered_json(nullptr)
                                                                      : nlohmann::ordered_json(step_stock_file(s))},
                                   {"target", step_target_file(s)},
                                   {"clearance_mm", s.clearance},
                                   {"volume_removed_mm3", s.volume_removed},
                                   {"chips", s.chips},
                                   {"chips_mm3", s.chips_volume},
                                   {"voids_filled_mm3", s.voids_filled},
                                   {"own_area_mm2", s.own_area},
                                   {"wrong_direction_area_mm2", s.wrong_direction_area},
                                   {"kept_off_faces", s.kept_off_faces},
                                   {"setup", setup_line(s, plan.first_end)}};
    if (s.kind == StepKind::side) step["clearing_x_mm"] = {s.clearing_x_min, s.clearing_x_max};
    steps.push_back(std::move(step));
  }
  return steps;
}

nlohmann::ordered_json fabrication_json(const FabricationPlan& plan, const FabricationOptions& options) {
  nlohmann::ordered_json timings = nlohmann::ordered_json::object();
  for (const auto& [name, seconds] : plan.timings) timings[name] = seconds;
  const double area = plan.surface_area > 0.0 ? plan.surface_area : 1.0;
  const double volume = plan.model_volume > 0.0 ? plan.model_volume : 1.0;
  return {{"first_end", first_end_name(plan.first_end)},
          {"side_labels", plan.side_labels},
          {"conflicts_mm2", plan.conflicts},
          {"order_cost_mm2", plan.order_cost},
          {"wrong_direction_area_mm2", plan.wrong_direction_area},
          {"wrong_direction_area_fraction", plan.wrong_direction_area / area},
          {"unmilled_area_mm2", plan.unmilled_area},
          {"unmilled_area_fraction", plan.unmilled_area / area},
          {"model_volume_mm3", plan.model_volume},
          {"final_volume_mm3", plan.final_volume},
          {"waste_volume_mm3", plan.waste_volume},
          {"waste_volume_fraction", plan.waste_volume / volume},
          {"waste_max_thickness_mm", plan.waste_max_thickness},
          {"wall_angle_deg", options.wall_angle_deg},
          {"grid_spacing_mm", options.grid_spacing},
          {"clearance_mm", options.clearance},
          {"clearance_step_mm", options.clearance_step},
          {"boolean_arithmetic", plan.exact_chain ? "exact" : "rounded"},
          {"local_booleans", options.local_booleans},
          {"float_rounding", {{"collapsed_edges", plan.float_rounding.collapsed},
                              {"flipped_caps", plan.float_rounding.flipped},
                              {"defective_faces", plan.float_rounding.defective_faces}}},
          {"timings_s", timings},
          {"seconds", plan.seconds}};
}

void write_fabrication(const FabricationPlan& plan, const std::filesystem::path& directory, const std::string& sheet_appendix) {
  namespace fs = std::filesystem;
  write_directory_atomically(directory / "steps", [&](const fs::path& dir) {
    // The files are independent and large (150 MB on david): written on all cores. A failure
    // in one stops the others and reaches the caller, and the directory is not put in place.
    std::vector<std::pair<fs::path, const Mesh*>> files;
    for (const FabricationStep& step : plan.steps) {
      if (!step.stock.empty()) files.emplace_back(dir / fs::path(step_stock_file(step)).filename(), &step.stock);
      files.emplace_back(dir / fs::path(step_target_file(step)).filename(), &step.target);
    }
    tbb::parallel_for(std::size_t{0}, files.size(), [&](std::size_t i) { write_stl(files[i].first, *files[i].second); });
  });
  const std::string sheet = setup_sheet(plan) + sheet_appendix;
  write_file_atomically(directory / "setup.md", [&](std::ostream& out) { out << sheet; });
}

}  // namespace rotomill::pipeline_internal
