// SPDX-License-Identifier: GPL-3.0-or-later
// Stage benchmark: runs each stage on the shared models and prints one parsable line per model
// and stage: "<model> <faces> <stage> <median seconds>" (median of --runs runs, default 3).
// With --brute-force it also times the exhaustive axis search and prints the angle between the
// two best axes ("<model> <faces> axis_agreement_deg <angle>") and the speed ratio.
//
// With --pipeline it also runs the whole plan (rotomill plan with default options) and prints the
// median of every pipeline stage's time as "<model> <faces> plan:<stage> <seconds>", then the
// fabrication stage's median with --exact-booleans (plans interleaved with the default ones) and
// the ratio of the two ("plan:fabrication_exact_booleans", "plan:fabrication_vs_exact_booleans"),
// and the time to write the plan's programs' text with every post it asks for ("plan:gcode",
// without the disk) and its sum with the toolpaths stage ("plan:toolpaths_and_gcode", the median
// of the runs' sums). "plan:through_fabrication" is the median of the runs' sums of the stages
// from read to fabrication (what `rotomill plan --no-gcode` computes), also as a ratio to
// visibility_120 measured in the same run. Each run also segments the plan's working mesh again
// with paired and with one-at-a-time expansion moves ("plan:segment_paired",
// "plan:segment_one_move_at_a_time", interleaved, and "plan:segment_paired_vs_one_move_at_a_time").
//
// With --fabrication it plans each model once up to the charts (--segment-only), then times the
// fabrication stage alone --runs times on those charts, each run next to the visibility_120
// baseline: "<model> <faces> fabrication_only <median>", "fabrication_only_runs <all, sorted>",
// "fabrication_only_cpu <median CPU seconds of the process, all threads>" and
// "fabrication_only_vs_visibility_120 <ratio of the medians>", and the same fabrication with the
// whole-operand Booleans (--whole-booleans), interleaved: "fabrication_only_whole_booleans" and
// "fabrication_only_vs_whole_booleans". Faster to repeat than --pipeline.
//
// --paper-sizes plans the paper's models at the paper's parameters (kitten 70/72/88, david 54/62/86,
// 3holes 80 unfiltered), and prints "plan:toolpaths_vs_fabrication <ratio of the medians>".
// --scaling plans each model (default: kitten) again at 25K, 50K, 100K and 200K faces (the same
// surface: midpoint subdivision, then the planning's own simplification down to the count), once
// on the whole mesh (--max-working-faces 0) and once with the default working budget, and with
// smaller charts, less smoothing and a lower compactness, which give kitten 10, 11 and 15 steps
// against 7 at the paper's sizes; without
// programs (their cost follows the stock, not the faces). One line per plan and stage, "scaling
// <model> <faces> <working faces> <steps> <budget> <stage> <median seconds>", then the same as a
// table (docs/scaling.md keeps one).
// Usage: rotomill_bench [--runs N] [--brute-force] [--pipeline] [--paper-sizes] [--fabrication] [--scaling] [model.obj ...]   (default: ../shared/models)
#include "bench_timing.h"
#include "rotomill/axis.h"
#include "rotomill/fabrication.h"
#include "rotomill/heap.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "rotomill/placement.h"
#include "rotomill/post.h"
#include "rotomill/prefilter.h"
#include "rotomill/segmentation.h"
#include "rotomill/visibility.h"

#include <map>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace {

using namespace rotomill;

using bench::median;
using bench::seconds_of;

struct Row {
  std::string stage;
  std::vector<double> seconds;
};

// 120 directions orthogonal to the X axis, as the segmentation will query them.
std::vector<Vec3> baseline_directions() {
  std::vector<Vec3> directions;
  for (int k = 0; k < 120; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 120;
    directions.emplace_back(0.0, -std::sin(a), std::cos(a));
  }
  return directions;
}

void time_fabrication(const std::filesystem::path& path, int runs, const std::vector<Vec3>& directions) {
  const std::string name = path.stem().string();
  PlanOptions options;
  options.segment_only = true;
  Progress quiet(true);
  const PlanResult charts = run_plan(path, options, quiet);
  const PlanOptions defaults;
  StockOptions stock = defaults.stock;  // as the pipeline does: the restored part may stray by its distance
  stock.margin = std::max(0.0, stock.margin - charts.restored_distance.hausdorff);
  const VisibilityScene scene(charts.working);
  std::vector<double> fabrication, cpu, baseline, whole;
  FabricationOptions whole_booleans = defaults.fabrication;
  whole_booleans.local_booleans = false;
  for (int run = 0; run < runs; ++run) {
    baseline.push_back(seconds_of([&] { (void)scene.visible_faces(directions); }));
    cpu.push_back(bench::cpu_seconds_of([&] {
      fabrication.push_back(seconds_of([&] {
        (void)plan_fabrication(charts.restored, charts.face_label, charts.charts, defaults.segmentation.side_directions,
                               stock, defaults.fabrication, nullptr, nullptr);
      }));
    }));
    whole.push_back(seconds_of([&] {
      (void)plan_fabrication(charts.restored, charts.face_label, charts.charts, defaults.segmentation.side_directions, stock,
                             whole_booleans, nullptr, nullptr);
    }));
  }
  const int faces = charts.model.num_faces();
  std::printf("%s %d fabrication_only %.4f\n", name.c_str(), faces, median(fabrication));
  std::sort(fabrication.begin(), fabrication.end());
  std::printf("%s %d fabrication_only_runs", name.c_str(), faces);
  for (double t : fabrication) std::printf(" %.3f", t);
  std::printf("\n%s %d fabrication_only_cpu %.4f\n", name.c_str(), faces, median(cpu));
  std::printf("%s %d fabrication_only_vs_visibility_120 %.2f\n", name.c_str(), faces, median(fabrication) / median(baseline));
  std::printf("%s %d fabrication_only_whole_booleans %.4f\n", name.c_str(), faces, median(whole));
  std::printf("%s %d fabrication_only_vs_whole_booleans %.3f\n", name.c_str(), faces, median(fabrication) / median(whole));
}

// The paper's parameters for its models (../shared/models/README.md), defaults for the others.
PlanOptions paper_options(const std::string& name) {
  PlanOptions o;
  const auto sizes = [&](double model_length, double diameter, double length) {
    o.scale.mode = ScaleMode::model_length;
    o.scale.model_length = model_length;
    if (diameter > 0.0) o.stock.diameter = diameter;
    if (length > 0.0) o.stock.length = length;
  };
  if (name == "kitten") sizes(70.0, 72.0, 88.0);
  if (name == "david") sizes(54.0, 62.0, 86.0);
  if (name == "3holes") {
    sizes(80.0, 0.0, 0.0);
    o.prefilter.smooth_iterations = 0;
  }
  return o;
}


// Each face split in four at its edges' midpoints: the same surface, four times the faces.
Mesh midpoint_subdivided(const Mesh& mesh) {
  Mesh out;
  out.vertices = mesh.vertices;
  std::map<std::pair<int, int>, int> middle;
  const auto mid = [&](int a, int b) {
    const std::pair<int, int> key(std::min(a, b), std::max(a, b));
    const auto [it, fresh] = middle.emplace(key, static_cast<int>(out.vertices.size()));
    if (fresh) out.vertices.push_back(0.5 * (mesh.vertices[a] + mesh.vertices[b]));
    return it->second;
  };
  for (const Face& f : mesh.faces) {
    const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
    out.faces.push_back({f[0], ab, ca});
    out.faces.push_back({ab, f[1], bc});
    out.faces.push_back({ca, bc, f[2]});
    out.faces.push_back({ab, bc, ca});
  }
  return out;
}

// The model with about `faces` faces and the same surface.
Mesh at_faces(const Mesh& model, int faces) {
  Mesh fine = model;
  while (fine.num_faces() < faces) fine = midpoint_subdivided(fine);
  if (fine.num_faces() == faces) return fine;
  const SimplifiedMesh copy = simplify_for_planning(fine, faces, 0.01);
  return copy.simplified ? copy.mesh : fine;
}

void scaling_table(const std::filesystem::path& path, int runs, bool paper_sizes) {
  const std::string name = path.stem().string();
  Mesh model = read_mesh(path);
  std::vector<std::string> warnings;
  validate_solid(model, path.string(), {}, warnings);
  struct Case {
    int faces;
    int budget;  // --max-working-faces
    double min_chart_area;
    int smooth_iterations;
    double compactness;  // graph-cut boundary cost (--compactness)
  };
  const PlanOptions defaults = paper_sizes ? paper_options(name) : PlanOptions{};
  std::vector<Case> cases;
  for (const int budget : {0, defaults.prefilter.max_faces})
    for (const int faces : {25000, 50000, 100000, 200000})
      cases.push_back({faces, budget, defaults.charts.min_chart_area, defaults.prefilter.smooth_iterations, defaults.segmentation.compactness});
  // more steps: smaller charts kept, less smoothing, shorter boundaries worth less (kitten at the
  // paper's sizes: 10, 11 and 15 steps against the default's 7)
  struct MoreSteps {
    double area;
    int iterations;
    double compactness;
  };
  for (const MoreSteps& m : std::vector<MoreSteps>{{0.0002, defaults.prefilter.smooth_iterations, defaults.segmentation.compactness},
                                                    {0.0, 50, defaults.segmentation.compactness},
                                                    {0.0, 10, 1.0}})
    cases.push_back({model.num_faces(), defaults.prefilter.max_faces, m.area, m.iterations, m.compactness});
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rotomill-scaling-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  struct Result {
    Case c;
    int faces = 0, working = 0, steps = 0;
    std::vector<std::pair<std::string, double>> stages;  // medians
  };
  std::vector<Result> results;
  std::map<int, std::filesystem::path> files;
  for (const Case& c : cases) {
    if (!files.count(c.faces)) {
      const Mesh mesh = c.faces == model.num_faces() ? model : at_faces(model, c.faces);
      files[c.faces] = dir / (name + "_" + std::to_string(mesh.num_faces()) + ".obj");
      write_obj(files[c.faces], mesh);  // exact coordinates (a float PLY would weld the subdivision's close vertices)
    }
    PlanOptions options = defaults;
    options.programs = false;
    options.prefilter.max_faces = c.budget;
    options.charts.min_chart_area = c.min_chart_area;
    options.prefilter.smooth_iterations = c.smooth_iterations;
    options.segmentation.compactness = c.compactness;
    Result r;
    r.c = c;
    std::vector<std::pair<std::string, std::vector<double>>> stages;
    try {
      for (int run = 0; run < runs; ++run) {
        Progress quiet(true);
        const PlanResult plan = run_plan(files[c.faces], options, quiet);
        r.faces = plan.input_faces;
        r.working = plan.working.num_faces();
        r.steps = static_cast<int>(plan.fabrication.steps.size());
        for (std::size_t k = 0; k < plan.timings.size(); ++k) {
          if (stages.size() <= k) stages.push_back({plan.timings[k].first, {}});
          stages[k].second.push_back(plan.timings[k].second);
        }
      }
    } catch (const std::exception& e) {
      std::printf("scaling %s %d error %s\n", name.c_str(), c.faces, e.what());
      continue;
    }
    std::vector<double> totals(runs, 0.0);
    for (auto& [stage, seconds] : stages)
      for (std::size_t k = 0; k < seconds.size(); ++k) totals[k] += seconds[k];
    stages.push_back({"total", totals});
    for (auto& [stage, seconds] : stages) {
      std::string key = stage;
      std::replace(key.begin(), key.end(), ' ', '_');
      r.stages.emplace_back(key, median(seconds));
      std::printf("scaling %s %d %d %d %d %s %.4f\n", name.c_str(), r.faces, r.working, r.steps, c.budget, key.c_str(), median(seconds));
    }
    std::fflush(stdout);
    results.push_back(std::move(r));
  }
  std::filesystem::remove_all(dir);
  // The table: the stages that cost, one column each.
  const std::vector<std::string> columns{"validate", "simplify", "axis_search", "saliency", "segmentation",
                                         "detail_recovery", "distances", "fabrication", "total"};
  std::printf("\n| faces | working faces | budget | steps |");
  for (const std::string& c : columns) std::printf(" %s |", c.c_str());
  std::printf("\n|---|---|---|---|");
  for (std::size_t k = 0; k < columns.size(); ++k) std::printf("---|");
  std::printf("\n");
  for (const Result& r : results) {
    std::printf("| %d | %d | %s | %d |", r.faces, r.working, r.c.budget > 0 ? std::to_string(r.c.budget).c_str() : "none", r.steps);
    for (const std::string& c : columns) {
      double v = -1.0;
      for (const auto& [stage, seconds] : r.stages)
        if (stage == c) v = seconds;
      if (v < 0.0) std::printf(" - |");
      else std::printf(" %.2f |", v);
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  rotomill::configure_heap();
  int runs = 3;
  bool brute_force = false;
  bool pipeline = false;
  bool fabrication_only = false;
  bool paper_sizes = false;
  bool scaling = false;
  std::vector<std::filesystem::path> models;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--brute-force")) brute_force = true;
    else if (!std::strcmp(argv[i], "--pipeline")) pipeline = true;
    else if (!std::strcmp(argv[i], "--fabrication")) fabrication_only = true;
    else if (!std::strcmp(argv[i], "--paper-sizes")) paper_sizes = true;
    else if (!std::strcmp(argv[i], "--scaling")) scaling = true;
    else models.emplace_back(argv[i]);
  }
  if (scaling) {
    if (models.empty()) models.push_back(std::filesystem::path(ROTOMILL_SHARED_MODELS_DIR) / "kitten.obj");
    for (const auto& path : models) scaling_table(path, runs, paper_sizes);
    return 0;
  }
  if (models.empty()) {
    const std::filesystem::path dir(ROTOMILL_SHARED_MODELS_DIR);
    for (const char* name : {"kitten", "moai", "3holes", "david", "BU"})
      if (std::filesystem::exists(dir / (std::string(name) + ".obj"))) models.push_back(dir / (std::string(name) + ".obj"));
  }
  std::printf("# model faces stage seconds (median of %d runs)\n", runs);
  for (const auto& path : models) {
    const std::string name = path.stem().string();
    std::vector<Row> rows{{"read", {}}, {"validate", {}}, {"prefilter", {}}, {"visibility_120", {}},
                          {"axis_search", {}}, {"placement", {}}};
    Row brute{"axis_brute_force", {}};
    int faces = 0;
    double agreement = 0.0;
    Vec3 fast_axis, slow_axis, polished_axis;
    try {
      for (int run = 0; run < runs; ++run) {
        Mesh mesh;
        rows[0].seconds.push_back(seconds_of([&] { mesh = read_mesh(path); }));
        std::vector<std::string> warnings;
        rows[1].seconds.push_back(seconds_of([&] { validate_solid(mesh, path.string(), {}, warnings); }));
        faces = mesh.num_faces();
        Mesh smoothed;
        rows[2].seconds.push_back(seconds_of([&] { smoothed = taubin_smooth(mesh, {}); }));
        const VisibilityScene scene(smoothed);
        const std::vector<Vec3> directions = baseline_directions();
        rows[3].seconds.push_back(seconds_of([&] { (void)scene.visible_faces(directions); }));
        AxisResult fast;
        rows[4].seconds.push_back(seconds_of([&] { fast = search_rotation_axis(smoothed, scene, {}); }));
        fast_axis = fast.best_candidate.direction;  // paper's score, same candidates as the brute force
        polished_axis = fast.best.direction;  // after side-visibility re-ranking
        rows[5].seconds.push_back(seconds_of([&] {
          const StockFitter fitter(mesh, {}, {});
          (void)fitter.place(fast.best.direction);
        }));
        if (brute_force && run == 0) {
          AxisResult slow;
          brute.seconds.push_back(seconds_of([&] { slow = search_rotation_axis_brute_force(smoothed, scene, {.visibility_rerank = 0, .polish = false}); }));
          slow_axis = slow.best_candidate.direction;
          agreement = std::acos(std::min(1.0, std::abs(fast_axis.dot(slow_axis)))) * 180.0 / std::numbers::pi;
        }
      }
    } catch (const std::exception& e) {
      std::printf("%s error %s\n", name.c_str(), e.what());
      continue;
    }
    for (const Row& row : rows) std::printf("%s %d %s %.4f\n", name.c_str(), faces, row.stage.c_str(), median(row.seconds));
    std::printf("%s %d axis %.4f %.4f %.4f\n", name.c_str(), faces, fast_axis.x(), fast_axis.y(), fast_axis.z());
    std::printf("%s %d axis_chosen %.4f %.4f %.4f\n", name.c_str(), faces, polished_axis.x(), polished_axis.y(), polished_axis.z());
    if (brute_force) {
      std::printf("%s %d %s %.4f\n", name.c_str(), faces, brute.stage.c_str(), median(brute.seconds));
      std::printf("%s %d axis_agreement_deg %.4f\n", name.c_str(), faces, agreement);
      std::printf("%s %d axis_speedup_vs_brute_force %.2f\n", name.c_str(), faces, median(brute.seconds) / median(rows[4].seconds));
    }
    if (pipeline) {
      // Each run also plans with the exact-coordinates stock chain (--exact-booleans), interleaved,
      // as the same-run baseline of the fabrication stage.
      std::vector<std::pair<std::string, std::vector<double>>> stages;
      std::vector<double> exact_fabrication, gcode, through_fabrication, paired, one_at_a_time;
      const PlanOptions options = paper_sizes ? paper_options(name) : PlanOptions{};
      PlanOptions exact_options = options;
      exact_options.fabrication.exact_booleans = true;
      for (int run = 0; run < runs; ++run) {
        Progress quiet(true);
        const PlanResult plan = run_plan(path, options, quiet);
        double through = 0.0;
        bool before_programs = true;
        for (std::size_t k = 0; k < plan.timings.size(); ++k) {
          if (stages.size() <= k) stages.push_back({plan.timings[k].first, {}});
          stages[k].second.push_back(plan.timings[k].second);
          if (plan.timings[k].first == "toolpaths") before_programs = false;
          if (before_programs) through += plan.timings[k].second;
        }
        through_fabrication.push_back(through);
        {
          const VisibilityScene scene(plan.working);
          SegmentationOptions sequential = options.segmentation;
          sequential.paired_moves = false;
          paired.push_back(seconds_of([&] {
            (void)segment(plan.working, scene, plan.regions, plan.face_saliency, options.segmentation);
          }));
          one_at_a_time.push_back(seconds_of([&] {
            (void)segment(plan.working, scene, plan.regions, plan.face_saliency, sequential);
          }));
        }
        // The programs' text, as the write stage makes it (every post asked for), without the disk.
        std::size_t bytes = 0;
        gcode.push_back(seconds_of([&] {
          for (const Dialect dialect : options.posts) {
            PostOptions post = options.post;
            post.dialect = dialect;
            for (const SetupProgram& program : plan.programs) bytes += post_program(program, options.tools, options.machine, post).size();
          }
        }));
        if (bytes == 0) gcode.pop_back();
        Progress quiet_exact(true);
        const PlanResult exact = run_plan(path, exact_options, quiet_exact);
        for (const auto& [stage, seconds] : exact.timings)
          if (stage == "fabrication") exact_fabrication.push_back(seconds);
      }
      double fabrication = 0.0;
      for (const auto& [stage, seconds] : stages) {
        std::string key = stage;
        std::replace(key.begin(), key.end(), ' ', '_');
        std::printf("%s %d plan:%s %.4f\n", name.c_str(), faces, key.c_str(), median(seconds));
        if (stage == "fabrication") fabrication = median(seconds);
      }
      std::printf("%s %d plan:through_fabrication %.4f\n", name.c_str(), faces, median(through_fabrication));
      std::printf("%s %d plan:through_fabrication_vs_visibility_120 %.2f\n", name.c_str(), faces,
                  median(through_fabrication) / median(rows[3].seconds));
      std::printf("%s %d plan:segment_paired %.4f\n", name.c_str(), faces, median(paired));
      std::printf("%s %d plan:segment_one_move_at_a_time %.4f\n", name.c_str(), faces, median(one_at_a_time));
      std::printf("%s %d plan:segment_paired_vs_one_move_at_a_time %.3f\n", name.c_str(), faces,
                  median(paired) / median(one_at_a_time));
      for (const auto& [stage, seconds] : stages)
        if (stage == "toolpaths" && fabrication > 0.0)
          std::printf("%s %d plan:toolpaths_vs_fabrication %.3f\n", name.c_str(), faces, median(seconds) / fabrication);
      if (!gcode.empty()) {
        std::printf("%s %d plan:gcode %.4f\n", name.c_str(), faces, median(gcode));
        for (const auto& [stage, seconds] : stages)
          if (stage == "toolpaths") {
            std::vector<double> both(seconds.size());
            for (std::size_t r = 0; r < both.size() && r < gcode.size(); ++r) both[r] = seconds[r] + gcode[r];
            std::printf("%s %d plan:toolpaths_and_gcode %.4f\n", name.c_str(), faces, median(both));
          }
      }
      if (!exact_fabrication.empty() && fabrication > 0.0) {
        std::printf("%s %d plan:fabrication_exact_booleans %.4f\n", name.c_str(), faces, median(exact_fabrication));
        std::printf("%s %d plan:fabrication_vs_exact_booleans %.3f\n", name.c_str(), faces, fabrication / median(exact_fabrication));
      }
    }
    if (fabrication_only) time_fabrication(path, runs, baseline_directions());
    std::fflush(stdout);
  }
  return 0;
}
