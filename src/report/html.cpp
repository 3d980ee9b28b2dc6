// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": the page. The tables are HTML written here, so that they read without
// JavaScript; the 3D views are built by report.js from the JSON block.
#include "report/html.h"

#include "report/display_mesh.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <sstream>

namespace rotomill::report_assets {
extern const std::string_view three_js, orbit_controls_js, three_copyright, report_js, report_css;
}

namespace rotomill::report_internal {
namespace {

using json = nlohmann::ordered_json;

std::string esc(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A plan.json value as the tables show it: numbers to `digits` decimals, null as a dash.
std::string show(const json& v, int digits = 2) {
  if (v.is_null()) return "–";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number()) {
    const double x = v.get<double>();
    char buffer[64];
    // Very small or large values keep their significant digits.
    if (x != 0.0 && (std::abs(x) < std::pow(10.0, -digits) || std::abs(x) >= 1e9))
      std::snprintf(buffer, sizeof buffer, "%.3g", x);
    else
      std::snprintf(buffer, sizeof buffer, "%.*f", digits, x);
    return buffer;
  }
  if (v.is_string()) return esc(v.get<std::string>());
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + show(v[i], std::max(digits, 3));
    return out + "]";
  }
  return esc(v.dump());
}

const json& at(const json& j, const char* key) {
  static const json null_value;
  return j.is_object() && j.contains(key) ? j[key] : null_value;
}

class Tables {
 public:
  void section(const std::string& id, const std::string& title) {
    close();
    out_ << "<section id=\"table-" << id << "\"><h2>" << esc(title) << "</h2>\n";
    open_ = true;
  }
  void head(const std::vector<std::string>& cells) {
    out_ << "<table><thead><tr>";
    for (const auto& c : cells) out_ << "<th>" << c << "</th>";
    out_ << "</tr></thead><tbody>\n";
    in_table_ = true;
  }
  void row(const std::vector<std::string>& cells, const std::string& attributes = "") {
    if (!in_table_) head({});
    out_ << "<tr" << attributes << ">";
    for (std::size_t i = 0; i < cells.size(); ++i) out_ << "<td" << (i + 1 == cells.size() && cells[i].size() > 40 ? " class=\"text\"" : "") << ">" << cells[i] << "</td>";
    out_ << "</tr>\n";
  }
  void end_table() {
    if (in_table_) out_ << "</tbody></table>\n";
    in_table_ = false;
  }
  // Every scalar of an object, one row each, keys as written in the file (nested keys joined by '.').
  void key_values(const json& object, const std::string& prefix = "", int digits = 3) {
    if (!object.is_object()) return;
    for (const auto& [key, value] : object.items()) {
      if (value.is_object()) {
        key_values(value, prefix + key + ".", digits);
      } else if (!value.is_array() || value.size() <= 4) {
        row({esc(prefix + key), show(value, digits)});
      }
    }
  }
  void note(const std::string& text) {
    end_table();
    out_ << "<p class=\"note\">" << text << "</p>\n";
  }
  std::string str() {
    close();
    return out_.str();
  }

 private:
  void close() {
    end_table();
    if (open_) out_ << "</section>\n";
    open_ = false;
  }
  std::ostringstream out_;
  bool open_ = false, in_table_ = false;
};

std::string tables_html(const ReportPlan& r, const std::vector<std::string>& images) {
  const json& p = r.plan;
  Tables t;

  t.section("summary", "Plan");
  t.head({"", ""});
  t.row({"input", show(at(at(p, "input"), "path")) + " (" + show(at(at(p, "input"), "vertices")) + " vertices, " +
                      show(at(at(p, "input"), "faces")) + " faces)"});
  t.key_values(at(p, "model"), "model.");
  const json& stock = at(p, "stock");
  t.row({"stock", show(at(stock, "shape")) + " " + show(at(stock, "diameter"), 1) + " × " + show(at(stock, "length"), 1) +
                      " mm, margin " + show(at(stock, "margin"), 1) + " mm, axis " + show(at(stock, "axis"))});
  t.row({"charts", show(at(at(p, "charts_summary"), "count"))});
  t.row({"steps", std::to_string(at(p, "steps").is_array() ? at(p, "steps").size() : 0)});
  if (at(p, "programs").is_array()) t.row({"programs", std::to_string(at(p, "programs").size())});

  t.section("axis", "Rotation axis and fit");
  t.head({"", ""});
  const json& axis = at(p, "axis");
  t.row({"axis (input frame)", show(at(axis, "direction_input"))});
  t.row({"candidates scored", show(at(axis, "evaluated")) + " of " + show(at(axis, "candidates"))});
  t.key_values(at(axis, "best"), "best.", 4);
  t.key_values(at(p, "fit"), "fit.");
  t.key_values(at(p, "regions"), "regions.");
  t.end_table();
  if (at(axis, "top_candidates").is_array()) {
    t.head({"#", "direction (input)", "score fraction", "top", "bottom", "side", "unseen fraction", "adjusted fraction"});
    int k = 1;
    for (const json& c : at(axis, "top_candidates"))
      t.row({std::to_string(k++), show(at(c, "direction")), show(at(c, "score_fraction"), 4), show(at(c, "top"), 1),
             show(at(c, "bottom"), 1), show(at(c, "side"), 1), show(at(c, "unseen_fraction"), 4),
             show(at(c, "adjusted_score_fraction"), 4)});
  }

  t.section("charts", "Charts");
  std::map<int, Rgb> colour;
  for (std::size_t f = 0; f < r.segmentation.chart.size(); ++f) colour.emplace(r.segmentation.chart[f], r.segmentation.colors[f]);
  t.head({"", "chart", "kind", "label", "A (deg)", "faces", "area (mm²)", "hidden area (mm²)"});
  for (const json& c : at(p, "charts")) {
    const int id = at(c, "id").get<int>();
    char swatch[96] = "";
    if (colour.count(id))
      std::snprintf(swatch, sizeof swatch, "<span class=\"swatch\" style=\"background:rgb(%d,%d,%d)\"></span>", colour[id][0],
                    colour[id][1], colour[id][2]);
    t.row({swatch, std::to_string(id), show(at(c, "kind")), show(at(c, "label")), show(at(c, "a_deg"), 1), show(at(c, "faces")),
           show(at(c, "area_mm2"), 1), show(at(c, "hidden_area_mm2"), 3)});
  }
  t.end_table();
  t.head({"", ""});
  t.key_values(at(p, "charts_summary"));
  t.key_values(at(p, "saliency"), "saliency.");
  t.key_values(at(p, "segmentation"), "segmentation.");

  if (at(p, "steps").is_array()) {
    t.section("steps", "Steps and their files");
    t.head({"#", "kind", "A (deg)", "charts", "removed (mm³)", "own area (mm²)", "other directions' area (mm²)", "stock", "target"});
    for (const json& s : at(p, "steps"))
      t.row({show(at(s, "index")), show(at(s, "kind")), at(s, "kind") == "side" ? show(at(s, "a_deg"), 1) : "–", show(at(s, "charts")),
             show(at(s, "volume_removed_mm3"), 0), show(at(s, "own_area_mm2"), 1), show(at(s, "wrong_direction_area_mm2"), 2),
             show(at(s, "stock")), show(at(s, "target"))});
    t.end_table();
    t.head({"#", "set-up"});
    for (const json& s : at(p, "steps")) t.row({show(at(s, "index")), show(at(s, "setup"))});
  }

  if (at(p, "programs").is_array()) {
    t.section("programs", "Programs");
    t.head({"program", "files", "tools", "cut (mm)", "rapid (mm)", "estimated (min)", "unreached (mm²)", "unreached (mm³)"});
    for (const json& g : at(p, "programs")) {
      std::string files;
      for (const auto& [post, file] : at(g, "files").items()) files += (files.empty() ? "" : "<br>") + esc(post) + ": " + show(file);
      const json& seconds = at(g, "estimated_s");
      t.row({show(at(g, "name")), files, show(at(g, "tools")), show(at(g, "cut_length_mm"), 0), show(at(g, "rapid_length_mm"), 0),
             seconds.is_number() ? show(json(seconds.get<double>() / 60.0), 1) : "–", show(at(g, "unreached_area_mm2"), 2),
             show(at(g, "unreached_volume_mm3"), 2)});
    }
  }
  if (at(p, "tools").is_object() || at(p, "machine").is_object()) {
    t.section("tools", "Machine and tools");
    t.head({"", ""});
    t.key_values(at(p, "machine"), "machine.");
    t.key_values(at(p, "tools"), "");
  }

  t.section("left", "What is left on the part");
  t.head({"", ""});
  const json& fab = at(p, "fabrication");
  for (const char* key : {"waste_volume_mm3", "waste_volume_fraction", "waste_max_thickness_mm", "unmilled_area_mm2",
                          "unmilled_area_fraction", "wrong_direction_area_mm2", "wrong_direction_area_fraction",
                          "model_volume_mm3", "final_volume_mm3"})
    if (fab.is_object() && fab.contains(key)) t.row({std::string("fabrication.") + key, show(fab[key], 4)});
  t.key_values(at(p, "details"), "details.");
  if (r.verify) {
    t.end_table();
    t.note("After <code>rotomill verify</code> (verify.json):");
    t.head({"", ""});
    for (const auto& [key, value] : r.verify->items())
      if (key != "timings_s" && key != "format" && key != "version") {
        if (value.is_object()) t.key_values(value, key + ".", 4);
        else if (!value.is_array()) t.row({esc(key), show(value, 4)});
      }
  }
  if (r.verify && at(*r.verify, "steps").is_array()) {
    t.end_table();
    t.note("Per step in the simulation (verify.json <code>steps</code>): what it removed and where the holder or an end zone met material.");
    t.head({"#", "kind", "removed (mm³)", "holder collisions", "holder area (mm²)", "holder depth (mm)", "end zone (mm³)"});
    for (const json& s : at(*r.verify, "steps"))
      t.row({show(at(s, "index")), show(at(s, "kind")), show(at(s, "removed_mm3"), 0), show(at(s, "holder_collision_positions")),
             show(at(s, "holder_collision_area_mm2"), 1), show(at(s, "holder_max_depth_mm"), 2), show(at(s, "end_zone_removed_mm3"), 1)});
  }
  if (r.verify_gcode) {
    t.end_table();
    t.note("After <code>rotomill verify --gcode</code> (verify_gcode.json):");
    t.head({"", ""});
    for (const auto& [key, value] : r.verify_gcode->items())
      if (key != "timings_s" && key != "format" && key != "version" && !value.is_array()) {
        if (value.is_object()) t.key_values(value, key + ".", 4);
        else t.row({esc(key), show(value, 4)});
      }
  }

  t.section("timings", "Timings (s)");
  t.head({"stage", "seconds"});
  for (const auto& [stage, seconds] : at(p, "timings_s").items()) t.row({esc(stage), show(seconds, 3)});
  for (const auto& [stage, seconds] : at(fab, "timings_s").items()) t.row({"fabrication: " + esc(stage), show(seconds, 3)});
  if (r.verify)
    for (const auto& [stage, seconds] : at(*r.verify, "timings_s").items()) t.row({"verify: " + esc(stage), show(seconds, 3)});

  t.section("warnings", "Warnings");
  std::vector<std::string> lines;
  for (const json& w : at(p, "warnings")) lines.push_back(show(w));
  if (r.verify)
    for (const json& w : at(*r.verify, "problems")) lines.push_back("verify: " + show(w));
  for (const std::string& n : r.notes) lines.push_back("report: " + esc(n));
  if (lines.empty()) t.note("none");
  t.head({"", "warning"});
  for (std::size_t i = 0; i < lines.size(); ++i) t.row({std::to_string(i + 1), lines[i]});

  t.section("pictures", "Pictures");
  t.head({"file"});
  for (const std::string& name : images) t.row({"<a href=\"images/" + esc(name) + "\">images/" + esc(name) + "</a>"});
  return t.str();
}

// The display meshes and documents for report.js.
json page_data(const ReportPlan& r, const ReportOptions& o) {
  json d = json::object();
  d["plan"] = r.plan;
  d["verify"] = r.verify ? *r.verify : json(nullptr);
  d["notes"] = r.notes;
  const SegmentedModel& seg = r.segmentation;
  std::map<int, Rgb> colour;
  for (std::size_t f = 0; f < seg.chart.size(); ++f) colour.emplace(seg.chart[f], seg.colors[f]);
  d["chart_colors"] = json::array();
  for (const auto& [chart, rgb] : colour) d["chart_colors"].push_back({{"chart", chart}, {"rgb", {rgb[0], rgb[1], rgb[2]}}});

  // The independent simplifications run side by side; each is deterministic.
  DisplayMesh seg_display;
  std::vector<DisplayMesh> targets(r.steps.size()), stocks(r.steps.size());
  std::optional<DisplayMesh> deviation;
  std::vector<std::function<void()>> work;
  work.push_back([&] { seg_display = simplify_for_display(seg.mesh, seg.chart, o.model_faces); });
  // A step's stock is an earlier step's target in another frame: drawn from it, not stored twice.
  std::vector<int> stock_from(r.steps.size(), -1);
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    work.push_back([&, i] { targets[i] = simplify_for_display(r.steps[i].target, {}, o.step_faces); });
    stock_from[i] = r.steps[i].stock_from;
    if (!r.steps[i].stock.empty()) work.push_back([&, i] { stocks[i] = simplify_for_display(r.steps[i].stock, {}, o.step_faces); });
  }
  if (r.deviation) work.push_back([&] { deviation = simplify_for_display(r.deviation->mesh, {}, o.model_faces); });
  tbb::parallel_for(std::size_t{0}, work.size(), [&](std::size_t k) { work[k](); });

  json segmentation = {{"mesh", mesh_json(seg_display.positions, seg_display.faces)},
                       {"chart", uint16_base64(seg_display.vertex_group)}};
  if (!seg.saliency.empty())
    segmentation["saliency"] = bytes_base64(vertex_values_from_faces(seg.mesh, seg.chart, seg.saliency, seg_display), 0.0, 1.0);
  else
    segmentation["saliency"] = nullptr;
  d["segmentation"] = std::move(segmentation);

  d["steps"] = json::array();
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const StepMeshes& s = r.steps[i];
    json step = {{"index", s.index}, {"name", s.name}, {"kind", s.kind}};
    json rows = json::array();
    for (int a = 0; a < 4; ++a) rows.push_back({s.machine_to_step(a, 0), s.machine_to_step(a, 1), s.machine_to_step(a, 2), s.machine_to_step(a, 3)});
    step["transform"] = rows;
    step["target"] = mesh_json(targets[i].positions, targets[i].faces);
    if (stock_from[i] >= 0) {
      const Mat4 m = s.machine_to_step * r.steps[stock_from[i]].machine_to_step.inverse();
      json mr = json::array();
      for (int a = 0; a < 4; ++a) mr.push_back({m(a, 0), m(a, 1), m(a, 2), m(a, 3)});
      step["stock"] = {{"target_of", stock_from[i]}, {"matrix", mr}};
    } else if (!s.stock.empty()) {
      step["stock"] = mesh_json(stocks[i].positions, stocks[i].faces);
    } else {
      step["stock"] = nullptr;
    }
    d["steps"].push_back(std::move(step));
  }

  if (r.deviation && deviation) {
    std::vector<double> values(deviation->positions.size());
    for (std::size_t v = 0; v < values.size(); ++v) values[v] = r.deviation->deviation[deviation->vertex_source[v]];
    d["deviation"] = {{"file", r.deviation->file.filename().string()},
                      {"mesh", mesh_json(deviation->positions, deviation->faces)},
                      {"values", float32_base64(values)}};
  } else {
    d["deviation"] = nullptr;
  }

  if (!r.model.empty())
    d["brush"] = {{"points", mesh_json(r.model.vertices, {})}};
  else
    d["brush"] = nullptr;

  // Tool paths, every k-th point of each run (and its last) when there are more than the budget.
  std::size_t total = 0;
  for (const StepPaths& sp : r.paths) total += sp.points;
  const std::size_t stride = o.path_points > 0 && total > static_cast<std::size_t>(o.path_points)
                                 ? (total + o.path_points - 1) / o.path_points : 1;
  d["paths"] = json::array();
  std::map<std::string, int> program_index;
  for (const StepPaths& sp : r.paths) {
    if (sp.cuts.empty()) continue;
    std::vector<Vec3> points;
    std::vector<std::uint32_t> runs;
    for (const auto& run : sp.cuts) {
      const std::size_t before = points.size();
      for (std::size_t k = 0; k < run.size(); k += stride) points.push_back(run[k]);
      if ((run.size() - 1) % stride != 0) points.push_back(run.back());
      runs.push_back(static_cast<std::uint32_t>(points.size() - before));
    }
    const int index = program_index.emplace(sp.program, static_cast<int>(program_index.size())).first->second;
    d["paths"].push_back({{"program", sp.program}, {"program_index", index}, {"name", sp.step}, {"step", sp.step_index},
                          {"points", mesh_json(points, {})}, {"runs", uint32_base64(runs)}});
  }
  return d;
}

// Text inside <script>: "</" would end the element early; "<\/" reads the same in JSON and JS.
std::string script_safe(std::string text) {
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

}  // namespace

std::string build_page(const ReportPlan& r, const ReportOptions& options, const std::vector<std::string>& images) {
  const json& p = r.plan;
  const std::string input = at(at(p, "input"), "path").is_string() ? at(at(p, "input"), "path").get<std::string>() : "?";
  const std::string name = std::filesystem::path(input).filename().string();
  const std::size_t steps = at(p, "steps").is_array() ? at(p, "steps").size() : 0;
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       // Nothing may be fetched: the page works offline, and a test would see any request blocked.
       << "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
          "style-src 'unsafe-inline'; img-src data: blob:\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       << "<meta name=\"generator\" content=\"RotoMill report\">\n"
       << "<title>RotoMill report: " << esc(name) << "</title>\n<style>\n"
       << report_assets::report_css << "</style>\n"
       << "<script>window.rotomill_status={errors:[],first_frame_ms:null};"
          "addEventListener('error',function(e){window.rotomill_status.errors.push(String(e.message));});"
          "document.addEventListener('securitypolicyviolation',function(e){window.rotomill_status.errors.push("
          "'blocked '+e.violatedDirective+' '+e.blockedURI);});</script>\n"
       << "</head><body>\n<header><h1>RotoMill plan of " << esc(name) << "</h1><p>"
       << show(at(at(p, "charts_summary"), "count")) << " charts, " << steps << " steps; axis "
       << show(at(at(p, "axis"), "direction_input")) << " (input frame); scale " << show(at(at(p, "fit"), "scale"), 4)
       << "; stock left on the part " << show(at(at(p, "fabrication"), "waste_volume_mm3"), 1) << " mm³</p></header>\n"
       << R"html(<div id="app"><div id="stage"><div id="modes">
<button data-mode="charts">Charts</button><button data-mode="saliency">Saliency</button><button data-mode="steps">Steps</button><button data-mode="deviation">Deviation</button><button data-mode="paint">Paint saliency</button>
<span class="views"><button id="view-front">Front</button><button id="view-top">Top</button><button id="view-end">End</button></span></div>
<div id="viewer"></div></div>
<aside id="side">
<div class="panel" data-mode="charts"><h2>Charts</h2>
<table id="legend"><thead><tr><th></th><th>chart</th><th>direction</th><th>area mm²</th><th>hidden mm²</th></tr></thead><tbody></tbody></table>
<p class="note">Each chart is milled from its direction: A is the rotary angle that turns it to the tool (+Z); top is milled from +X, bottom from −X. The black rod is the rotary axis X, its cone at +X. Click a row to show that chart alone.</p></div>
<div class="panel" data-mode="saliency"><h2>Saliency</h2>
<div class="ramp" style="background:linear-gradient(to right,rgb(46,51,128),rgb(38,140,158),rgb(242,217,64),rgb(217,38,26))"></div>
<div id="deviation-labels-s" style="display:flex;justify-content:space-between;font-size:12px"><span>0</span><span>0.5</span><span>1</span></div>
<p>The per-face saliency the graph cut used (paper eq. 5): boundaries cost more where it is high. )html"
       << "Surface mean " << show(at(at(p, "saliency"), "surface_mean"), 3) << ", along the chart boundaries "
       << show(at(at(p, "saliency"), "boundary_mean"), 3) << "; range " << show(at(at(p, "saliency"), "min"), 3) << " to "
       << show(at(at(p, "saliency"), "max"), 3) << R"html(.</p></div>
<div class="panel" data-mode="steps"><h2>Steps</h2>
<input type="range" id="step-slider" min="0" max="0" step="1" value="0" aria-label="step">
<div id="step-caption"></div>
<label><input type="checkbox" id="show-stock" checked> stock (translucent)</label> <label><input type="checkbox" id="show-paths" checked> tool paths</label> <label><input type="checkbox" id="show-collisions" checked> holder collisions (verify)</label>
<table id="step-list"><thead><tr><th>#</th><th>kind</th><th>A°</th><th>removed mm³</th><th>other dirs mm²</th></tr></thead><tbody></tbody></table>
<p class="note">Each step in its own frame, as on the machine at its A angle: the tool (red arrow) comes from +Z. Wood: the target; grey: the stock it is cut from.</p></div>
<div class="panel" data-mode="deviation"><h2>Deviation</h2>
<div id="deviation-bar"></div><div id="deviation-labels"></div>
<p class="note">The simulated part against the model (verify): red where material is left, blue where the tool cut into the model.</p>
<div id="deviation-stats"></div></div>
<div class="panel" data-mode="paint"><h2>Paint saliency</h2>
<p>Drag on the model to mark what must not be crossed by a chart boundary (a face, a signature); drag off the model to turn it. Export writes a file for <code>rotomill plan MESH --saliency saliency.txt</code>.</p>
<label>radius (mm) <input type="range" id="brush-radius" min="0.5" max="20" step="0.1" value="4"></label><br>
<label><input type="checkbox" id="brush-erase"> erase</label>
<p><button id="brush-export">Export saliency.txt</button> <button id="brush-clear">Clear</button></p>
<p id="brush-status" class="note"></p><textarea id="saliency-export" readonly></textarea></div>
</aside></div>
<main id="tables">
)html" << tables_html(r, images)
       << "</main>\n<footer>Written by RotoMill from the plan's files (plan.json, segmentation.ply, steps/, verify.json). "
          "<span id=\"first-frame\"></span>. The 3D views use three.js r111 (MIT licence, reproduced in this page's source).</footer>\n"
       << "<pre id=\"selftest\" hidden></pre>\n"
       << "<script type=\"application/json\" id=\"rotomill-data\">" << script_safe(page_data(r, options).dump()) << "</script>\n"
       << "<script>\n" << report_assets::three_js << "\n</script>\n"
       << "<script>\n" << report_assets::orbit_controls_js << "\n</script>\n"
       << "<script>\n" << report_assets::report_js << "\n</script>\n"
       << "<script type=\"text/plain\" id=\"three-license\">\n" << script_safe(std::string(report_assets::three_copyright))
       << "</script>\n</body></html>\n";
  return html.str();
}

}  // namespace rotomill::report_internal
