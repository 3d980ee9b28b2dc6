// SPDX-License-Identifier: GPL-3.0-or-later
// The rotomill command-line program. Maps every outcome to an exit code (errors.h) and never lets
// an exception escape.
#include "interrupt.h"
#include "rotomill/heap.h"
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/machine.h"
#include "rotomill/pipeline.h"
#include "rotomill/post.h"
#include "rotomill/report.h"
#include "rotomill/simulation.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

using namespace rotomill;

// Options of the fabrication sequence (paper 3.5, docs/fabrication.md).
void add_fabrication_options(CLI::App& plan, PlanOptions& o) {
  FabricationOptions& f = o.fabrication;
  plan.add_option("--wall-angle", f.wall_angle_deg,
                  "Walls around each chart lean this far from the milling direction [deg] (default: this, or 1 deg more than the tools' holders need)")
      ->capture_default_str()->check(CLI::Range(1.0, 80.0))->each([&o](const std::string&) { o.wall_angle_from_tools = false; });
  plan.add_option("--fabrication-grid", f.grid_spacing, "Spacing of the height grid of each step's removal region [mm]")
      ->capture_default_str()->check(CLI::Range(0.02, 5.0));
  plan.add_option("--clearance", f.clearance, "A step keeps this far from surfaces it does not mill [mm]")
      ->capture_default_str()->check(CLI::Range(0.01, 10.0));
  plan.add_flag("--exact-booleans", f.exact_booleans,
                "Run the stock chain's Booleans on exact rational coordinates throughout (slower; by default points are rounded after each Boolean, with exact coordinates as fallback)");
  bool whole_booleans = false;
  plan.add_flag("--whole-booleans", whole_booleans,
                "Corefine the whole operands in every rounded Boolean instead of only the faces that can meet the other operand (the same solids, slower)")
      ->each([&f](const std::string&) { f.local_booleans = false; });
  const std::map<std::string, FirstEnd> ends{{"top", FirstEnd::top}, {"bottom", FirstEnd::bottom}, {"larger", FirstEnd::larger}};
  plan.add_option("--first-end", f.first_end, "End milled first: top (+X), bottom (-X) or larger (the larger end region)")
      ->transform(CLI::CheckedTransformer(ends, CLI::ignore_case))
      ->default_str("larger");
}

// Machine, tools and programs (machine.h, toolpath.h, post.h; docs/machine.md, docs/gcode.md).
struct ProgramFiles {
  std::string machine_file, tools_file, material, posts = "linuxcnc";  // material empty: the tools file's, else wood
  bool no_gcode = false;
};

void add_program_options(CLI::App& plan, PlanOptions& o, ProgramFiles& files) {
  plan.add_flag("--no-gcode", files.no_gcode, "Stop after the step files: no tool paths, no G-code");
  plan.add_option("--machine", files.machine_file, "Machine file (JSON, docs/machine.md); default: the built-in Stepcraft 2/840 with rotary unit");
  plan.add_option("--tools", files.tools_file, "Tools file (JSON, docs/machine.md); default: T1 3 mm flat, T2 1 mm ball");
  plan.add_option("--material", files.material,
                  "Material whose feeds and speeds the tools use: wood, foam, wax or one the tools file defines (default: the tools file's, else wood)");
  plan.add_option("--post", files.posts, "G-code dialects: linuxcnc, grblhal, mach, uccnc, fluidnc, a comma-separated list, or all")
      ->capture_default_str();
  plan.add_option("--stock-allowance", o.toolpath.stock_allowance, "Material the roughing leaves on the target [mm]")
      ->capture_default_str()->check(CLI::Range(0.0, 5.0));
  plan.add_option("--scallop", o.toolpath.scallop, "Cusp height between finishing passes, sets their step-over [mm]")
      ->capture_default_str()->check(CLI::Range(0.0005, 0.5));
  plan.add_flag("--coolant", o.post.coolant, "Switch coolant (M8) on while cutting");
}

// Reads and validates the machine and tool files before any planning: a bad file fails at once.
void load_program_files(const ProgramFiles& files, PlanOptions& o) {
  o.programs = !files.no_gcode;
  o.machine = files.machine_file.empty() ? default_machine() : read_machine(files.machine_file);
  o.tools = files.tools_file.empty() ? default_tools(files.material.empty() ? "wood" : files.material)
                                     : read_tools(files.tools_file, files.material);
  validate(o.machine);
  validate(o.tools, o.machine);
  o.posts = parse_posts(files.posts);
}

void add_plan_options(CLI::App& plan, PlanOptions& o, std::string& input, std::string& output, bool& quiet,
                      double& model_length, bool& no_scale) {
  plan.add_option("mesh", input, "Input mesh (OBJ, STL, PLY, OFF, 3MF)")->required();
  plan.add_option("-o,--output", output, "Output directory (created if missing)")->required();
  plan.add_flag("-q,--quiet", quiet, "No progress output on stderr");
  plan.add_flag("--repair", o.validation.repair, "Fill holes and fix orientation of open or inconsistent meshes");
  plan.add_flag("--largest-component", o.validation.largest_component,
                "Keep only the largest connected component instead of rejecting the mesh");
  plan.add_option("--stock-diameter", o.stock.diameter, "Stock cylinder diameter [mm]")->capture_default_str()->check(CLI::PositiveNumber);
  plan.add_option("--stock-length", o.stock.length, "Stock cylinder length along the rotation axis [mm]")->capture_default_str()->check(CLI::PositiveNumber);
  plan.add_option("--stock-margin", o.stock.margin, "Clearance between model and stock surface and ends [mm]")->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--stock", o.stock_file, "Closed stock mesh used instead of the cylinder (the cylinder still sets the fit) [mm]");
  plan.add_option_function<std::vector<double>>(
          "--stock-transform",
          [&o](const std::vector<double>& m) {
            for (int i = 0; i < 16; ++i) o.stock_transform(i / 4, i % 4) = m[i];
          },
          "Stock file coordinates -> machine frame: 16 numbers, row by row")
      ->expected(16)
      ->delimiter(',');
  auto* length = plan.add_option("--model-length", model_length,
                                 "Scale the model so its extent along the chosen axis is this [mm] (default: largest that fits)")
                     ->check(CLI::PositiveNumber);
  plan.add_flag("--no-scale", no_scale, "Keep the input units as millimetres")->excludes(length);
  plan.add_option("--smooth-iterations", o.prefilter.smooth_iterations,
                  "Taubin prefilter iterations (0 disables) [count]")->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--remesh-edge", o.prefilter.remesh_edge,
                  "Isotropic remeshing target edge length, 0 = off [mm]")->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--max-working-faces", o.prefilter.max_faces,
                  "Plan a finer input on a simplified copy of at most this many faces (the model itself still makes the "
                  "tool paths and the verification), 0 = never [count]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--regular-edge", o.prefilter.regular_edge,
                  "Plan an input with slivers or long edges on an isotropic remesh at this edge length, 0 = never "
                  "[fraction of the bounding-box diagonal]")
      ->capture_default_str()->check(CLI::Range(0.0, 0.5));
  plan.add_option("--max-memory", o.max_memory_mb,
                  "Refuse a mesh whose plan would need more memory than this, 0 = what is available [MB]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--axis-candidates", o.axis.candidates,
                  "Rotation-axis candidates on the hemisphere [count]")->capture_default_str()->check(CLI::Range(1, 1000000));
  plan.add_option("--axis-coarse-stride", o.axis.coarse_stride,
                  "Axis search scores every k-th candidate first, then refines around the best; 1 = all [count]")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  plan.add_flag("--axis-polish", o.axis.polish,
                "Refine the best sampled axis by a pattern search off the candidate grid (slower)");
  plan.add_option("--axis-rerank", o.axis.visibility_rerank,
                  "Re-rank this many diverse best axes by side visibility; 0 = paper's score only [count]")
      ->capture_default_str()->check(CLI::Range(0, 100));
  plan.add_option("--axis-unseen-penalty", o.axis.unseen_penalty,
                  "In that re-ranking, each unit of side surface no side direction sees costs this much score "
                  "beyond its lost side term [score per area]")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0e6));
  plan.add_option("--end-min-angle", o.axis.end_min_angle_deg,
                  "End-region faces must lean at least this far from parallel to the axis [deg]")
      ->capture_default_str()->check(CLI::Range(0.0, 89.0));
  plan.add_option("--visibility-angle", o.axis.visibility.min_angle_deg,
                  "Faces within this angle of parallel to the milling direction count as not visible [deg]")
      ->capture_default_str()->check(CLI::Range(0.0, 89.0));
  plan.add_flag("--visibility-corners", o.axis.visibility.corner_samples,
                "Also require rays from points near each face's corners to be free");
  plan.add_option("--saliency", o.user_saliency,
                  "User saliency for the input mesh: PLY with a 'saliency' property or text, one value per face or vertex, in [0,1]");
  plan.add_flag("--no-auto-saliency", [&o](std::int64_t) { o.auto_saliency = false; },
                "Use only the --saliency field (no automatic saliency)");
  plan.add_option("--side-directions", o.segmentation.side_directions,
                  "Side milling directions around the axis (labels) [count]")->capture_default_str()->check(CLI::Range(2, 3600));
  plan.add_option("--compactness", o.segmentation.compactness,
                  "Graph-cut boundary cost c per mean edge length (paper eq. 5)")->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--saliency-factor", o.segmentation.saliency_factor,
                  "Extra boundary cost at saliency 1 (paper eq. 5, d)")->capture_default_str()->check(CLI::NonNegativeNumber);
  plan.add_option("--min-chart-area", o.charts.min_chart_area,
                  "Side charts smaller than this fraction of the surface are merged [fraction]")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  plan.add_option("--max-orphan-fraction", o.charts.max_orphan_fraction,
                  "Keep a small chart when more than this fraction of it is seen by none of its neighbours' directions; 1 = always merge")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  plan.add_option("--min-rescue-area", o.charts.min_rescue_area,
                  "Surface the small-chart merges hid goes back to a direction that sees it, as a chart of its own when at least this "
                  "fraction of the surface; 0 = no rescue [fraction]")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  plan.add_flag("--no-redirected-merge", [&o](std::int64_t) { o.charts.redirect_merges = false; },
                "Dissolve small charts by the flood only, even into neighbours that cannot see their faces");
  plan.add_option("--merge-max-turn", o.charts.merge_max_turn_deg,
                  "Largest turn of a neighbour's direction when a small chart is merged into it [deg]")
      ->capture_default_str()->check(CLI::Range(0.0, 180.0));
  plan.add_flag("--no-reaim", [&o](std::int64_t) { o.reaim_charts = false; },
                "Keep each chart's graph-cut direction after the small-chart clean-up");
  plan.add_flag("--no-boundary-smoothing", [&o](std::int64_t) { o.smooth_boundaries = false; },
                "Keep the graph-cut chart boundaries (no smoothing and refinement)");
  plan.add_flag("--no-detail-recovery", [&o](std::int64_t) { o.recover_details = false; },
                "Keep the prefiltered (smoothed) geometry instead of restoring the detail");
  plan.add_option("--min-draft-angle", o.details.min_draft_angle_deg,
                  "Restored faces must lean at least this far from parallel to their milling direction [deg]")
      ->capture_default_str()->check(CLI::Range(0.0, 89.0));
  plan.add_flag("--segment-only", o.segment_only, "Stop before the fabrication sequence");
  add_fabrication_options(plan, o);
}

// Makes `dir` (and its missing parents) and checks that a file can be made in it. Returns the
// directories it made, outermost first. IoError naming the directory otherwise.
std::vector<std::filesystem::path> prepare_output_directory(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> made;
  std::error_code ec;
  for (fs::path p = fs::absolute(dir, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    made.insert(made.begin(), p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot make the output directory (" + ec.message() + ")");
  const fs::path probe = dir / (".rotomill-write-test-" + std::to_string(::getpid()));
  {
    std::ofstream out(probe, std::ios::binary);
    if (!out || !(out << "x") || !out.flush()) {
      for (auto p = made.rbegin(); p != made.rend(); ++p) fs::remove(*p, ec);
      throw IoError(dir.string() + ": cannot write in the output directory");
    }
  }
  fs::remove(probe, ec);
  return made;
}

// `rotomill verify DIR`: simulates the plan in DIR with real cutters (simulation.h).
struct VerifyCommand {
  CLI::App* command = nullptr;
  std::string dir;
  std::string tool = "ball:1";
  std::string holder = "20x40";
  VerifyOptions options;
  bool gcode = false;
  bool quiet = false;
  int threads = 0;
};

void add_verify_subcommand(CLI::App& app, VerifyCommand& v) {
  v.command = app.add_subcommand("verify", "Simulate the milling of the plan in DIR; write verify.json, verify_deviation.ply, simulated.stl");
  CLI::App& c = *v.command;
  c.add_option("dir", v.dir, "Plan directory written by `rotomill plan` (contains plan.json)")->required();
  c.add_option("--tool", v.tool, "Cutter KIND:DIAMETER[:FLUTE_LENGTH], KIND ball or flat [mm] (flute length default 20)")->capture_default_str();
  c.add_option("--holder", v.holder, "Tool holder DIAMETERxLENGTH above the flutes, or none [mm]")->capture_default_str();
  c.add_option("--resolution", v.options.simulation.resolution, "Voxel size and drop-cutter grid spacing [mm]")
      ->capture_default_str()->check(CLI::Range(0.005, 10.0));
  c.add_option("--tolerance", v.options.deviation.tolerance, "Deviation within +-tolerance counts as on target [mm]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  c.add_flag("--gcode", v.gcode,
             "Simulate the written LinuxCNC programs themselves with the plan's tool assemblies; write verify_gcode.json, verify_gcode_deviation.ply, simulated_gcode.stl");
  c.add_flag("-q,--quiet", v.quiet, "No progress output on stderr");
  c.add_option("--threads", v.threads, "Worker threads, 0 = all cores (results do not depend on it)")
      ->capture_default_str()->check(CLI::Range(0, 1024));
}

int run_verify(VerifyCommand& v) {
  v.options.tool = parse_holder(v.holder, parse_tool(v.tool));
  std::unique_ptr<tbb::global_control> thread_limit;
  if (v.threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, v.threads);
  Progress progress(v.quiet);
  if (v.gcode) {
    GcodeVerifyOptions g;
    g.simulation = v.options.simulation;
    g.deviation = v.options.deviation;
    const GcodeVerifySummary s = verify_gcode(v.dir, g, progress);
    for (const std::string& line : s.problems) std::fprintf(stderr, "rotomill: warning: %s\n", line.c_str());
    if (!v.quiet) {
      const DeviationReport& d = s.deviation;
      std::fprintf(stderr, "[rotomill] programs: material left: mean %.3f p95 %.3f max %.3f mm; gouge: mean %.3f p95 %.3f max %.3f mm; "
                   "within %.3g mm: %.1f%% of the area; %ld colliding positions, %ld in held zones\n",
                   d.material_left.mean_mm, d.material_left.p95_mm, d.material_left.max_mm, d.gouge.mean_mm, d.gouge.p95_mm,
                   d.gouge.max_mm, v.options.deviation.tolerance, 100.0 * d.within_tolerance_mm2 / std::max(d.area_mm2, 1e-300),
                   s.collisions(), s.zone_entries());
      if (const MeshAgreement& m = s.mesh_agreement; m.compared)
        std::fprintf(stderr, "[rotomill] against `rotomill verify`: the same within %.3f mm on %.1f%% of the area; the programs leave "
                     "more on %.1f mm2 (up to %.3f mm more), cut deeper on %.1f mm2 (up to %.3f mm)\n",
                     m.bound_mm, 100.0 * m.agree_fraction, m.programs_leave_more_mm2, m.max_more_left_mm, m.programs_gouge_more_mm2,
                     m.max_more_gouge_mm);
      std::fprintf(stderr, "[rotomill] wrote %s\n", (std::filesystem::path(v.dir) / "verify_gcode.json").string().c_str());
    }
    return 0;
  }
  const VerifySummary s = verify_plan(v.dir, v.options, progress);
  for (const std::string& line : s.problems) std::fprintf(stderr, "rotomill: warning: %s\n", line.c_str());
  if (!v.quiet) {
    const DeviationReport& d = s.deviation;
    std::fprintf(stderr, "[rotomill] material left: mean %.3f p95 %.3f max %.3f mm; gouge: mean %.3f p95 %.3f max %.3f mm; "
                 "within %.3g mm: %.1f%% of the area; %d collision(s)\n",
                 d.material_left.mean_mm, d.material_left.p95_mm, d.material_left.max_mm, d.gouge.mean_mm, d.gouge.p95_mm,
                 d.gouge.max_mm, v.options.deviation.tolerance, 100.0 * d.within_tolerance_mm2 / std::max(d.area_mm2, 1e-300),
                 s.simulation.collision_count());
    std::fprintf(stderr, "[rotomill] wrote %s\n", (std::filesystem::path(v.dir) / "verify.json").string().c_str());
  }
  return 0;
}

// The visual report of the plan in `dir` (report.h): DIR/report.html and DIR/images/*.png.
void write_plan_report(const std::filesystem::path& dir, bool quiet, const ReportSources& sources = {}) {
  const auto start = std::chrono::steady_clock::now();
  const ReportSummary s = write_report(dir, {}, sources);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (quiet) return;
  for (const std::string& note : s.notes) std::fprintf(stderr, "[rotomill] report: %s\n", note.c_str());
  std::fprintf(stderr, "[rotomill] wrote %s (%.1f MB) and %zu pictures in %s in %.2f s\n", s.html.string().c_str(),
               s.html_bytes / 1e6, s.images.size(), (dir / "images").string().c_str(), seconds);
}

int run(int argc, char** argv) {
  CLI::App app{"RotoMill: automatic 4-axis milling plans from triangle meshes"};
  app.require_subcommand(1);
  auto* plan = app.add_subcommand("plan", "Plan the milling of MESH into DIR (plan.json, segmentation.ply, steps/*.stl, setup.md)");
  PlanOptions options;
  std::string input, output;
  bool quiet = false, no_scale = false;
  double model_length = 0.0;
  int threads = 0;
  add_plan_options(*plan, options, input, output, quiet, model_length, no_scale);
  ProgramFiles program_files;
  add_program_options(*plan, options, program_files);
  VerifyCommand verify;
  add_verify_subcommand(app, verify);
  plan->add_option("--threads", threads, "Worker threads, 0 = all cores (results do not depend on it)")
      ->capture_default_str()->check(CLI::Range(0, 1024));
  bool no_report = false;
  plan->add_flag("--no-report", no_report, "Do not write report.html and images/ (rotomill report DIR writes them later)");
  std::string report_dir;
  bool report_quiet = false;
  auto* report = app.add_subcommand("report", "Write DIR/report.html and DIR/images/*.png from the plan in DIR (and verify.json when present)");
  report->add_option("dir", report_dir, "Plan directory written by `rotomill plan` (contains plan.json)")->required();
  report->add_flag("-q,--quiet", report_quiet, "No output on stderr");
  bool verify_after = false;
  plan->add_flag("--verify", verify_after,
                 "Then simulate the plan as `rotomill verify DIR` does with its default tool (ball:1, holder 20x40)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(ExitCode::usage);
  }
  if (report->parsed()) {
    write_plan_report(report_dir, report_quiet);
    return 0;
  }
  if (verify.command->parsed()) {
    const int code = run_verify(verify);
    // A report already there is brought up to date with the deviation.
    if (code == 0 && std::filesystem::exists(std::filesystem::path(verify.dir) / "report.html"))
      write_plan_report(verify.dir, verify.quiet);
    return code;
  }
  if (verify_after && options.segment_only) throw UsageError("--verify needs the fabrication steps: drop --segment-only");
  load_program_files(program_files, options);
  if (model_length > 0.0) {
    options.scale.mode = ScaleMode::model_length;
    options.scale.model_length = model_length;
  } else if (no_scale) {
    options.scale.mode = ScaleMode::none;
  }

  const std::filesystem::path input_path(input), output_dir(output);
  std::error_code ec;
  if (std::filesystem::exists(output_dir, ec) && !std::filesystem::is_directory(output_dir, ec))
    throw UsageError(output + ": output path exists and is not a directory");
  protect_input_file(input_path);
  if (!options.stock_file.empty()) protect_input_file(options.stock_file);

  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  // The output directory must take files: found now, not after the planning. Directories made
  // for it are taken away again if the plan fails.
  const std::vector<std::filesystem::path> made = prepare_output_directory(output_dir);
  cli::remove_on_interrupt(made);
  Progress progress(quiet);
  PlanResult result;
  try {
    result = run_plan(input_path, options, progress);
    progress.stage("write");
    const OutputBatch batch;  // the plan's files, and no report of an older plan beside them
    write_plan(result, options, output_dir);
    std::filesystem::remove(output_dir / "report.html", ec);
    std::filesystem::remove_all(output_dir / "images", ec);
    progress.finish_stage();
  } catch (...) {
    for (auto dir = made.rbegin(); dir != made.rend(); ++dir) std::filesystem::remove(*dir, ec);  // only if still empty
    throw;
  }
  if (!quiet) {
    const Vec3& a = result.axis_input;
    std::fprintf(stderr, "[rotomill] axis (input frame) %.4f %.4f %.4f, scale %.4f, top %zu faces, bottom %zu faces\n",
                 a.x(), a.y(), a.z(), result.placement.scale, result.regions.top.size(), result.regions.bottom.size());
    for (std::size_t k = 0; k < result.axis.ranking.size(); ++k) {
      const AxisCandidate& c = result.axis.ranking[k];
      std::fprintf(stderr, "[rotomill]   candidate %zu: axis %.4f %.4f %.4f score %.6g (top %.4g, bottom %.4g, side %.4g)", k + 1,
                   c.direction.x(), c.direction.y(), c.direction.z(), c.score.total(), c.score.top, c.score.bottom,
                   c.score.side);
      if (c.adjusted_score >= 0.0)
        std::fprintf(stderr, ", unseen %.4g, adjusted %.6g", c.unseen_area, c.adjusted_score);
      std::fputc('\n', stderr);
    }
    std::fprintf(stderr, "[rotomill] wrote %s\n", (output_dir / "plan.json").string().c_str());
  }
  if (verify_after) {
    VerifyCommand after;
    after.dir = output_dir.string();
    after.quiet = quiet;
    const int code = run_verify(after);
    if (code != 0) return code;
  }
  // (a report left by an earlier plan in this directory went with the writing of the new plan)
  // The report takes the model, the steps and the programs from memory: they are what the files
  // were just written from.
  if (!no_report) write_plan_report(output_dir, quiet, {&result.model, &result.fabrication.steps, &result.programs});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  rotomill::configure_heap();
  rotomill::cli::install_interrupt_handlers();
  try {
    return run(argc, argv);
  } catch (const rotomill::Error& e) {
    std::fprintf(stderr, "rotomill: error: %s\n", e.what());
    return static_cast<int>(e.exit_code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "rotomill: error: out of memory\n");
    return static_cast<int>(rotomill::ExitCode::internal);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rotomill: internal error: %s\n", e.what());
    return static_cast<int>(rotomill::ExitCode::internal);
  } catch (...) {
    std::fprintf(stderr, "rotomill: internal error: unknown exception\n");
    return static_cast<int>(rotomill::ExitCode::internal);
  }
}
