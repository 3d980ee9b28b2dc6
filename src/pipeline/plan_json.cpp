// SPDX-License-Identifier: GPL-3.0-or-later
// plan.json: the machine-readable plan (schema in docs/plan-json.md).
#include "rotomill/pipeline.h"

#include <nlohmann/json.hpp>

namespace rotomill {
namespace {

using nlohmann::ordered_json;

ordered_json vec(const Vec3& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }

ordered_json matrix_rows(const Mat4& m) {
  ordered_json rows = ordered_json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

ordered_json candidate_json(const AxisCandidate& c, double total_area) {
  return {{"direction", vec(c.direction)},
          {"score", c.score.total()},
          {"score_fraction", c.score.total() / total_area},
          {"top", c.score.top},
          {"bottom", c.score.bottom},
          {"side", c.score.side},
          {"top_faces", c.top_faces},
          {"bottom_faces", c.bottom_faces}};
}

const char* scale_mode_name(ScaleMode mode) {
  switch (mode) {
    case ScaleMode::fit_stock: return "fit_stock";
    case ScaleMode::model_length: return "model_length";
    case ScaleMode::none: return "none";
  }
  return "?";
}

}  // namespace

std::string plan_json(const PlanResult& r, const PlanOptions& o) {
  const std::vector<double> areas = face_areas(r.working);
  double total_area = 0.0, top_area = 0.0, bottom_area = 0.0;
  for (std::size_t f = 0; f < areas.size(); ++f) {
    total_area += areas[f];
    if (r.face_region[f] == static_cast<int>(RegionKind::top)) top_area += areas[f];
    if (r.face_region[f] == static_cast<int>(RegionKind::bottom)) bottom_area += areas[f];
  }
  const double side_area = total_area - top_area - bottom_area;
  const double model_area = surface_area(r.model);

  ordered_json doc;
  doc["format"] = "rotomill-plan";
  doc["version"] = 1;
  doc["units"] = "mm";
  doc["input"] = {{"path", r.input_path.string()}, {"vertices", r.input_vertices}, {"faces", r.input_faces}};
  doc["model"] = {{"vertices", r.model.num_vertices()},
                  {"faces", r.model.num_faces()},
                  {"area_mm2", model_area},
                  {"volume_mm3", signed_volume(r.model)},
                  {"bounding_box_diagonal_mm", bounding_box(r.model).diagonal()}};
  doc["working_mesh"] = {{"vertices", r.working.num_vertices()}, {"faces", r.working.num_faces()}};
  doc["warnings"] = r.warnings;
  doc["transform"] = matrix_rows(r.placement.transform);
  doc["stock"] = {{"shape", "cylinder"},
                  {"axis", "X"},
                  {"diameter", o.stock.diameter},
                  {"length", o.stock.length},
                  {"margin", o.stock.margin},
                  {"center", {0.0, 0.0, 0.0}}};
  doc["fit"] = {{"scale_mode", scale_mode_name(o.scale.mode)},
                {"scale", r.placement.scale},
                {"model_length", r.placement.model_length},
                {"model_radius", r.placement.model_radius},
                {"radial_clearance", r.placement.radial_clearance},
                {"axial_clearance", r.placement.axial_clearance},
                {"max_model_length", r.max_model_length},
                {"fits", r.placement.fits}};
  // Axis scores are sums of areas in input units (the search runs before scaling).
  const double input_area = total_area / (r.placement.scale * r.placement.scale);
  ordered_json ranking = ordered_json::array();
  for (const AxisCandidate& c : r.axis.ranking) ranking.push_back(candidate_json(c, input_area));
  doc["axis"] = {{"direction_input", vec(r.axis_input)},
                 {"direction_machine", vec(Vec3::UnitX())},
                 {"candidates", o.axis.candidates},
                 {"evaluated", r.axis.evaluated},
                 {"rejected_by_fit", r.axis.rejected_by_fit},
                 {"best", candidate_json(r.axis.best, input_area)},
                 {"best_sampled", candidate_json(r.axis.best_candidate, input_area)},
                 {"polished", o.axis.polish},
                 {"top_candidates", ranking}};
  doc["labels"] = ordered_json::array({
      {{"id", static_cast<int>(RegionKind::top)}, {"kind", "top"}, {"direction", vec(Vec3::UnitX())}},
      {{"id", static_cast<int>(RegionKind::bottom)}, {"kind", "bottom"}, {"direction", vec(-Vec3::UnitX())}},
      {{"id", static_cast<int>(RegionKind::side)}, {"kind", "side"}, {"direction", nullptr}},
  });
  doc["regions"] = {
      {"top", {{"faces", r.regions.top.size()}, {"area_mm2", top_area}, {"area_fraction", top_area / total_area}, {"direction", vec(Vec3::UnitX())}}},
      {"bottom", {{"faces", r.regions.bottom.size()}, {"area_mm2", bottom_area}, {"area_fraction", bottom_area / total_area}, {"direction", vec(-Vec3::UnitX())}}},
      {"side", {{"faces", r.working.num_faces() - static_cast<int>(r.regions.top.size() + r.regions.bottom.size())}, {"area_mm2", side_area}, {"area_fraction", side_area / total_area}}},
  };
  ordered_json timings = ordered_json::object();
  double total_time = 0.0;
  for (const auto& [name, seconds] : r.timings) {
    timings[name] = seconds;
    total_time += seconds;
  }
  timings["total"] = total_time;
  doc["timings_s"] = timings;
  doc["options"] = {
      {"repair", o.validation.repair},
      {"largest_component", o.validation.largest_component},
      {"smooth_iterations", o.prefilter.smooth_iterations},
      {"taubin_lambda", o.prefilter.lambda},
      {"taubin_mu", o.prefilter.mu},
      {"remesh_edge_mm", o.prefilter.remesh_edge},
      {"axis_candidates", o.axis.candidates},
      {"axis_coarse_stride", o.axis.coarse_stride},
      {"axis_refine_seeds", o.axis.refine_seeds},
      {"axis_refine_radius", o.axis.refine_radius},
      {"end_min_angle_deg", o.axis.end_min_angle_deg},
      {"visibility_min_angle_deg", o.axis.visibility.min_angle_deg},
      {"visibility_corner_samples", o.axis.visibility.corner_samples},
      {"stock_diameter_mm", o.stock.diameter},
      {"stock_length_mm", o.stock.length},
      {"stock_margin_mm", o.stock.margin},
      {"scale_mode", scale_mode_name(o.scale.mode)},
      {"model_length_mm", o.scale.mode == ScaleMode::model_length ? ordered_json(o.scale.model_length) : ordered_json(nullptr)},
      {"segment_only", o.segment_only},
  };
  return doc.dump(2);
}

}  // namespace rotomill
