// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/steps_output.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <unistd.h>

#include <cmath>
#include <sstream>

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
      out << " (removes " << fixed(step.volume_removed, 0) << " mm3"
          << (step.wrong_direction_area > 0.0 ? "; mills " + fixed(step.wrong_direction_area, 1) + " mm2 of other charts" : "")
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

void write_fabrication(const FabricationPlan& plan, const std::filesystem::path& directory) {
  namespace fs = std::filesystem;
  const fs::path final_dir = directory / "steps";
  const fs::path temp_dir = directory / ("steps.tmp-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(temp_dir, ec);
  fs::create_directories(temp_dir, ec);
  if (ec) throw IoError(temp_dir.string() + ": cannot create directory: " + ec.message());
  try {
    for (const FabricationStep& step : plan.steps) {
      if (!step.stock.empty()) write_stl(temp_dir / fs::path(step_stock_file(step)).filename(), step.stock);
      write_stl(temp_dir / fs::path(step_target_file(step)).filename(), step.target);
    }
  } catch (...) {
    fs::remove_all(temp_dir, ec);
    throw;
  }
  fs::remove_all(final_dir, ec);
  fs::rename(temp_dir, final_dir, ec);
  if (ec) {
    fs::remove_all(temp_dir, ec);
    throw IoError(final_dir.string() + ": cannot move the steps into place: " + ec.message());
  }
  const std::string sheet = setup_sheet(plan);
  write_file_atomically(directory / "setup.md", [&](std::ostream& out) { out << sheet; });
}

}  // namespace rotomill::pipeline_internal
