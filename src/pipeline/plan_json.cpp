// SPDX-License-Identifier: GPL-3.0-or-later
// plan.json: the machine-readable plan (schema in docs/plan-json.md).
#include "rotomill/pipeline.h"

#include "pipeline/programs.h"
#include "pipeline/steps_output.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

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
          {"bottom_faces", c.bottom_faces},
          {"unseen_area", c.unseen_area < 0 ? ordered_json(nullptr) : ordered_json(c.unseen_area)},
          {"unseen_fraction", c.unseen_area < 0 ? ordered_json(nullptr) : ordered_json(c.unseen_area / total_area)},
          {"adjusted_score", c.adjusted_score < 0 ? ordered_json(nullptr) : ordered_json(c.adjusted_score)},
          {"adjusted_score_fraction", c.adjusted_score < 0 ? ordered_json(nullptr) : ordered_json(c.adjusted_score / total_area)}};
}

const char* kind_name(ChartKind kind) {
  switch (kind) {
    case ChartKind::top: return "top";
    case ChartKind::bottom: return "bottom";
    case ChartKind::side: return "side";
  }
  return "?";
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
  doc["working_mesh"] = {{"vertices", r.working.num_vertices()},
                         {"faces", r.working.num_faces()},
                         {"simplified", r.planning_simplified},
                         {"remeshed", r.planning_remeshed},
                         {"simplification_error_mm", r.planning_error * r.placement.scale},
                         {"max_faces", o.prefilter.max_faces}};
  doc["warnings"] = r.warnings;
  doc["transform"] = matrix_rows(r.placement.transform);
  if (!o.stock_file.empty())
    doc["stock_mesh"] = {{"file", o.stock_file.string()}, {"transform", matrix_rows(o.stock_transform)}};
  doc["stock"] = {{"shape", o.stock_file.empty() ? "cylinder" : "mesh"},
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
  const int side_count = o.segmentation.side_directions;
  ordered_json directions = ordered_json::array();
  const std::vector<Vec3> label_dirs = label_directions(side_count);
  for (int l = 0; l < static_cast<int>(label_dirs.size()); ++l) {
    const double angle = label_angle_deg(l, side_count);
    directions.push_back({{"label", l},
                          {"kind", kind_name(chart_kind(l, side_count))},
                          {"direction", vec(label_dirs[l])},
                          {"a_deg", std::isnan(angle) ? ordered_json(nullptr) : ordered_json(angle)}});
  }
  doc["directions"] = directions;
  doc["regions"] = {
      {"top", {{"faces", r.regions.top.size()}, {"area_mm2", top_area}, {"area_fraction", top_area / total_area}, {"direction", vec(Vec3::UnitX())}}},
      {"bottom", {{"faces", r.regions.bottom.size()}, {"area_mm2", bottom_area}, {"area_fraction", bottom_area / total_area}, {"direction", vec(-Vec3::UnitX())}}},
      {"side", {{"faces", r.working.num_faces() - static_cast<int>(r.regions.top.size() + r.regions.bottom.size())}, {"area_mm2", side_area}, {"area_fraction", side_area / total_area}}},
  };
  const Segmentation& seg = r.segmentation;
  doc["saliency"] = {{"automatic", o.auto_saliency},
                     {"user_file", o.user_saliency.empty() ? ordered_json(nullptr) : ordered_json(o.user_saliency.string())},
                     {"surface_mean", r.surface_mean_saliency},
                     {"boundary_mean", r.boundary_mean_saliency},
                     {"min", r.face_saliency.empty() ? 0.0 : *std::min_element(r.face_saliency.begin(), r.face_saliency.end())},
                     {"max", r.face_saliency.empty() ? 0.0 : *std::max_element(r.face_saliency.begin(), r.face_saliency.end())}};
  doc["segmentation"] = {{"side_directions", side_count},
                         {"usable_labels", seg.usable_labels.size()},
                         {"energy", seg.energy},
                         {"data_energy", seg.data_energy},
                         {"smoothness_energy", seg.smoothness_energy},
                         {"initial_energy", seg.initial_energy},
                         {"cycles", seg.cycles},
                         {"cycle_energy", seg.cycle_energy},
                         {"expansions", seg.expansions},
                         {"resolved_expansions", seg.resolved_expansions},
                         {"unseen_faces", seg.unseen_faces.size()},
                         {"unseen_area_mm2", seg.unseen_area},
                         {"unseen_area_fraction", seg.total_area > 0 ? seg.unseen_area / seg.total_area : 0.0}};
  doc["chart_cleanup"] = {{"min_chart_area_fraction", o.charts.min_chart_area},
                          {"threshold_area_mm2", r.cleanup.threshold_area},
                          {"charts_before", r.cleanup.charts_before},
                          {"charts_after", r.cleanup.charts_after},
                          {"removed_charts", r.cleanup.removed_charts},
                          {"reassigned_faces", r.cleanup.reassigned_faces},
                          {"lost_visibility_faces", r.cleanup.lost_visibility_faces},
                          {"lost_visibility_area_mm2", r.cleanup.lost_visibility_area},
                          {"kept_small_charts", r.cleanup.kept_small_charts},

                          {"redirect_merges", o.charts.redirect_merges},
                          {"merge_max_turn_deg", o.charts.merge_max_turn_deg},
                          {"redirected_merges", r.cleanup.redirected_merges},
                          {"redirected_hidden_gain_mm2", r.cleanup.redirected_hidden_gain}};
  doc["chart_rescue"] = {{"min_rescue_area_fraction", o.charts.min_rescue_area},
                         {"rescued_faces", r.rescue.faces},
                         {"rescued_area_mm2", r.rescue.area},
                         {"rescue_charts", r.rescue.charts.size()},
                         {"new_labels", r.rescue.new_labels},
                         {"on_final_geometry",
                          {{"rescued_faces", r.final_rescue.faces},
                           {"rescued_area_mm2", r.final_rescue.area},
                           {"rescue_charts", r.final_rescue.charts.size()},
                           {"new_labels", r.final_rescue.new_labels}}}};
  doc["chart_reaim"] = {{"enabled", o.reaim_charts},
                        {"max_turn_deg", o.reaim_max_turn_deg},
                        {"reaimed_charts", r.reaim.reaimed_charts},
                        {"hidden_area_before_mm2", r.reaim.hidden_before},
                        {"hidden_area_after_mm2", r.reaim.hidden_after}};
  const BoundarySmoothingStats& bs = r.charted.stats;
  doc["boundary_smoothing"] = {{"enabled", o.smooth_boundaries},
                               {"boundary_length_before_mm", bs.boundary_length_before},
                               {"boundary_length_after_mm", bs.boundary_length_after},
                               {"faces_split", bs.faces_split},
                               {"faces_relabelled", bs.faces_relabelled},
                               {"vertices_added", bs.vertices_added},
                               {"min_angle_new_deg", bs.min_angle_new_deg},
                               {"fell_back", bs.fell_back},
                               {"pieces_kept_on_their_face_label", r.boundary_pieces_kept},
                               {"fragments_merged", r.fragments_merged}};
  ordered_json charts = ordered_json::array();
  double hidden_total = 0.0;
  int rescue_count = 0;
  for (const Chart& c : r.charts) {
    const double hidden = c.id < static_cast<int>(r.chart_hidden_area.size()) ? r.chart_hidden_area[c.id] : 0.0;
    const double in_floor =
        c.id < static_cast<int>(r.hidden_floor.chart_hidden_in_floor.size()) ? r.hidden_floor.chart_hidden_in_floor[c.id] : 0.0;
    hidden_total += hidden;
    const double angle = label_angle_deg(c.label, side_count);
    // After the clean-up, the rescue and the fragment merge, a side chart below the threshold
    // with a side neighbour is a rescue chart (one with none is a kept_small_charts one).
    const bool rescue = o.charts.min_rescue_area > 0.0 && c.kind == ChartKind::side && c.area < r.cleanup.threshold_area &&
                        std::any_of(c.neighbors.begin(), c.neighbors.end(),
                                    [&](int n) { return r.charts[n].kind == ChartKind::side; });
    rescue_count += rescue ? 1 : 0;
    charts.push_back({{"id", c.id},
                      {"label", c.label},
                      {"kind", kind_name(c.kind)},
                      {"a_deg", std::isnan(angle) ? ordered_json(nullptr) : ordered_json(angle)},
                      {"area_mm2", c.area},
                      {"faces", c.faces.size()},
                      {"hidden_area_mm2", hidden},
                      {"hidden_in_floor_mm2", in_floor},
                      {"rescue", rescue}});
  }
  doc["charts"] = charts;
  const double final_area = surface_area(r.restored);
  doc["charts_summary"] = {{"count", r.charts.size()},
                           {"rescue_charts", rescue_count},
                           {"segmented_faces", r.charted.mesh.num_faces()},
                           {"hidden_area_mm2", hidden_total},
                           {"hidden_area_fraction", final_area > 0 ? hidden_total / final_area : 0.0},
                           // the floor: what no direction a chart may take sees at all (issue 18)
                           {"floor_area_mm2", r.hidden_floor.area},
                           {"floor_area_fraction", final_area > 0 ? r.hidden_floor.area / final_area : 0.0},
                           {"hidden_outside_floor_mm2", std::max(0.0, hidden_total - r.hidden_floor.area)},
                           {"hidden_outside_floor_fraction",
                            final_area > 0 ? std::max(0.0, hidden_total - r.hidden_floor.area) / final_area : 0.0}};
  const double diagonal = bounding_box(r.model).diagonal();
  auto distance_json = [&](const SurfaceDistance& d) {
    return ordered_json{{"hausdorff_mm", d.hausdorff},
                        {"hausdorff_fraction", d.hausdorff / diagonal},
                        {"mean_mm", d.mean},
                        {"mean_fraction", d.mean / diagonal}};
  };
  double restored_area = surface_area(r.restored);
  doc["details"] = {{"enabled", o.recover_details},
                    {"min_draft_angle_deg", o.details.min_draft_angle_deg},
                    {"smoothed_vs_model", distance_json(r.smoothed_distance)},
                    {"restored_vs_model", distance_json(r.restored_distance)},
                    {"violating_faces_before", r.details.violating_faces_before},
                    {"violating_faces", r.details.violating_faces},
                    {"violating_area_mm2", r.details.violating_area},
                    {"violating_area_fraction", restored_area > 0 ? r.details.violating_area / restored_area : 0.0},
                    {"constrained_faces", r.details.constrained_faces},
                    {"fallback_vertices", r.details.fallback_vertices},
                    {"iterations", r.details.iterations},
                    {"untangled_vertices", r.details.untangled_vertices}};
  if (r.fabricated) {
    doc["fabrication"] = pipeline_internal::fabrication_json(r.fabrication, r.fabrication_options);
    doc["fabrication"]["wall_angle_needed_deg"] = r.wall_angle_needed_deg;
    doc["fabrication"]["wall_angle_from_tools"] = o.wall_angle_from_tools;
    doc["steps"] = pipeline_internal::steps_json(r.fabrication);
    if (!r.programs.empty()) {
      const ordered_json programs = pipeline_internal::programs_json(r.programs, o);
      for (const auto& [key, value] : programs.items()) doc[key] = value;
    }
  }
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
      {"axis_rerank", o.axis.visibility_rerank},
      {"axis_rerank_side_directions", o.axis.rerank_side_directions},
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
      {"auto_saliency", o.auto_saliency},
      {"saliency_file", o.user_saliency.empty() ? ordered_json(nullptr) : ordered_json(o.user_saliency.string())},
      {"side_directions", o.segmentation.side_directions},
      {"compactness", o.segmentation.compactness},
      {"saliency_factor", o.segmentation.saliency_factor},
      {"max_cycles", o.segmentation.max_cycles},
      {"cycle_tolerance", o.segmentation.cycle_tolerance},
      {"min_chart_area_fraction", o.charts.min_chart_area},
      {"boundary_smoothing", o.smooth_boundaries},
      {"detail_recovery", o.recover_details},
      {"min_draft_angle_deg", o.details.min_draft_angle_deg},
      {"boundary_smoothing_iterations", o.boundary.iterations},
      {"segment_only", o.segment_only},
  };
  return doc.dump(2);
}

}  // namespace rotomill
