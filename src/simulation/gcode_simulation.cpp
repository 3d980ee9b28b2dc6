// SPDX-License-Identifier: GPL-3.0-or-later
// The programs themselves, simulated: every linear move of every program sweeps the whole tool
// assembly through a height map of the material as it stands (in the frame the A angle or the
// set-up gives), the flutes lower it, any other contact is a collision; after each frame the
// voxels above the flutes' swept surface are removed.
#include "envelope_detail.h"
#include "material_map.h"
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/post.h"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <limits>

namespace rotomill {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

long GcodeVerifySummary::collisions() const {
  long n = 0;
  for (const ProgramReport& p : programs) n += p.collisions;
  return n;
}

long GcodeVerifySummary::zone_entries() const {
  long n = 0;
  for (const ProgramReport& p : programs) n += p.zone_entries;
  return n;
}

namespace {

using simulation_detail::kNoMaterial;
using simulation_detail::material_map;
using simulation_detail::MaterialMap;

struct ProgramInPlan {
  std::string name, file;
  bool rotary = false;
  Vec3 work_offset = Vec3::Zero();
  Mat4 setup_to_step = Mat4::Identity();  // machine -> step frame of a non-rotary set-up
};

struct PlanPrograms {
  SimulationStock stock;
  Mat4 transform = Mat4::Identity();
  fs::path input_path;
  Machine machine;
  std::vector<ToolAssembly> tools;
  std::vector<ProgramInPlan> programs;
};

ToolAssembly tool_from_json(const json& t) {
  ToolAssembly a;
  a.number = t.at("number").get<int>();
  a.name = t.value("name", std::string());
  a.kind = t.at("kind").get<std::string>() == "ball" ? CutterKind::ball : CutterKind::flat;
  a.diameter = t.at("diameter_mm").get<double>();
  a.flutes = t.value("flutes", 2);
  a.flute_length = t.at("flute_length_mm").get<double>();
  a.neck_diameter = t.at("neck_diameter_mm").get<double>();
  a.neck_length = t.at("neck_length_mm").get<double>();
  a.taper_length = t.at("taper_length_mm").get<double>();
  a.shank_diameter = t.at("shank_diameter_mm").get<double>();
  a.stick_out = t.at("stick_out_mm").get<double>();
  a.holder_diameter = t.at("holder_diameter_mm").get<double>();
  a.holder_length = t.at("holder_length_mm").get<double>();
  return a;
}

Mat4 matrix_from_json(const json& rows) {
  Mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = rows.at(r).at(c).get<double>();
  return m;
}

PlanPrograms read_plan_programs(const fs::path& dir) {
  const fs::path file = dir / "plan.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the plan (run `rotomill plan MESH -o " + dir.string() + "` first)");
  PlanPrograms plan;
  try {
    const json j = json::parse(in);
    plan.transform = matrix_from_json(j.at("transform"));
    plan.stock.diameter = j.at("stock").at("diameter").get<double>();
    plan.stock.length = j.at("stock").at("length").get<double>();
    plan.stock.margin = j.at("stock").value("margin", 0.0);
    plan.input_path = j.at("input").at("path").get<std::string>();
    if (!j.contains("programs") || j["programs"].empty())
      throw std::runtime_error("no \"programs\" (plan written with --no-gcode or by an older rotomill?)");
    const json& m = j.at("machine");
    plan.machine.rotary_letter = m.at("rotary_letter").get<std::string>().at(0);
    plan.machine.rotary_direction = m.at("rotary_direction").get<int>();
    plan.tools = {tool_from_json(j.at("tools").at("roughing")), tool_from_json(j.at("tools").at("finishing"))};
    for (const json& p : j["programs"]) {
      ProgramInPlan program;
      program.name = p.at("name").get<std::string>();
      if (program.name == "mold") continue;  // milled from its own block, not from the part
      if (!p.at("files").contains("linuxcnc")) throw std::runtime_error("program " + program.name + ": no LinuxCNC file (plan with --post linuxcnc)");
      program.file = p.at("files").at("linuxcnc").get<std::string>();
      program.rotary = p.at("rotary").get<bool>();
      const json& w = p.at("work_offset_mm");
      program.work_offset = Vec3(w.at(0).get<double>(), w.at(1).get<double>(), w.at(2).get<double>());
      program.setup_to_step = matrix_from_json(p.at("steps").at(0).at("machine_to_step"));
      plan.programs.push_back(program);
    }
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": missing or malformed field (" + e.what() + ")");
  } catch (const std::exception& e) {
    throw InputError(file.string() + ": " + e.what());
  }
  std::error_code ec;
  if (plan.input_path.is_relative() && !fs::exists(plan.input_path, ec) && fs::exists(dir / plan.input_path, ec))
    plan.input_path = dir / plan.input_path;
  return plan;
}

struct Section {
  double z0, z1, r;
  bool cutting;
  std::string part;
};

// Runs the moves [first, last) of one program in one frame.
void run_moves(const GcodeProgramRead& read, std::size_t first, std::size_t last, const ProgramInPlan& program,
               const std::vector<ToolAssembly>& tools, const std::vector<HeldZone>& zones, MaterialMap& map,
               double tolerance, ProgramReport& report) {
  const double step = map.top.spacing;
  std::vector<std::vector<Section>> sections(tools.size());
  for (std::size_t t = 0; t < tools.size(); ++t)
    for (const ProfileSection& s : tool_profile(tools[t])) {
      // A taper as a stack of half-millimetre cylinders at their larger radius: finer than the
      // bands the tool paths plan with, so the check is never looser than the plan.
      const int bands = std::abs(s.r1 - s.r0) > 1e-12 ? std::max(1, static_cast<int>(std::ceil((s.z1 - s.z0) / 0.5))) : 1;
      for (int b = 0; b < bands; ++b) {
        const double lo = s.z0 + (s.z1 - s.z0) * b / bands, hi = s.z0 + (s.z1 - s.z0) * (b + 1) / bands;
        const double r = std::max(s.r0 + (s.r1 - s.r0) * (lo - s.z0) / (s.z1 - s.z0), s.r0 + (s.r1 - s.r0) * (hi - s.z0) / (s.z1 - s.z0));
        sections[t].push_back({lo, hi, r, s.cutting, s.part});
      }
    }
  const auto tool_index = [&](int number) -> int {
    for (std::size_t t = 0; t < tools.size(); ++t)
      if (tools[t].number == number) return static_cast<int>(t);
    return -1;
  };
  for (std::size_t m = first; m < last; ++m) {
    const GcodeMove& move = read.moves[m];
    const int t = tool_index(move.tool);
    if (t < 0) continue;  // no tool loaded yet: only retracts happen before the first change
    const Vec3 from = move.from - program.work_offset, to = move.to - program.work_offset;
    const double length = (to - from).norm();
    const bool level_flat = !move.rapid && tools[t].kind == CutterKind::flat && std::abs(to.z() - from.z()) < 1e-9;
    // The checks every two nodes (every node where the flutes cut point by point).
    const double spacing = level_flat ? 2.0 * step : step;
    const int samples = std::max(1, static_cast<int>(std::ceil(length / spacing)));
    // The whole move at once first: the material only falls during it (the flutes cut), so
    // where nothing stands within a section's radius of the move above the section's lowest
    // bottom along it, no position of the move can meet it. Else position by position.
    bool move_clear = true;
    for (const Section& s : sections[t]) {
      if (s.cutting && !move.rapid) continue;
      // (the flutes on a rapid: their lowest point is the tip)
      const double lowest = std::min(from.z(), to.z()) + s.z0 + tolerance;
      move_clear = map.clear_along(from.x(), from.y(), to.x(), to.y(), s.r, lowest);
      if (!move_clear) break;
    }
    // A held zone can only be entered by a move that reaches its stretch of the axis.
    bool near_zone = false;
    if (program.rotary)
      for (const HeldZone& zone : zones)
        for (const Section& s : sections[t])
          near_zone = near_zone || (std::max(from.x(), to.x()) + s.r > zone.x_min + tolerance &&
                                    std::min(from.x(), to.x()) - s.r < zone.x_max - tolerance);
    const int first_sample = m == first ? 0 : 1;
    const bool flat_feed = !move.rapid && tools[t].kind == CutterKind::flat;
    if (move_clear && !near_zone && (move.rapid || flat_feed)) {
      // nothing to check position by position, and a flat end's cut is exact for the whole move
      report.positions += samples + 1 - first_sample;
      if (level_flat)
        map.cut_level(from.x(), from.y(), to.x(), to.y(), from.z(), tools[t].radius());
      else if (flat_feed)
        map.cut_flat_move(from, to, tools[t].radius());
      continue;
    }
    for (int k = first_sample; k <= samples; ++k) {
      const Vec3 p = from + (to - from) * (static_cast<double>(k) / samples);
      ++report.positions;
      for (const Section& s : sections[t]) {
        if (move_clear) break;
        if (s.cutting && !move.rapid) continue;
        const double bottom = p.z() + s.z0;
        // The flutes on a rapid meet material when it rises above their own profile (a ball
        // beside a wall only touches it); the other sections are cylinders.
        const double high = s.cutting ? bottom + map.above_cutter(p.x(), p.y(), p.z(), tools[t])
                                      : map.highest(p.x(), p.y(), s.r, bottom + tolerance);
        if (high > bottom + tolerance) {
          ++report.collisions;
          if (!report.first_collision_line) report.first_collision_line = move.line;
          if (high - bottom > report.collision_max_depth_mm) {
            report.collision_max_depth_mm = high - bottom;
            report.collision_part = move.rapid ? "rapid " + s.part : s.part;
          }
          break;
        }
      }
      if (near_zone)
        for (const HeldZone& zone : zones)
          for (const Section& s : sections[t]) {
            if (p.x() + s.r <= zone.x_min + tolerance || p.x() - s.r >= zone.x_max - tolerance) continue;
            const double dy = std::max(0.0, std::abs(p.y()) - s.r);
            if (dy >= zone.radius) continue;
            if (p.z() + s.z0 + tolerance < std::sqrt(zone.radius * zone.radius - dy * dy)) {
              ++report.zone_entries;
              break;
            }
          }
      if (!move.rapid && !level_flat) map.cut(p.x(), p.y(), p.z(), tools[t]);
    }
    if (level_flat) map.cut_level(from.x(), from.y(), to.x(), to.y(), from.z(), tools[t].radius());
  }
}

// The programs' deviation against the mesh-based verification's, where that ran on this plan.
MeshAgreement compare_with_mesh_verify(const fs::path& dir, const DeviationReport& programs, double error_bound) {
  MeshAgreement agreement;
  const fs::path report = dir / "verify.json", field = dir / "verify_deviation.ply";
  std::error_code ec;
  if (!fs::exists(report, ec) || !fs::exists(field, ec)) return agreement;
  // a verification of an earlier plan in the same directory says nothing of this one
  const auto plan_time = fs::last_write_time(dir / "plan.json", ec);
  if (ec || fs::last_write_time(field, ec) < plan_time || ec) return agreement;
  double mesh_bound = 0.0;
  try {
    std::ifstream in(report, std::ios::binary);
    mesh_bound = 0.5 * std::sqrt(3.0) * json::parse(in).at("resolution_mm").get<double>();
  } catch (const std::exception& e) {
    throw InputError(report.string() + ": missing or malformed field (" + e.what() + ")");
  }
  const std::vector<double> mesh = read_ply_vertex_property(field, "deviation");
  if (mesh.size() != programs.vertex_deviation.size())
    throw InputError(field.string() + ": " + std::to_string(mesh.size()) + " vertices, the model has " +
                     std::to_string(programs.vertex_deviation.size()) + " (a deviation of another model)");
  for (const double d : mesh)
    if (!std::isfinite(d)) throw InputError(field.string() + ": a vertex has no finite deviation");
  agreement.compared = true;
  agreement.bound_mm = error_bound + mesh_bound;
  double area = 0.0, agree = 0.0;
  for (std::size_t v = 0; v < mesh.size(); ++v) {
    const double a = programs.vertex_area[v], delta = programs.vertex_deviation[v] - mesh[v];
    area += a;
    if (std::abs(delta) <= agreement.bound_mm) {
      agree += a;
    } else if (delta > 0.0) {
      agreement.programs_leave_more_mm2 += a;
      agreement.max_more_left_mm = std::max(agreement.max_more_left_mm, delta - agreement.bound_mm);
    } else {
      agreement.programs_gouge_more_mm2 += a;
      agreement.max_more_gouge_mm = std::max(agreement.max_more_gouge_mm, -delta - agreement.bound_mm);
    }
  }
  agreement.agree_fraction = area > 0.0 ? agree / area : 1.0;
  return agreement;
}

}  // namespace

GcodeVerifySummary verify_gcode(const fs::path& dir, const GcodeVerifyOptions& options, Progress& progress) {
  progress.stage("read plan and programs");
  const PlanPrograms plan = read_plan_programs(dir);
  if (!(options.simulation.resolution > 0.0)) throw UsageError("--resolution must be positive");
  const double res = options.simulation.resolution;
  const double tolerance = options.simulation.collision_tolerance < 0.0 ? res : options.simulation.collision_tolerance;
  std::vector<GcodeProgramRead> reads;
  for (const ProgramInPlan& p : plan.programs) reads.push_back(read_gcode(dir / p.file, plan.machine.rotary_letter));
  Mesh model = transformed(read_mesh(plan.input_path), plan.transform);
  if (plan.transform.topLeftCorner<3, 3>().determinant() < 0.0)
    for (Face& f : model.faces) std::swap(f[1], f[2]);
  progress.finish_stage();

  GcodeVerifySummary summary;
  summary.simulation.part = stock_voxels(plan.stock, res);
  summary.simulation.stock_mm3 = summary.simulation.part.volume();
  const std::vector<HeldZone> zones = held_zones(plan.machine, plan.stock.length, plan.stock.diameter, plan.stock.margin);
  const double radius = 0.5 * plan.stock.diameter, half = 0.5 * plan.stock.length;
  const double voxel = res * res * res;
  progress.stage("simulate " + std::to_string(plan.programs.size()) + " programs");
  long total_moves = 0;
  for (const GcodeProgramRead& r : reads) total_moves += static_cast<long>(r.moves.size());
  progress.start_bar(total_moves);
  for (std::size_t p = 0; p < plan.programs.size(); ++p) {
    const auto start = std::chrono::steady_clock::now();
    const ProgramInPlan& program = plan.programs[p];
    const GcodeProgramRead& read = reads[p];
    ProgramReport report;
    report.name = program.name;
    report.file = program.file;
    report.moves = static_cast<long>(read.moves.size());
    // Frames: one per A angle in a rotary program, the set-up's for the others.
    std::size_t first = 0;
    while (first < read.moves.size()) {
      std::size_t last = first + 1;
      while (last < read.moves.size() && read.moves[last].a == read.moves[first].a) ++last;
      Mat4 frame = program.setup_to_step;
      if (program.rotary) {
        const double theta = read.moves[first].a * plan.machine.rotary_direction * M_PI / 180.0;
        frame = Mat4::Identity();
        frame.block<3, 3>(0, 0) << 1, 0, 0, 0, std::cos(theta), -std::sin(theta), 0, std::sin(theta), std::cos(theta);
      }
      MaterialMap map = material_map(summary.simulation.part, frame, radius, half);
      run_moves(read, first, last, program, plan.tools, zones, map, tolerance, report);
      long held = 0;
      report.removed_mm3 += static_cast<double>(remove_above(summary.simulation.part, frame, map.swept, half - plan.stock.margin, &held)) * voxel;
      if (program.rotary) report.zone_removed_mm3 += static_cast<double>(held) * voxel;
      progress.advance(static_cast<long>(last - first));
      first = last;
    }
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary.programs.push_back(report);
  }
  progress.finish_stage();

  progress.stage("deviation");
  summary.deviation = measure_deviation(summary.simulation, model, plan.stock, options.deviation);
  summary.mesh_agreement = compare_with_mesh_verify(dir, summary.deviation, 0.5 * std::sqrt(3.0) * res);
  const Mesh surface = extract_surface(summary.simulation.part);
  progress.finish_stage();

  for (const ProgramReport& r : summary.programs) {
    char line[320];
    if (r.collisions) {
      std::snprintf(line, sizeof line, "%s: %ld tool positions meet material with a section that must not (deepest %.3f mm, %s; first at line %d)",
                    r.file.c_str(), r.collisions, r.collision_max_depth_mm, r.collision_part.c_str(), r.first_collision_line);
      summary.problems.emplace_back(line);
    }
    if (r.zone_entries || r.zone_removed_mm3 > 0.0) {
      std::snprintf(line, sizeof line, "%s: %ld tool positions inside a held zone, %.3g mm3 cut in the held stock", r.file.c_str(),
                    r.zone_entries, r.zone_removed_mm3);
      summary.problems.emplace_back(line);
    }
  }

  progress.stage("write");
  const DeviationReport& dev = summary.deviation;
  const double area = dev.area_mm2 > 0.0 ? dev.area_mm2 : 1.0;
  const auto stats = [&](const DeviationStats& s) {
    return ordered_json{{"mean_mm", s.mean_mm}, {"p95_mm", s.p95_mm}, {"max_mm", s.max_mm}, {"area_mm2", s.area_mm2}};
  };
  ordered_json j;
  j["format"] = "rotomill-verify-gcode";
  j["version"] = 1;
  j["units"] = "mm";
  j["resolution_mm"] = res;
  j["tolerance_mm"] = options.deviation.tolerance;
  j["collision_tolerance_mm"] = tolerance;
  j["error_bound_mm"] = 0.5 * std::sqrt(3.0) * res;
  j["deviation"] = {{"material_left", stats(dev.material_left)}, {"gouge", stats(dev.gouge)},
                    {"within_tolerance", {{"area_mm2", dev.within_tolerance_mm2}, {"area_fraction", dev.within_tolerance_mm2 / area}}},
                    {"unresolved_vertices", dev.unresolved_vertices}};
  if (const MeshAgreement& m = summary.mesh_agreement; m.compared)
    j["mesh_verify_agreement"] = {{"bound_mm", m.bound_mm},
                                  {"agree_area_fraction", m.agree_fraction},
                                  {"programs_leave_more_mm2", m.programs_leave_more_mm2},
                                  {"programs_gouge_more_mm2", m.programs_gouge_more_mm2},
                                  {"max_more_left_mm", m.max_more_left_mm},
                                  {"max_more_gouge_mm", m.max_more_gouge_mm}};
  j["volume"] = {{"stock_mm3", summary.simulation.stock_mm3}, {"model_mm3", dev.model_mm3},
                 {"simulated_mm3", summary.simulation.part.volume()}, {"left_beyond_model_mm3", dev.left_beyond_model_mm3},
                 {"gouged_mm3", dev.gouged_mm3}};
  ordered_json programs = ordered_json::array();
  for (const ProgramReport& r : summary.programs)
    programs.push_back({{"name", r.name}, {"file", r.file}, {"moves", r.moves}, {"positions", r.positions},
                        {"collisions", r.collisions}, {"collision_max_depth_mm", r.collision_max_depth_mm},
                        {"collision_part", r.collision_part}, {"first_collision_line", r.first_collision_line},
                        {"zone_entries", r.zone_entries}, {"zone_removed_mm3", r.zone_removed_mm3},
                        {"removed_mm3", r.removed_mm3}, {"seconds", r.seconds}});
  j["programs"] = programs;
  j["collisions"] = {{"positions", summary.collisions()}, {"zone_entries", summary.zone_entries()}};
  j["problems"] = summary.problems;
  const OutputBatch batch;  // an interrupt waits until every file is in place
  write_stl(dir / "simulated_gcode.stl", surface);
  write_deviation_ply(dir / "verify_gcode_deviation.ply", model, dev.vertex_deviation, options.deviation.tolerance);
  const std::string text = j.dump(2) + "\n";
  write_file_atomically(dir / "verify_gcode.json", [&](std::ostream& out) { out << text; });
  progress.finish_stage();
  return summary;
}

}  // namespace rotomill
