// SPDX-License-Identifier: GPL-3.0-or-later
// Simulation benchmark: mills each shared model out of the default stock (60 x 100 mm) and prints
// one parsable line per model and stage: "<model> <faces> sim:<stage> <median seconds>" (median of
// --runs runs, default 3), then "<model> <faces> sim:peak_rss_mib <MiB>" (process peak so far).
//
// Without a plan the steps are synthetic: the model is placed along its input X axis (fit to the
// stock), and milled from --sides side directions (default 8) and both ends; every side target is
// the model plus the held end zones, every end target the model. With --plan DIR it verifies that
// plan directory instead (as `rotomill verify`, without writing files).
//
// With --write-plan DIR it writes the first model's synthetic steps as a plan directory
// (plan.json with `steps`, target STLs) for trying `rotomill verify DIR`, and exits.
//
// Usage: rotomill_bench_simulation [--runs N] [--resolution MM] [--sides N] [--tool SPEC]
//                                  [--plan DIR] [--write-plan DIR] [model.obj ...]
//        (default model: ../shared/models/kitten.obj)
#include "bench_timing.h"
#include "rotomill/heap.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/placement.h"
#include "rotomill/simulation.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <numbers>
#include <string>
#include <vector>

namespace {

using namespace rotomill;

using bench::median;
using bench::seconds_of;

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// A closed disc of the stock's held end zone (circumscribed polygon), centred at x, along X.
Mesh end_zone(double x, double thickness, double radius) {
  const int n = 128;
  const double r = radius / std::cos(std::numbers::pi / n) + 1e-3;
  Mesh m;
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * std::numbers::pi * k / n;
      m.vertices.emplace_back(x + (s ? 0.5 : -0.5) * thickness, r * std::cos(a), r * std::sin(a));
    }
  for (int k = 0; k < n; ++k) {
    const int a = k, b = (k + 1) % n;
    m.faces.push_back({a, b, n + b});
    m.faces.push_back({a, n + b, n + a});
    if (k > 0 && k < n - 1) {
      m.faces.push_back({0, k + 1, k});
      m.faces.push_back({n, n + k, n + k + 1});
    }
  }
  return m;
}

struct Workload {
  SimulationStock stock;
  std::vector<SimulationStep> steps;
  Mesh model;  // machine frame
  std::filesystem::path input;
  Mat4 transform = Mat4::Identity();
};

void write_rows(std::FILE* f, const Mat4& m) {
  std::fprintf(f, "[");
  for (int r = 0; r < 4; ++r)
    std::fprintf(f, "%s[%.17g, %.17g, %.17g, %.17g]", r ? ", " : "", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
  std::fprintf(f, "]");
}

// The synthetic workload as a plan directory in the plan.json contract (only the fields verify reads).
void write_plan_dir(const Workload& w, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::FILE* f = std::fopen((dir / "plan.json").string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + (dir / "plan.json").string());
  std::fprintf(f, "{\"format\": \"rotomill-plan\", \"note\": \"synthetic steps from rotomill_bench_simulation\",\n");
  std::fprintf(f, " \"input\": {\"path\": \"%s\"},\n \"transform\": ", std::filesystem::absolute(w.input).string().c_str());
  write_rows(f, w.transform);
  std::fprintf(f, ",\n \"stock\": {\"shape\": \"cylinder\", \"axis\": \"X\", \"diameter\": %g, \"length\": %g, \"margin\": %g, "
               "\"center\": [0, 0, 0]},\n \"steps\": [\n", w.stock.diameter, w.stock.length, w.stock.margin);
  for (std::size_t k = 0; k < w.steps.size(); ++k) {
    const SimulationStep& s = w.steps[k];
    const std::string target = "step_" + std::to_string(s.index) + "_target.stl";
    write_stl(dir / target, s.target);
    std::fprintf(f, "  {\"index\": %d, \"kind\": \"%s\", \"label\": %d, \"transform\": ", s.index, s.kind.c_str(), s.label);
    write_rows(f, s.machine_to_step);
    std::fprintf(f, ", \"target\": \"%s\"}%s\n", target.c_str(), k + 1 < w.steps.size() ? "," : "");
  }
  std::fprintf(f, " ]\n}\n");
  std::fclose(f);
}

Workload synthetic(const std::filesystem::path& path, int sides) {
  Workload w;
  Mesh mesh = read_mesh(path);
  std::vector<std::string> warnings;
  validate_solid(mesh, path.string(), {}, warnings);
  const StockFitter fitter(mesh, {}, {});
  const Placement placement = fitter.place(Vec3::UnitX());
  w.model = transformed(mesh, placement.transform);
  w.input = path;
  w.transform = placement.transform;
  const double zone = 0.5 * w.stock.length - 0.5 * w.stock.margin;
  const Mesh side_target = concatenated(concatenated(w.model, end_zone(zone, w.stock.margin, 0.5 * w.stock.diameter)),
                                       end_zone(-zone, w.stock.margin, 0.5 * w.stock.diameter));
  for (int k = 0; k < sides; ++k) {
    const double a = 2.0 * std::numbers::pi * k / sides;
    Mat4 m = Mat4::Identity();
    m(1, 1) = std::cos(a);
    m(1, 2) = -std::sin(a);
    m(2, 1) = std::sin(a);
    m(2, 2) = std::cos(a);
    w.steps.push_back({k, "side", k, m, transformed(side_target, m)});
  }
  Mat4 top = Mat4::Zero(), bottom = Mat4::Zero();
  top(0, 1) = top(1, 2) = top(2, 0) = top(3, 3) = 1;
  bottom(0, 1) = bottom(3, 3) = 1;
  bottom(1, 2) = bottom(2, 0) = -1;
  w.steps.push_back({sides, "top", sides, top, transformed(w.model, top)});
  w.steps.push_back({sides + 1, "bottom", sides + 1, bottom, transformed(w.model, bottom)});
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  rotomill::configure_heap();
  int runs = 3, sides = 8;
  SimulationOptions options;
  Tool tool;
  std::filesystem::path plan_dir, write_dir;
  std::vector<std::filesystem::path> models;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--resolution") && i + 1 < argc) options.resolution = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--sides") && i + 1 < argc) sides = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--tool") && i + 1 < argc) tool = parse_tool(argv[++i], tool);
    else if (!std::strcmp(argv[i], "--plan") && i + 1 < argc) plan_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--write-plan") && i + 1 < argc) write_dir = argv[++i];
    else models.emplace_back(argv[i]);
  }
  if (models.empty() && plan_dir.empty()) {
    const std::filesystem::path kitten = std::filesystem::path(ROTOMILL_SHARED_MODELS_DIR) / "kitten.obj";
    if (std::filesystem::exists(kitten)) models.push_back(kitten);
  }
  std::printf("# model faces stage seconds (median of %d runs), resolution %g mm, tool %s\n", runs, options.resolution,
              describe(tool).c_str());
  std::vector<std::pair<std::string, Workload>> work;
  try {
    if (!plan_dir.empty()) {
      const PlanForVerify plan = read_plan_for_verify(plan_dir);
      Workload w;
      w.stock = plan.stock;
      w.steps = plan.steps;
      w.model = transformed(read_mesh(plan.input_path), plan.transform);
      work.emplace_back(plan_dir.filename().string(), std::move(w));
    }
    for (const auto& path : models) work.emplace_back(path.stem().string(), synthetic(path, sides));
    if (!write_dir.empty()) {
      if (models.empty()) throw std::runtime_error("--write-plan needs a model");
      write_plan_dir(work.back().second, write_dir);
      std::printf("wrote %s\n", (write_dir / "plan.json").string().c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::printf("setup error %s\n", e.what());
    return 1;
  }
  for (const auto& [name, w] : work) {
    std::vector<double> sim_s, dev_s, surf_s;
    std::vector<std::vector<double>> step_s(w.steps.size());
    double removed = 0.0, left = 0.0;
    long triangles = 0;
    for (int run = 0; run < runs; ++run) {
      SimulationResult sim;
      sim_s.push_back(seconds_of([&] { sim = simulate_plan(w.stock, w.steps, tool, options); }));
      DeviationReport dev;
      dev_s.push_back(seconds_of([&] { dev = measure_deviation(sim, w.model, w.stock, {}); }));
      Mesh surface;
      surf_s.push_back(seconds_of([&] { surface = extract_surface(sim.part); }));
      for (std::size_t k = 0; k < sim.steps.size(); ++k) step_s[k].push_back(sim.steps[k].seconds);
      removed = sim.stock_mm3 - sim.part.volume();
      left = dev.material_left.p95_mm;
      triangles = surface.num_faces();
    }
    const int faces = w.model.num_faces();
    std::printf("%s %d sim:simulate_%zu_steps %.4f\n", name.c_str(), faces, w.steps.size(), median(sim_s));
    for (std::size_t k = 0; k < w.steps.size(); ++k)
      std::printf("%s %d sim:step_%d_%s %.4f\n", name.c_str(), faces, w.steps[k].index, w.steps[k].kind.c_str(), median(step_s[k]));
    std::printf("%s %d sim:deviation %.4f\n", name.c_str(), faces, median(dev_s));
    std::printf("%s %d sim:surface %.4f\n", name.c_str(), faces, median(surf_s));
    std::printf("%s %d sim:total %.4f\n", name.c_str(), faces, median(sim_s) + median(dev_s) + median(surf_s));
    std::printf("%s %d sim:peak_rss_mib %.1f\n", name.c_str(), faces, peak_rss_mib());
    std::printf("%s %d sim:removed_mm3 %.1f\n", name.c_str(), faces, removed);
    std::printf("%s %d sim:material_left_p95_mm %.4f\n", name.c_str(), faces, left);
    std::printf("%s %d sim:surface_triangles %ld\n", name.c_str(), faces, triangles);
    std::fflush(stdout);
  }
  return 0;
}
