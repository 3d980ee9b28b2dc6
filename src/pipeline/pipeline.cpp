// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/pipeline.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/visibility.h"

#include <cmath>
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

}  // namespace

PlanResult run_plan(const std::filesystem::path& input, const PlanOptions& options, Progress& progress) {
  PlanResult result;
  result.input_path = input;
  auto timed = [&](const std::string& name, auto&& work) {
    progress.stage(name);
    work();
    result.timings.emplace_back(name, progress.finish_stage());
  };

  Mesh mesh;
  timed("read", [&] { mesh = read_mesh(input); });
  result.input_vertices = mesh.num_vertices();
  result.input_faces = mesh.num_faces();
  timed("validate", [&] { validate_solid(mesh, input.string(), options.validation, result.warnings); });
  for (const std::string& w : result.warnings) progress.message("warning: " + w);

  // Decisions (axis, regions) are taken on the prefiltered copy; the fit uses the real model.
  Mesh smoothed;
  PrefilterOptions smoothing = options.prefilter;
  smoothing.remesh_edge = 0.0;  // remeshing is in millimetres, so it runs after scaling
  timed("prefilter", [&] { smoothed = taubin_smooth(mesh, smoothing); });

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
      result.working = taubin_smooth(isotropic_remesh(result.model, options.prefilter.remesh_edge), smoothing);
    });
    timed("end regions", [&] {
      const VisibilityScene scene(result.working);
      result.regions = grow_end_regions(make_region_growth_context(result.working), scene, Vec3::UnitX(),
                                        end_min_cos(options.axis), options.axis.visibility);
    });
  } else {
    // Same faces as scored by the search: the similarity transform does not change visibility.
    result.working = transformed(smoothed, result.placement.transform);
    result.regions = result.axis.regions;
  }
  result.face_region = region_labels(result.working.num_faces(), result.regions);
  return result;
}

void write_plan(const PlanResult& result, const PlanOptions& options, const std::filesystem::path& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw IoError(directory.string() + ": cannot create output directory: " + ec.message());
  std::vector<Rgb> colors(result.face_region.size());
  std::vector<int> chart(result.face_region.size());
  for (std::size_t f = 0; f < colors.size(); ++f) {
    const auto kind = static_cast<RegionKind>(result.face_region[f]);
    colors[f] = kind == RegionKind::top ? Rgb{60, 60, 200} : kind == RegionKind::bottom ? Rgb{200, 60, 60} : Rgb{170, 170, 170};
    chart[f] = result.face_region[f];
  }
  write_ply(directory / "segmentation.ply", result.working,
            {{"label", result.face_region}, {"chart", chart}}, colors);
  const std::string json = plan_json(result, options);
  write_file_atomically(directory / "plan.json", [&](std::ostream& out) { out << json << '\n'; });
}

}  // namespace rotomill
