// SPDX-License-Identifier: GPL-3.0-or-later
// `rotomill verify`: reads a plan directory, simulates it and writes verify.json,
// verify_deviation.ply and simulated.stl.
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/simulation.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace rotomill {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

Mat4 read_matrix(const json& rows, const std::string& where) {
  if (!rows.is_array() || rows.size() != 4) throw std::runtime_error(where + " is not 4 rows");
  Mat4 m;
  for (int r = 0; r < 4; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 4) throw std::runtime_error(where + " row is not 4 numbers");
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  }
  if (!m.allFinite()) throw std::runtime_error(where + " is not finite");
  return m;
}

ordered_json stats_json(const DeviationStats& s, double diagonal) {
  const double d = diagonal > 0.0 ? diagonal : 1.0;
  return {{"mean_mm", s.mean_mm}, {"p95_mm", s.p95_mm}, {"max_mm", s.max_mm},
          {"mean_fraction", s.mean_mm / d}, {"p95_fraction", s.p95_mm / d}, {"max_fraction", s.max_mm / d},
          {"area_mm2", s.area_mm2}};
}

Rgb colour_of(double d, double tolerance) {
  if (std::abs(d) <= tolerance) return {60, 200, 60};
  const double t = std::min(1.0, (std::abs(d) - tolerance) / (9.0 * tolerance));
  const auto mix = [t](double a, double b) { return static_cast<std::uint8_t>(std::lround(a + t * (b - a))); };
  if (d > 0) return {mix(240, 200), mix(200, 0), mix(60, 0)};  // yellow-orange to red: material left
  return {mix(80, 0), mix(160, 0), mix(240, 160)};             // light to dark blue: gouge
}

}  // namespace

PlanForVerify read_plan_for_verify(const fs::path& dir) {
  PlanForVerify plan;
  plan.plan_file = dir / "plan.json";
  const std::string name = plan.plan_file.string();
  std::ifstream in(plan.plan_file, std::ios::binary);
  if (!in) throw InputError(name + ": cannot open the plan (run `rotomill plan MESH -o " + dir.string() + "` first)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(name + ": not valid JSON (" + e.what() + ")");
  }
  std::string input;
  try {
    plan.transform = read_matrix(j.at("transform"), "transform");
    const json& stock = j.at("stock");
    plan.stock.diameter = stock.at("diameter").get<double>();
    plan.stock.length = stock.at("length").get<double>();
    plan.stock.margin = stock.value("margin", 0.0);
    if (stock.contains("center")) {
      const Vec3 c(stock["center"][0].get<double>(), stock["center"][1].get<double>(), stock["center"][2].get<double>());
      if (c.norm() > 1e-9) throw std::runtime_error("stock.center must be [0,0,0]");
    }
    if (stock.value("axis", std::string("X")) != "X") throw std::runtime_error("stock.axis must be \"X\"");
    input = j.at("input").at("path").get<std::string>();
    if (!j.contains("steps") || !j["steps"].is_array() || j["steps"].empty())
      throw std::runtime_error("no \"steps\" (plan written with --segment-only or by an older rotomill?)");
  } catch (const json::exception& e) {
    throw InputError(name + ": missing or malformed field (" + e.what() + ")");
  } catch (const std::runtime_error& e) {
    throw InputError(name + ": " + e.what());
  }
  // The input path as written; relative paths are tried from here, then from the plan directory.
  plan.input_path = input;
  std::error_code ec;
  if (plan.input_path.is_relative() && !fs::exists(plan.input_path, ec) && fs::exists(dir / plan.input_path, ec))
    plan.input_path = dir / plan.input_path;
  for (const json& s : j["steps"]) {
    SimulationStep step;
    std::string target;
    try {
      step.index = s.at("index").get<int>();
      step.kind = s.at("kind").get<std::string>();
      if (step.kind == "mold") {
        ++plan.mold_steps;
        continue;
      }
      if (step.kind != "side" && step.kind != "top" && step.kind != "bottom")
        throw std::runtime_error("step " + std::to_string(step.index) + ": unknown kind \"" + step.kind + "\"");
      step.label = s.value("label", -1);
      step.machine_to_step = read_matrix(s.at("transform"), "step " + std::to_string(step.index) + " transform");
      target = s.at("target").get<std::string>();
    } catch (const json::exception& e) {
      throw InputError(name + ": malformed step (" + e.what() + ")");
    } catch (const std::runtime_error& e) {
      throw InputError(name + ": " + e.what());
    }
    const fs::path target_path = dir / target;
    if (!fs::exists(target_path, ec))
      throw InputError(target_path.string() + ": target mesh of step " + std::to_string(step.index) + " is missing");
    step.target = read_mesh(target_path);
    if (step.target.empty()) throw InputError(target_path.string() + ": target mesh has no faces");
    plan.steps.push_back(std::move(step));
  }
  return plan;
}

void write_deviation_ply(const fs::path& path, const Mesh& mesh, const std::vector<double>& deviation, double tolerance) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment RotoMill verify: deviation in mm, + material left, - gouge\n"
        << "element vertex " << mesh.num_vertices() << "\nproperty double x\nproperty double y\nproperty double z\n"
        << "property float deviation\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        << "element face " << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
    std::vector<char> buffer;
    buffer.reserve(static_cast<std::size_t>(mesh.num_vertices()) * 31 + static_cast<std::size_t>(mesh.num_faces()) * 13);
    const auto put = [&buffer](const void* data, std::size_t n) {
      const char* p = static_cast<const char*>(data);
      buffer.insert(buffer.end(), p, p + n);
    };
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      const double xyz[3] = {mesh.vertices[v].x(), mesh.vertices[v].y(), mesh.vertices[v].z()};
      put(xyz, sizeof xyz);
      const double d = v < static_cast<int>(deviation.size()) ? deviation[v] : 0.0;
      const float f = static_cast<float>(d);
      put(&f, sizeof f);
      const Rgb c = colour_of(d, tolerance);
      put(c.data(), 3);
    }
    for (const Face& face : mesh.faces) {
      const std::uint8_t n = 3;
      put(&n, 1);
      put(face.data(), sizeof(int) * 3);
    }
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  });
}

VerifySummary verify_plan(const fs::path& dir, const VerifyOptions& options, Progress& progress) {
  std::vector<std::pair<std::string, double>> timings;
  progress.stage("read plan");
  const PlanForVerify plan = read_plan_for_verify(dir);
  Mesh model = transformed(read_mesh(plan.input_path), plan.transform);
  if (plan.transform.topLeftCorner<3, 3>().determinant() < 0.0)
    for (Face& f : model.faces) std::swap(f[1], f[2]);
  if (model.empty()) throw InputError(plan.input_path.string() + ": the input mesh has no faces");
  timings.emplace_back("read", progress.finish_stage());

  progress.stage("simulate " + std::to_string(plan.steps.size()) + " steps");
  VerifySummary summary;
  summary.simulation = simulate_plan(plan.stock, plan.steps, options.tool, options.simulation, &progress);
  timings.emplace_back("simulate", progress.finish_stage());

  progress.stage("deviation");
  summary.deviation = measure_deviation(summary.simulation, model, plan.stock, options.deviation);
  timings.emplace_back("deviation", progress.finish_stage());

  progress.stage("surface");
  const Mesh surface = extract_surface(summary.simulation.part);
  timings.emplace_back("surface", progress.finish_stage());

  const double res = options.simulation.resolution;
  for (const StepReport& s : summary.simulation.steps) {
    char line[256];
    if (s.holder_collided()) {
      std::snprintf(line, sizeof line, "step %d (%s): holder would cut the target at %ld positions (%.3g mm2), up to %.3f mm deep",
                    s.index, s.kind.c_str(), s.holder_collisions, s.holder_collision_area_mm2, s.holder_max_depth_mm);
      summary.problems.emplace_back(line);
    }
    if (s.end_zone_collided()) {
      std::snprintf(line, sizeof line, "step %d (%s): tool cut %.3g mm3 inside the held end zones, up to %.3f mm deep",
                    s.index, s.kind.c_str(), s.end_zone_removed_mm3, s.end_zone_max_depth_mm);
      summary.problems.emplace_back(line);
    }
    if (s.target_outside_stock_mm > res) {
      std::snprintf(line, sizeof line, "step %d (%s): target lies up to %.3f mm outside the stock", s.index, s.kind.c_str(),
                    s.target_outside_stock_mm);
      summary.problems.emplace_back(line);
    }
  }

  progress.stage("write");
  const DeviationReport& dev = summary.deviation;
  const SimulationResult& sim = summary.simulation;
  ordered_json j;
  j["format"] = "rotomill-verify";
  j["version"] = 1;
  j["units"] = "mm";
  j["plan"] = plan.plan_file.string();
  j["input"] = plan.input_path.string();
  const Tool& tool = options.tool;
  j["tool"] = {{"shape", tool.shape == CutterShape::ball ? "ball" : "flat"}, {"diameter_mm", tool.diameter},
               {"flute_length_mm", tool.flute_length}, {"holder_diameter_mm", tool.holder_diameter},
               {"holder_length_mm", tool.holder_length}};
  j["resolution_mm"] = res;
  j["tolerance_mm"] = options.deviation.tolerance;
  j["error_bound_mm"] = {{"voxel_surface", 0.5 * std::sqrt(3.0) * res},
                         {"note", "see docs/simulation.md: the simulated surface is within about half a voxel diagonal "
                                  "of the exact swept surface on the grid, which is itself exact at the grid nodes"}};
  j["stock"] = {{"diameter", plan.stock.diameter}, {"length", plan.stock.length}, {"margin", plan.stock.margin},
                {"volume_mm3", sim.stock_mm3}};
  j["model"] = {{"vertices", model.num_vertices()}, {"faces", model.num_faces()}, {"area_mm2", dev.area_mm2},
                {"bounding_box_diagonal_mm", dev.diagonal_mm}};
  const double area = dev.area_mm2 > 0.0 ? dev.area_mm2 : 1.0;
  j["deviation"] = {{"material_left", stats_json(dev.material_left, dev.diagonal_mm)},
                    {"gouge", stats_json(dev.gouge, dev.diagonal_mm)},
                    {"within_tolerance", {{"area_mm2", dev.within_tolerance_mm2}, {"area_fraction", dev.within_tolerance_mm2 / area}}},
                    {"unresolved_vertices", dev.unresolved_vertices}};
  j["volume"] = {{"model_mm3", dev.model_mm3},
                 {"simulated_mm3", sim.part.volume()},
                 {"left_beyond_model_mm3", dev.left_beyond_model_mm3},
                 {"left_beyond_model_outside_end_zones_mm3", dev.left_beyond_model_inner_mm3},
                 {"gouged_mm3", dev.gouged_mm3}};
  ordered_json steps = ordered_json::array();
  long holder_events = 0, zone_events = 0;
  for (const StepReport& s : sim.steps) {
    holder_events += s.holder_collided();
    zone_events += s.end_zone_collided();
    ordered_json points = ordered_json::array();
    for (const Vec3& p : s.holder_collision_points)
      points.push_back({std::round(p.x() * 100.0) / 100.0, std::round(p.y() * 100.0) / 100.0, std::round(p.z() * 100.0) / 100.0});
    steps.push_back({{"index", s.index}, {"kind", s.kind}, {"label", s.label}, {"removed_mm3", s.removed_mm3},
                     {"holder_collision_positions", s.holder_collisions},
                     {"holder_collision_area_mm2", s.holder_collision_area_mm2},
                     {"holder_max_depth_mm", s.holder_max_depth_mm},
                     {"holder_collision_points_mm", std::move(points)},
                     {"end_zone_removed_mm3", s.end_zone_removed_mm3},
                     {"end_zone_max_depth_mm", s.end_zone_max_depth_mm},
                     {"target_outside_stock_mm", s.target_outside_stock_mm},
                     {"target_faces", s.target_faces}, {"seconds", s.seconds}});
  }
  j["collisions"] = {{"count", sim.collision_count()}, {"holder_steps", holder_events}, {"end_zone_steps", zone_events}};
  j["steps"] = steps;
  j["skipped_mold_steps"] = plan.mold_steps;
  j["problems"] = summary.problems;
  j["simulated_mesh"] = {{"file", "simulated.stl"}, {"vertices", surface.num_vertices()}, {"faces", surface.num_faces()}};
  ordered_json times;
  double total = 0.0;
  for (const auto& [stage, seconds] : timings) {
    times[stage] = seconds;
    total += seconds;
  }
  times["total"] = total;
  j["timings_s"] = times;
  const OutputBatch batch;  // an interrupt waits until every file is in place
  write_stl(dir / "simulated.stl", surface);
  write_deviation_ply(dir / "verify_deviation.ply", model, dev.vertex_deviation, options.deviation.tolerance);
  const std::string text = j.dump(2) + "\n";
  write_file_atomically(dir / "verify.json", [&](std::ostream& out) { out << text; });
  progress.finish_stage();
  return summary;
}

}  // namespace rotomill
