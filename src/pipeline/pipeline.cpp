// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/pipeline.h"

#include "pipeline/programs.h"
#include "pipeline/steps_output.h"
#include "details/nearest_distance.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/visibility.h"

#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <fstream>
#include <functional>
#include <sstream>

namespace rotomill {
namespace {

std::string format_mm(double value) {
  std::ostringstream out;
  out.precision(2);
  out << std::fixed << value;
  return out.str();
}

// Labels every face of the coarse partition.
std::vector<int> region_labels(int num_faces, const EndRegions& regions) {
  std::vector<int> labels(num_faces, static_cast<int>(RegionKind::side));
  for (int f : regions.top) labels[f] = static_cast<int>(RegionKind::top);
  for (int f : regions.bottom) labels[f] = static_cast<int>(RegionKind::bottom);
  return labels;
}

// Per-face saliency on the working connectivity (paper 3.3.2): automatic on the unsmoothed model
// (the same faces as the working mesh unless remeshed), combined by maximum with the user's field.
std::vector<double> compute_face_saliency(const Mesh& validated_input, const SimplifiedMesh& planning, PlanResult& result,
                                          const PlanOptions& options) {
  const int num_faces = result.working.num_faces();
  const bool remeshed = options.prefilter.remesh_edge > 0.0;
  std::vector<double> automatic;
  if (options.auto_saliency) {
    // Saliency is scale-invariant (computed at unit diagonal), so the machine-frame detail serves.
    // Remeshed: the working mesh unsmoothed does not exist, so its own (smoothed) surface is used.
    const Mesh& detail = remeshed ? result.working : result.detail;
    automatic = face_saliency(detail, vertex_saliency(detail, options.saliency));
  }
  if (options.user_saliency.empty()) {
    if (automatic.empty()) automatic.assign(num_faces, 0.0);
    return automatic;
  }
  if (remeshed)
    throw UsageError("--saliency gives values for the input mesh and cannot be combined with --remesh-edge");
  const UserSaliency user = read_user_saliency(options.user_saliency, validated_input.num_vertices(), validated_input.num_faces());
  result.user_saliency_used = true;
  std::vector<double> user_faces = user_saliency_per_face(validated_input, user);
  if (planning.remeshed) {
    // A regular remesh: each of its faces takes the value of the input face nearest to it.
    std::vector<double> copy_faces(planning.mesh.faces.size(), 0.0);
    for (std::size_t f = 0; f < planning.mesh.faces.size(); ++f) copy_faces[f] = user_faces[planning.input_face[f]];
    user_faces = std::move(copy_faces);
  } else if (planning.simplified) {
    // The copy's vertices are the input's: each of its faces takes the most any input face
    // around one of its corners was given (a painted spot is protected, however coarse the copy).
    std::vector<double> at_vertex(validated_input.vertices.size(), 0.0);
    for (std::size_t f = 0; f < validated_input.faces.size(); ++f)
      for (const int v : validated_input.faces[f]) at_vertex[v] = std::max(at_vertex[v], user_faces[f]);
    std::vector<double> copy_faces(planning.mesh.faces.size(), 0.0);
    for (std::size_t f = 0; f < planning.mesh.faces.size(); ++f)
      for (const int v : planning.mesh.faces[f]) copy_faces[f] = std::max(copy_faces[f], at_vertex[planning.input_vertex[v]]);
    user_faces = std::move(copy_faces);
  }
  return automatic.empty() ? user_faces : combine_saliency(automatic, user_faces);
}

// Saliency where the chart boundaries run (length-weighted mean over boundary edges) against the
// area-weighted mean over the surface: the saliency term of eq. 5 should push boundaries into
// low-saliency areas, so the first should be clearly below the second.
void measure_boundary_saliency(const Mesh& mesh, const std::vector<std::array<int, 3>>& adjacency,
                               const std::vector<int>& labels, const std::vector<double>& saliency, PlanResult& result) {
  const std::vector<double> areas = face_areas(mesh);
  double area = 0.0, weighted = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    area += areas[f];
    weighted += areas[f] * saliency[f];
  }
  result.surface_mean_saliency = area > 0.0 ? weighted / area : 0.0;
  double length = 0.0, along = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int i = 0; i < 3; ++i) {
      const int g = adjacency[f][i];
      if (g <= f || labels[g] == labels[f]) continue;  // each boundary edge once
      const double l = (mesh.vertices[mesh.faces[f][(i + 1) % 3]] - mesh.vertices[mesh.faces[f][i]]).norm();
      length += l;
      along += l * 0.5 * (saliency[f] + saliency[g]);
    }
  result.boundary_mean_saliency = length > 0.0 ? along / length : 0.0;
}

// Side segmentation (paper 3.3.1), small-chart clean-up and boundary smoothing (3.3.3).
// `segmented` is called once the segmentation is done, before the stages that use one core.
template <class Timed>
void segment_into_charts(PlanResult& result, const PlanOptions& options, Progress& progress, Timed&& timed,
                         const std::function<void()>& segmented) {
  const int side_count = options.segmentation.side_directions;
  std::unique_ptr<VisibilityScene> scene;
  timed("segmentation", [&] {
    scene = std::make_unique<VisibilityScene>(result.working);
    result.segmentation = segment(result.working, *scene, result.regions, result.face_saliency, options.segmentation, &progress);
  });
  segmented();
  const double total_area = surface_area(result.working);
  if (!result.segmentation.unseen_faces.empty()) {
    std::ostringstream line;
    line.precision(3);
    line << result.segmentation.unseen_faces.size() << " face(s) outside the end regions are visible from no side direction: "
         << result.segmentation.unseen_area << " mm2 (" << 100.0 * result.segmentation.unseen_area / total_area
         << "% of the surface); they take the best-aligned label";
    progress.message("warning: " + line.str());
    result.warnings.push_back(line.str());
  }
  std::vector<int> labels = result.segmentation.labels;
  timed("chart cleanup", [&] {
    result.cleanup = remove_small_charts(result.working, result.segmentation.side_visibility, labels, options.charts, side_count);
    if (options.reaim_charts)
      result.reaim = reaim_side_charts(result.working, result.segmentation.side_visibility, labels, side_count,
                                       options.reaim_max_turn_deg);
    result.rescue = rescue_hidden_faces(result.working, result.segmentation.side_visibility, result.segmentation.labels,
                                        labels, options.charts, side_count);
  });
  const auto adjacency = face_adjacency(result.working);
  const std::vector<int> chart_of_face = chart_ids(result.working, adjacency, labels);
  measure_boundary_saliency(result.working, adjacency, labels, result.face_saliency, result);
  timed("boundary smoothing", [&] {
    if (options.smooth_boundaries) {
      // The end regions stay exactly as found (their faces are the ones visible along +-X).
      BoundarySmoothingOptions boundary = options.boundary;
      for (int f : result.regions.top) boundary.fixed_charts.push_back(chart_of_face[f]);
      for (int f : result.regions.bottom) boundary.fixed_charts.push_back(chart_of_face[f]);
      std::sort(boundary.fixed_charts.begin(), boundary.fixed_charts.end());
      boundary.fixed_charts.erase(std::unique(boundary.fixed_charts.begin(), boundary.fixed_charts.end()),
                                  boundary.fixed_charts.end());
      result.charted = smooth_chart_boundaries(result.working, chart_of_face, boundary);
    } else {
      result.charted = SmoothedCharts{};
      result.charted.mesh = result.working;
      result.charted.face_chart = chart_of_face;
      result.charted.parent_face.resize(result.working.num_faces());
      std::iota(result.charted.parent_face.begin(), result.charted.parent_face.end(), 0);
      // Every vertex lies at a corner of some face of the working mesh.
      result.charted.vertex_origin.assign(result.working.num_vertices(), SurfacePoint{});
      for (int f = 0; f < result.working.num_faces(); ++f)
        for (int k = 0; k < 3; ++k) {
          SurfacePoint& origin = result.charted.vertex_origin[result.working.faces[f][k]];
          if (origin.face >= 0) continue;
          origin.face = f;
          origin.barycentric = Vec3::Unit(k);
        }
    }
  });
  // Labels follow the charts through the refinement; chart ids are renumbered on the final mesh.
  std::vector<int> chart_label(*std::max_element(chart_of_face.begin(), chart_of_face.end()) + 1, -1);
  for (int f = 0; f < result.working.num_faces(); ++f) chart_label[chart_of_face[f]] = labels[f];
  result.face_label.resize(result.charted.mesh.num_faces());
  for (int f = 0; f < result.charted.mesh.num_faces(); ++f) result.face_label[f] = chart_label[result.charted.face_chart[f]];
  // Pieces the smoothed boundary handed to a chart that cannot see them go back to their face's
  // label (3holes' grazing hole walls).
  result.boundary_pieces_kept = keep_pieces_where_seen(result.charted.parent_face, labels,
                                                      result.segmentation.side_visibility, result.face_label, side_count);
  // Smoothing may cut pieces off a thin chart (the rescue's charts are often thin): a side piece
  // smaller than a rescue chart may be joins its longest-bordering side neighbour.
  if (options.charts.min_rescue_area > 0.0)
    result.fragments_merged = merge_fragments(result.charted.mesh, result.face_label, side_count,
                                              options.charts.min_rescue_area * surface_area(result.charted.mesh));
  const auto final_adjacency = face_adjacency(result.charted.mesh);
  result.charted.face_chart = chart_ids(result.charted.mesh, final_adjacency, result.face_label);
  result.charts = charts_of(result.charted.mesh, final_adjacency, result.face_label, side_count);
}

}  // namespace

double estimated_plan_memory_mb(std::size_t faces, int max_working_faces) {
  // The planning's share follows the working copy; the input itself stays, with the distances'
  // and the tool paths' structures over it (about a quarter of the planning's per face).
  const double working = max_working_faces > 0 ? std::min<double>(static_cast<double>(faces), max_working_faces)
                                               : static_cast<double>(faces);
  return 400.0 + 2.1e-3 * working + 0.5e-3 * (static_cast<double>(faces) - working);
}

namespace {

// MemAvailable of /proc/meminfo, MB; 0 when it cannot be read.
double available_memory_mb() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb / 1024.0;
  return 0.0;
}

// A mesh too big for the memory the plan may use is refused before the work starts (never an
// out-of-memory kill half-way): with the way out, a coarser working mesh.
void check_memory(const Mesh& mesh, const std::filesystem::path& input, const PlanOptions& options) {
  if (options.prefilter.remesh_edge > 0.0) return;  // the plan works on the remeshed copy
  const double limit = options.max_memory_mb > 0.0 ? options.max_memory_mb : available_memory_mb();
  const double need = estimated_plan_memory_mb(static_cast<std::size_t>(mesh.num_faces()), options.prefilter.max_faces);
  if (limit <= 0.0 || need <= limit) return;
  std::ostringstream what;
  what.precision(0);
  what << std::fixed << input.string() << ": " << mesh.num_faces() << " faces would need about " << need << " MB, more than the "
       << limit << " MB " << (options.max_memory_mb > 0.0 ? "allowed (--max-memory)" : "available")
       << "; plan a coarser working mesh with --remesh-edge MM (for instance 0.5) or a smaller --max-working-faces, or free memory";
  throw InfeasibleError(what.str());
}

}  // namespace

PlanResult run_plan(const std::filesystem::path& input, const PlanOptions& options, Progress& progress) {
  PlanResult result;
  result.input_path = input;
  auto timed = [&](const std::string& name, auto&& work) {
    progress.stage(name);
    work();
    result.timings.emplace_back(name, progress.finish_stage());
  };

  Mesh mesh, stock_mesh;
  timed("read", [&] {
    mesh = read_mesh(input, &result.warnings);
    if (!options.stock_file.empty()) {  // read first, so that a bad stock file fails fast
      stock_mesh = read_mesh(options.stock_file, &result.warnings);
      validate_solid(stock_mesh, options.stock_file.string(), {}, result.warnings);
      stock_mesh = transformed(stock_mesh, options.stock_transform);
    }
    check_memory(mesh, input, options);
  });
  result.input_vertices = mesh.num_vertices();
  result.input_faces = mesh.num_faces();
  timed("validate", [&] {
    const Mesh before = options.validation.repair ? mesh : Mesh{};
    if (validate_solid(mesh, input.string(), options.validation, result.warnings)) {
      // How far the repair moved the surface: the envelope's vertices from the input's surface.
      const std::vector<double> d = details_internal::nearest_distances(before, mesh.vertices);
      double largest = 0.0, sum = 0.0;
      for (const double v : d) {
        largest = std::max(largest, v);
        sum += v;
      }
      std::ostringstream line;
      line.precision(3);
      line << input.string() << ": the outer envelope lies within " << largest << " (mean " << (d.empty() ? 0.0 : sum / d.size())
           << ", input units) of the input's surface";
      result.warnings.push_back(line.str());
    }
  });
  for (const std::string& w : result.warnings) progress.message("warning: " + w);

  // A finer input than the decisions need is planned on a coarser copy of the same shape: its
  // cost and the smoothing's reach would follow the tessellation otherwise. The model itself
  // still makes the fit, the distances, the verification and the tool paths.
  SimplifiedMesh planning;
  timed("simplify", [&] {
    if (options.prefilter.remesh_edge > 0.0) {
      planning = simplify_for_planning(mesh, 0, 0.0);  // the remeshing makes the working mesh
      return;
    }
    // Slivers and long edges would steer the smoothing: such an input is planned on a regular copy.
    planning = regularize_for_planning(mesh, options.prefilter);
    if (!planning.remeshed)
      planning = simplify_for_planning(mesh, options.prefilter.max_faces, options.prefilter.max_error);
  });
  result.planning_faces = planning.mesh.num_faces();
  result.planning_error = planning.error;
  result.planning_simplified = planning.simplified;
  result.planning_remeshed = planning.remeshed;
  if (planning.simplified) {
    std::ostringstream line;
    line.precision(3);
    line << "planning on " << (planning.remeshed ? "a regular remesh" : "a copy") << " of " << planning.mesh.num_faces()
         << " faces (of " << mesh.num_faces() << (planning.remeshed ? ", whose slivers or long edges would steer the smoothing" : "")
         << "), the surface within " << planning.error << " input units";
    progress.message(line.str());
  }
  // Decisions (axis, regions) are taken on the prefiltered copy; the fit uses the real model.
  Mesh smoothed;
  PrefilterOptions smoothing = options.prefilter;
  smoothing.remesh_edge = 0.0;  // remeshing is in millimetres, so it runs after scaling
  timed("prefilter", [&] { smoothed = taubin_smooth(planning.mesh, smoothing); });

  std::unique_ptr<StockFitter> fitter;
  timed("stock fit", [&] { fitter = std::make_unique<StockFitter>(mesh, options.stock, options.scale); });

  timed("axis search", [&] {
    const VisibilityScene scene(smoothed);
    AxisFitTest fits;
    if (options.scale.mode != ScaleMode::fit_stock) fits = [&](const Vec3& d) { return fitter->fits(d); };
    try {
      result.axis = search_rotation_axis(smoothed, scene, options.axis, fits, &progress);
    } catch (const InfeasibleError&) {
      double best_length = 0.0;
      for (const Vec3& d : fibonacci_hemisphere(options.axis.candidates))
        best_length = std::max(best_length, fitter->max_model_length(d));
      const std::string what = options.scale.mode == ScaleMode::model_length
                                   ? "a model length of " + format_mm(options.scale.model_length) + " mm"
                                   : "the model at its own size (--no-scale)";
      throw InfeasibleError(input.string() + ": " + what + " does not fit the stock " +
                            format_mm(options.stock.diameter) + " x " + format_mm(options.stock.length) +
                            " mm with margin " + format_mm(options.stock.margin) +
                            " mm along any axis; the largest model length that fits is " + format_mm(best_length) +
                            " mm");
    }
  });
  result.axis_input = result.axis.best.direction;
  result.placement = fitter->place(result.axis_input);
  result.max_model_length = fitter->max_model_length(result.axis_input);
  if (!result.placement.fits) throw InfeasibleError(input.string() + ": the model does not fit the stock");

  result.model = transformed(mesh, result.placement.transform);
  if (options.prefilter.remesh_edge > 0.0) {
    timed("remesh", [&] {
      result.detail = isotropic_remesh(result.model, options.prefilter.remesh_edge);
      result.working = taubin_smooth(result.detail, smoothing);
    });
    timed("end regions", [&] {
      const VisibilityScene scene(result.working);
      result.regions = grow_end_regions(make_region_growth_context(result.working), scene, Vec3::UnitX(),
                                        end_min_cos(options.axis), options.axis.visibility);
    });
  } else {
    // Same faces as scored by the search: the similarity transform does not change visibility.
    result.working = transformed(smoothed, result.placement.transform);
    result.detail = planning.simplified ? transformed(planning.mesh, result.placement.transform) : result.model;
    result.regions = result.axis.regions;
  }
  result.face_region = region_labels(result.working.num_faces(), result.regions);
  timed("saliency", [&] { result.face_saliency = compute_face_saliency(mesh, planning, result, options); });
  // How far the smoothing moved the surface is a figure of the report that nothing downstream
  // needs: it is measured on the side, while the serial stages after the segmentation (chart
  // clean-up, boundary smoothing, detail recovery) leave a core idle, and waited for with the
  // distances.
  tbb::task_group side_work;
  segment_into_charts(result, options, progress, timed, [&] {
    side_work.run([&] { result.smoothed_distance = surface_distance(result.working, result.model); });
  });
  timed("detail recovery", [&] {
    if (!options.recover_details) {
      result.restored = result.charted.mesh;
      return;
    }
    std::vector<Vec3> targets = detail_targets(result.detail, result.charted.vertex_origin);
    // Planned on a simplified copy: the detail to bring back is the model's own surface, at
    // the copy's resolution (each target moves to its nearest point of the model).
    if (result.planning_simplified) targets = details_internal::nearest_points(result.model, targets);
    result.details = recover_details(result.charted.mesh, targets, result.face_label,
                                     label_directions(options.segmentation.side_directions), options.details);
    DetailResult& d = result.details;
    d.untangled_vertices = untangle_self_intersections(d.restored, result.charted.mesh);
    if (d.untangled_vertices > 0) {  // the moved faces are counted again
      d.unfixable_faces = height_field_violations(d.restored, result.face_label,
                                                  label_directions(options.segmentation.side_directions),
                                                  options.details.min_draft_angle_deg);
      d.violating_faces = static_cast<int>(d.unfixable_faces.size());
      const std::vector<double> areas = face_areas(d.restored);
      d.violating_area = 0.0;
      for (int f : d.unfixable_faces) d.violating_area += areas[f];
    }
    result.restored = d.restored;
  });
  // How far the restored part strays from the model (the fabrication's stock margin needs it)
  // does not depend on the charts: it is measured beside the chart check, whose visibility
  // queries leave a core idle at times, and waited for in the distances stage.
  side_work.run([&] { result.restored_distance = surface_distance(result.restored, result.model); });
  // Charts measured on the final geometry: areas, and the area each chart's direction cannot see.
  timed("chart check", [&] {
    const VisibilityScene final_scene(result.restored);
    // What each direction sees moved with the smoothed boundaries and the recovered detail: the
    // rescue once more, on the final geometry.
    result.final_rescue = rescue_hidden_on_final(result.restored, final_scene, result.face_label, options.charts,
                                                 options.segmentation.side_directions, options.segmentation.visibility);
    if (result.final_rescue.faces > 0) {
      const auto final_adjacency = face_adjacency(result.restored);
      result.charted.face_chart = chart_ids(result.restored, final_adjacency, result.face_label);
      result.charts = charts_of(result.restored, final_adjacency, result.face_label, options.segmentation.side_directions);
    }
    const std::vector<double> areas = face_areas(result.restored);
    for (Chart& chart : result.charts) {
      chart.area = 0.0;
      for (int f : chart.faces) chart.area += areas[f];
    }
    result.chart_hidden_area = chart_hidden_areas(result.restored, final_scene, result.charts,
                                                  options.segmentation.side_directions, options.segmentation.visibility);
    result.hidden_floor = hidden_floor(result.restored, final_scene, result.charts, options.segmentation.side_directions,
                                       options.segmentation.visibility);
  });
  {
    std::ostringstream summary;
    double hidden = 0.0;
    for (double a : result.chart_hidden_area) hidden += a;
    summary.precision(3);
    summary << result.charts.size() << " charts (" << result.cleanup.removed_charts
            << " small ones merged); area not visible from its chart's direction: " << hidden << " mm2 ("
            << 100.0 * hidden / surface_area(result.restored) << "%)";
    progress.message(summary.str());
  }
  timed("distances", [&] { side_work.wait(); });
  if (!options.segment_only) {
    // The walls leave room for the tools: they lean at least as far as the assemblies need to
    // reach a chart's border with the holder clear of the wall (the paper's 25 deg is one case).
    result.fabrication_options = options.fabrication;
    result.wall_angle_needed_deg =
        std::max(wall_angle_needed_deg(options.tools.roughing), wall_angle_needed_deg(options.tools.finishing));
    double& lean = result.fabrication_options.wall_angle_deg;
    std::ostringstream note;
    note.precision(1);
    note << std::fixed;
    if (options.wall_angle_from_tools && lean < result.wall_angle_needed_deg + 1.0) {
      lean = std::min(80.0, result.wall_angle_needed_deg + 1.0);
      note << "walls lean " << lean << " deg (the tools' holders and shanks need " << result.wall_angle_needed_deg << " deg)";
      progress.message(note.str());
    }
    if (lean < result.wall_angle_needed_deg) {
      note.str("");
      note << "--wall-angle " << lean << " deg is less than the " << result.wall_angle_needed_deg
           << " deg the tools need: a holder or shank keeps the cutter off the foot of deep walls (reported per step as unreached)";
      result.warnings.push_back(note.str());
      progress.message("warning: " + note.str());
    }
    timed("fabrication", [&] {
      // The margin was checked on the model; the restored part may stray from it by its distance.
      StockOptions stock = options.stock;
      stock.margin = std::max(0.0, stock.margin - result.restored_distance.hausdorff);
      try {
        result.fabrication = plan_fabrication(result.restored, result.face_label, result.charts,
                                              options.segmentation.side_directions, stock, result.fabrication_options,
                                              &progress, options.stock_file.empty() ? nullptr : &stock_mesh);
      } catch (const InfeasibleError& e) {
        throw InfeasibleError(input.string() + ": " + e.what());
      } catch (const InputError& e) {
        if (options.stock_file.empty()) throw;
        throw InputError(options.stock_file.string() + ": " + e.what());
      }
      result.fabricated = true;
    });
    if (options.programs) {
      timed("toolpaths", [&] {
        result.programs = pipeline_internal::plan_programs(result.fabrication, result.model, options.stock, options, progress);
      });
      for (const SetupProgram& p : result.programs)
        for (const StepToolpaths& st : p.steps)
          for (const std::string& w : st.warnings) {
            progress.message("warning: " + st.name + ": " + w);
            result.warnings.push_back(st.name + ": " + w);
          }
    }
    const FabricationPlan& plan = result.fabrication;
    std::ostringstream line;
    line.precision(3);
    line << plan.steps.size() << " steps; surface milled from another direction " << plan.wrong_direction_area
         << " mm2 (" << 100.0 * plan.wrong_direction_area / plan.surface_area << "%); stock left on the part "
         << plan.waste_volume << " mm3 (" << 100.0 * plan.waste_volume / plan.model_volume << "% of the model), up to "
         << plan.waste_max_thickness << " mm thick";
    progress.message(line.str());
    if (plan.float_rounding.defective_faces > 0) {
      std::ostringstream warning;
      warning << plan.float_rounding.defective_faces
              << " face(s) of the step meshes still cross another one once rounded to the floats of an STL";
      progress.message("warning: " + warning.str());
      result.warnings.push_back(warning.str());
    }
  }
  if (result.details.violating_faces > 0) {
    std::ostringstream line;
    line.precision(3);
    line << result.details.violating_faces << " face(s) could not be made height fields for their direction ("
         << result.details.violating_area << " mm2)";
    progress.message("warning: " + line.str());
    result.warnings.push_back(line.str());
  }
  return result;
}

namespace {

// Distinct, stable colours: top blue, bottom red (as the paper's figures), side charts spread
// around the hue circle by the golden angle.
Rgb chart_color(const Chart& chart, int side_index) {
  if (chart.kind == ChartKind::top) return {60, 60, 200};
  if (chart.kind == ChartKind::bottom) return {200, 60, 60};
  // Hues 40-200 degrees (yellow to cyan) stay clear of the top blue and the bottom red.
  const double hue = (40.0 + std::fmod(side_index * 97.0, 160.0)) / 60.0;
  const double s = 0.55, v = 0.9, c = v * s, x = c * (1.0 - std::abs(std::fmod(hue, 2.0) - 1.0)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  auto byte = [&](double u) { return static_cast<std::uint8_t>(std::lround(255.0 * (u + m))); };
  return {byte(r), byte(g), byte(b)};
}

}  // namespace

void write_plan(const PlanResult& result, const PlanOptions& options, const std::filesystem::path& directory) {
  const OutputBatch batch;  // an interrupt waits until every file of the plan is in place
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw IoError(directory.string() + ": cannot create output directory: " + ec.message());
  std::vector<Rgb> palette(result.charts.size());
  int side_index = 0;
  for (const Chart& chart : result.charts) palette[chart.id] = chart_color(chart, chart.kind == ChartKind::side ? side_index++ : 0);
  const Mesh& mesh = result.charted.mesh;
  std::vector<Rgb> colors(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) colors[f] = palette[result.charted.face_chart[f]];
  // The graph cut's saliency (paper eq. 5) per face, in thousandths: the report colours by it.
  std::vector<int> saliency_permille(mesh.num_faces(), 0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int parent = result.charted.parent_face[f];
    if (parent >= 0 && parent < static_cast<int>(result.face_saliency.size()))
      saliency_permille[f] = static_cast<int>(std::lround(1000.0 * result.face_saliency[parent]));
  }
  write_ply(directory / "segmentation.ply", result.restored,
            {{"label", result.face_label}, {"chart", result.charted.face_chart}, {"saliency_permille", saliency_permille}},
            colors);
  if (result.fabricated) {
    pipeline_internal::write_fabrication(result.fabrication, directory,
                                         result.programs.empty() ? std::string() : pipeline_internal::programs_sheet(result.programs, options));
    if (!result.programs.empty()) pipeline_internal::write_programs(result.programs, options, directory);
    else std::filesystem::remove_all(directory / "gcode", ec);
  } else {
    std::filesystem::remove_all(directory / "gcode", ec);
    // Steps left by an earlier plan in this directory would not match the new plan.json.
    std::filesystem::remove_all(directory / "steps", ec);
    std::filesystem::remove(directory / "setup.md", ec);
  }
  const std::string json = plan_json(result, options);
  write_file_atomically(directory / "plan.json", [&](std::ostream& out) { out << json << '\n'; });
}

}  // namespace rotomill
