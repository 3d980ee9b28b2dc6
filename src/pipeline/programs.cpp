// SPDX-License-Identifier: GPL-3.0-or-later
// The plan's programs: tool paths per step, set-ups, G-code files and their reports.
#include "pipeline/programs.h"
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace rotomill::pipeline_internal {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

// The block the mold is milled from: the box around its solid.
Mesh block_around(const Mesh& mesh) {
  const BoundingBox box = bounding_box(mesh);
  return box_mesh(box.min, box.max);
}

double top_of_mesh(const Mesh& mesh) {
  double top = -std::numeric_limits<double>::infinity();
  for (const Vec3& v : mesh.vertices) top = std::max(top, v.z());
  return top;
}

std::string two_digits(int n) {
  std::ostringstream s;
  s.width(2);
  s.fill('0');
  s << n;
  return s.str();
}

std::string fixed(double value, int digits) {
  std::ostringstream s;
  s.precision(digits);
  s << std::fixed << value;
  return s.str();
}

}  // namespace

std::vector<SetupProgram> plan_programs(const FabricationPlan& plan, const Mesh& model, const StockOptions& stock,
                                        const PlanOptions& options, Progress& progress) {
  const std::vector<HeldZone> zones = held_zones(options.machine, stock.length, stock.diameter, stock.margin);
  const std::vector<FabricationStep>& steps = plan.steps;
  std::vector<Mesh> blocks(steps.size());
  for (std::size_t s = 0; s < steps.size(); ++s)
    if (steps[s].kind == StepKind::mold) blocks[s] = block_around(steps[s].target);
  // Step after step, each from the material the ones before it really leave (voxels): where an
  // earlier step could not reach, a later one meets material, not air. The mold is cut from its
  // own block.
  SimulationStock cylinder;
  cylinder.diameter = stock.diameter;
  cylinder.length = stock.length;
  cylinder.margin = stock.margin;
  VoxelGrid material = stock_voxels(cylinder, options.toolpath.material_resolution);
  std::vector<const Mesh*> stocks(steps.size());
  for (std::size_t s = 0; s < steps.size(); ++s) stocks[s] = steps[s].kind == StepKind::mold ? &blocks[s] : &steps[s].stock;
  progress.start_bar(static_cast<long>(steps.size()));
  std::vector<StepToolpaths> paths = plan_toolpaths(steps, stocks, options.tools, options.machine, zones, 0.5 * stock.diameter,
                                                    options.toolpath, material, [&] { progress.advance(1); }, &model);

  std::vector<SetupProgram> programs;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const FabricationStep& step = steps[s];
    const bool side = step.kind == StepKind::side;
    if (!side || programs.empty() || programs.back().name != "sides") {
      SetupProgram p;
      p.name = side ? "sides" : step_kind_name(step.kind);
      p.file_stem = two_digits(static_cast<int>(programs.size()) + 1) + "_" + p.name;
      p.rotary = side;
      if (side) {
        p.work_offset = Vec3(0.5 * stock.length, 0.0, 0.0);
        p.work_zero = "X0 at the stock's chuck-side (-X) face, Y0 Z0 on the rotary axis; A0 as the plan's machine frame";
      } else {
        const Mesh& from = step.kind == StepKind::mold ? blocks[s] : step.stock;
        const double top = top_of_mesh(from);
        p.work_offset = Vec3(0.0, 0.0, -top);
        p.work_zero = step.kind == StepKind::mold
                          ? "X0 Y0 at the centre of the mold block (on the part's axis), Z0 on its top face"
                          : "X0 Y0 on the part's axis (the former rotary axis), Z0 on the top face of the stock standing up";
      }
      programs.push_back(std::move(p));
    }
    SetupProgram& p = programs.back();
    // Each step keeps its own safe height; the program's is the highest, where A turns.
    p.safe_z = std::max(p.steps.empty() ? -1e9 : p.safe_z, paths[s].safe_z);
    p.steps.push_back(std::move(paths[s]));
  }
  return programs;
}

double program_seconds(const SetupProgram& program, const Machine& machine) {
  constexpr double kToolChange = 30.0;  // s, a manual change with the spindle stopped
  double seconds = 0.0, a = 0.0;
  int tool = 0;
  for (const StepToolpaths& step : program.steps) {
    if (program.rotary) {
      seconds += 60.0 * std::abs(step.a_deg - a) / machine.rotary_rapid;
      a = step.a_deg;
    }
    for (const Toolpath& path : step.paths) {
      if (path.tool != tool) seconds += kToolChange;
      tool = path.tool;
      seconds += estimated_seconds(path, machine);
    }
  }
  return seconds;
}

std::string program_file(const SetupProgram& program, Dialect dialect) {
  const std::string sub = std::string(dialect_name(dialect));
  return "gcode/" + program.file_stem + (sub == "linuxcnc" ? "" : "_" + sub) + "." + file_extension(dialect);
}

void write_programs(const std::vector<SetupProgram>& programs, const PlanOptions& options, const fs::path& directory) {
  write_directory_atomically(directory / "gcode", [&](const fs::path& dir) {
    for (const Dialect dialect : options.posts) {
      PostOptions post = options.post;
      post.dialect = dialect;
      for (const SetupProgram& p : programs) {
        const std::string text = post_program(p, options.tools, options.machine, post);
        write_file_atomically(dir / fs::path(program_file(p, dialect)).filename(), [&](std::ostream& out) { out << text; });
      }
    }
  });
}

namespace {

ordered_json tool_json(const ToolAssembly& t) {
  return {{"number", t.number}, {"name", t.name}, {"kind", t.kind == CutterKind::ball ? "ball" : "flat"},
          {"diameter_mm", t.diameter}, {"flutes", t.flutes}, {"flute_length_mm", t.flute_length},
          {"neck_diameter_mm", t.neck_diameter}, {"neck_length_mm", t.neck_length}, {"taper_length_mm", t.taper_length},
          {"shank_diameter_mm", t.shank_diameter}, {"stick_out_mm", t.stick_out},
          {"holder_diameter_mm", t.holder_diameter}, {"holder_length_mm", t.holder_length},
          {"spindle_rpm", t.cutting.spindle_rpm}, {"feed_mm_min", t.cutting.feed},
          {"plunge_feed_mm_min", t.cutting.plunge_feed}, {"step_down_mm", t.cutting.step_down},
          {"step_over_mm", t.cutting.step_over}, {"ramp_angle_deg", t.cutting.ramp_angle_deg}};
}

}  // namespace

ordered_json programs_json(const std::vector<SetupProgram>& programs, const PlanOptions& options) {
  const Machine& m = options.machine;
  ordered_json doc;
  doc["machine"] = {{"name", m.name}, {"rotary_letter", std::string(1, m.rotary_letter)},
                    {"rotary_direction", m.rotary_direction}, {"safe_clearance_mm", m.safe_clearance},
                    {"rapid_feed_mm_min", m.rapid_feed}, {"max_feed_mm_min", m.max_feed}};
  doc["tools"] = {{"material", options.tools.material}, {"roughing", tool_json(options.tools.roughing)},
                  {"finishing", tool_json(options.tools.finishing)}};
  ordered_json list = ordered_json::array();
  for (const SetupProgram& p : programs) {
    ordered_json files = ordered_json::object();
    for (const Dialect d : options.posts) files[dialect_name(d)] = program_file(p, d);
    ordered_json steps = ordered_json::array();
    double cut = 0.0, rapid = 0.0, left_area = 0.0, left_volume = 0.0, left_max = 0.0;
    std::vector<int> tools;
    for (const StepToolpaths& st : p.steps) {
      ordered_json paths = ordered_json::array();
      for (const Toolpath& t : st.paths) {
        paths.push_back({{"operation", t.operation}, {"tool", t.tool}, {"moves", t.moves.size()},
                         {"passes", t.passes}, {"cut_length_mm", t.cut_length}, {"rapid_length_mm", t.rapid_length},
                         {"ramp_length_mm", t.ramp_length}, {"slot_length_mm", t.slot_length}, {"plunges", t.plunges},
                         {"estimated_s", estimated_seconds(t, m)}});
        cut += t.cut_length;
        rapid += t.rapid_length;
        if (std::find(tools.begin(), tools.end(), t.tool) == tools.end()) tools.push_back(t.tool);
      }
      ordered_json transform = ordered_json::array();
      for (int r = 0; r < 4; ++r) transform.push_back({st.machine_to_step(r, 0), st.machine_to_step(r, 1), st.machine_to_step(r, 2), st.machine_to_step(r, 3)});
      steps.push_back({{"step", st.step_index}, {"name", st.name}, {"kind", step_kind_name(st.kind)},
                       {"a_deg", st.a_deg}, {"machine_to_step", transform}, {"paths", paths},
                       {"unreached_area_mm2", st.unreached.area}, {"unreached_volume_mm3", st.unreached.volume},
                       {"unreached_max_mm", st.unreached.max_depth},
                       {"finisher_stick_out_needed_mm", st.unreached.stick_out_needed},
                       {"roughing_left_max_mm", st.roughing_left_max},
                       {"warnings", st.warnings}});
      left_area += st.unreached.area;
      left_volume += st.unreached.volume;
      left_max = std::max(left_max, st.unreached.max_depth);
    }
    list.push_back({{"name", p.name}, {"files", files}, {"rotary", p.rotary},
                    {"work_offset_mm", {p.work_offset.x(), p.work_offset.y(), p.work_offset.z()}},
                    {"work_zero", p.work_zero}, {"safe_z_mm", p.safe_z}, {"tools", tools},
                    {"cut_length_mm", cut}, {"rapid_length_mm", rapid}, {"estimated_s", program_seconds(p, m)},
                    {"unreached_area_mm2", left_area}, {"unreached_volume_mm3", left_volume},
                    {"unreached_max_mm", left_max}, {"steps", steps}});
  }
  doc["programs"] = list;
  return doc;
}

std::string programs_sheet(const std::vector<SetupProgram>& programs, const PlanOptions& options) {
  std::ostringstream s;
  s << "\n## Programs\n\nTools (" << options.tools.material << "):\n\n";
  for (const ToolAssembly* t : {&options.tools.roughing, &options.tools.finishing})
    s << "- " << describe(*t) << "; stick-out " << fixed(t->stick_out, 1) << " mm from the holder's face; "
      << fixed(t->cutting.spindle_rpm, 0) << " rpm, feed " << fixed(t->cutting.feed, 0) << " mm/min\n";
  s << "\n";
  for (const SetupProgram& p : programs) {
    s << "### " << p.file_stem << " (" << p.name << ")\n\n";
    s << "- files:";
    for (const Dialect d : options.posts) s << " `" << program_file(p, d) << "`";
    s << "\n- work zero: " << p.work_zero << "\n";
    s << "- safe height: Z" << fixed(p.safe_z + p.work_offset.z(), 2) << " (program coordinates); every A move happens there\n";
    s << "- estimated run time: " << fixed(program_seconds(p, options.machine) / 60.0, 1) << " min\n";
    for (const StepToolpaths& st : p.steps) {
      s << "- " << st.name << ":";
      for (const Toolpath& t : st.paths)
        s << " " << t.operation << " T" << t.tool << " " << fixed(t.cut_length / 1000.0, 2) << " m;";
      if (st.unreached.area > 0.0)
        s << " leaves " << fixed(st.unreached.area, 1) << " mm2 the assembly cannot reach (" << fixed(st.unreached.volume, 1)
          << " mm3, up to " << fixed(st.unreached.max_depth, 2) << " mm)";
      else
        s << " reaches all of its surface";
      s << "\n";
    }
    s << "\n";
  }
  return s.str();
}

}  // namespace rotomill::pipeline_internal
