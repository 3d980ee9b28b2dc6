// SPDX-License-Identifier: GPL-3.0-or-later
// Tests of the report module (report.h): the pictures, the page's contents, bad input, and the
// page opened in a real browser (headless Chromium, skipped only when it is not installed).
#include "report/plan_files.h"
#include "report/png.h"
#include "rotomill/fabrication.h"
#include "rotomill/post.h"
#include "rotomill/io.h"
#include "support/cli.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace rotomill;
using rotomill::report_internal::decode_png;
using rotomill::report_internal::Image;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using Outcome = rotomill::test::CommandRun;
using rotomill::test::run_cli;
using rotomill::test::read_text;
using rotomill::test::run_command;
// The line of stderr that carries the error.
std::string error_line(const std::string& err) {
  const auto pos = err.find("error:");
  return pos == std::string::npos ? std::string() : err.substr(pos, err.find('\n', pos) - pos);
}

const std::string quick = " -q --axis-candidates 64 --smooth-iterations 20 --fabrication-grid 1 --no-gcode";

// One verified plan of the bundled kitten shared by the tests of this program (ctest runs each
// test in its own process): made once per build of the rotomill program, in a directory named by
// its modification time, and moved into place whole so that concurrent tests never see half.
fs::path shared_plan() {
  struct stat info {};
  stat(ROTOMILL_CLI_PATH, &info);
  const fs::path dir = fs::temp_directory_path() / ("rotomill-report-test-" + std::to_string(info.st_mtime) + "-" +
                                                    std::to_string(info.st_size));
  if (fs::exists(dir / "report.html")) return dir;
  const fs::path tmp = rotomill::test::fresh_temp_dir("report-plan");
  const Outcome r = run_cli("plan " + rotomill::test::bundled_kitten().string() + " -o " + (tmp / "plan").string() + quick +
                             " --verify",
                         tmp);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::error_code ec;
  fs::rename(tmp / "plan", dir, ec);  // another test may have won the race: its plan is as good
  return dir;
}

json plan_json(const fs::path& dir) { return json::parse(read_text(dir / "plan.json")); }

// Background of the pictures (images.cpp) and of the page's viewer (report.js).
constexpr int picture_background[3] = {250, 250, 248};
constexpr int viewer_background[3] = {247, 247, 245};

double fraction_unlike(const Image& image, const int background[3], int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = image.width;
  if (y1 < 0) y1 = image.height;
  long unlike = 0, all = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x, ++all) {
      const std::uint8_t* p = &image.rgb[3 * (static_cast<std::size_t>(y) * image.width + x)];
      if (std::abs(p[0] - background[0]) + std::abs(p[1] - background[1]) + std::abs(p[2] - background[2]) > 24) ++unlike;
    }
  return all > 0 ? static_cast<double>(unlike) / all : 0.0;
}

// Pixels that are `color` lit by some intensity in [0.3, 1] (flat shading scales the colour).
long pixels_of_color(const Image& image, const Rgb& color) {
  const double cc = color[0] * color[0] + color[1] * color[1] + color[2] * color[2];
  long n = 0;
  for (std::size_t i = 0; i + 2 < image.rgb.size(); i += 3) {
    const double k = (image.rgb[i] * color[0] + image.rgb[i + 1] * color[1] + image.rgb[i + 2] * color[2]) / cc;
    if (k < 0.3 || k > 1.01) continue;
    bool match = true;
    for (int c = 0; c < 3 && match; ++c) match = std::abs(image.rgb[i + c] - k * color[c]) <= 2.0;
    n += match;
  }
  return n;
}

// The colour of every chart as segmentation.ply has it.
std::map<int, Rgb> chart_colors(const fs::path& dir) {
  const fs::path ply = dir / "segmentation.ply";
  const auto chart = read_ply_face_int_property(ply, "chart");
  const auto r = read_ply_face_int_property(ply, "red"), g = read_ply_face_int_property(ply, "green"),
             b = read_ply_face_int_property(ply, "blue");
  std::map<int, Rgb> out;
  for (std::size_t f = 0; f < chart.size(); ++f)
    out.emplace(chart[f], Rgb{static_cast<std::uint8_t>(r[f]), static_cast<std::uint8_t>(g[f]), static_cast<std::uint8_t>(b[f])});
  return out;
}

// ---- Chromium --------------------------------------------------------------------------------

fs::path chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(p)) return p;
  return {};
}

// Headless Chromium with WebGL on the CPU (SwiftShader) and none of the browser's own background
// traffic, so that any request in the network log is the page's.
std::string chromium_command(const fs::path& profile) {
  return "timeout 180 " + chromium().string() +
         " --headless --no-sandbox --enable-unsafe-swiftshader --use-angle=swiftshader --window-size=1400,1000"
         " --hide-scrollbars --no-first-run --disable-background-networking --disable-component-update --disable-sync"
         " --disable-default-apps --disable-extensions --disable-domain-reliability --user-data-dir='" +
         profile.string() + "'";
}

std::string unescape_html(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}})
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// Requests the page itself started (initiator: its file origin, "null"), from Chromium's log.
std::vector<std::string> page_requests(const fs::path& net_log) {
  std::string text = read_text(net_log);
  json log;
  try {
    log = json::parse(text);
  } catch (const json::exception&) {  // a log cut short ends in a comma, not "]}"
    while (!text.empty() && (std::isspace(static_cast<unsigned char>(text.back())) || text.back() == ',')) text.pop_back();
    log = json::parse(text + "]}");
  }
  int start_job = -1;
  for (const auto& [name, id] : log["constants"]["logEventTypes"].items())
    if (name == "URL_REQUEST_START_JOB") start_job = id.get<int>();
  std::vector<std::string> out;
  for (const json& e : log["events"]) {
    if (e.value("type", -2) != start_job || !e.contains("params")) continue;
    const json& p = e["params"];
    const std::string initiator = p.value("initiator", std::string());
    if (initiator == "null" || initiator.rfind("file:", 0) == 0) out.push_back(p.value("url", std::string()));
  }
  return out;
}

}  // namespace

TEST(Report, PlanWritesASelfContainedPageUnder15MB) {
  const fs::path dir = shared_plan();
  ASSERT_TRUE(fs::exists(dir / "report.html"));
  const std::string page = read_text(dir / "report.html");
  std::printf("[report] kitten's report.html: %.2f MB\n", page.size() / 1e6);
  EXPECT_LT(page.size(), 15u * 1000 * 1000);
  EXPECT_NE(page.find("Content-Security-Policy\" content=\"default-src 'none'"), std::string::npos);
  // Nothing to load: no external script, style sheet, frame or image.
  for (const char* tag : {"<script", "<img", "<iframe", "<link", "<object", "<embed"})
    for (auto at = page.find(tag); at != std::string::npos; at = page.find(tag, at + 1)) {
      const std::string element = page.substr(at, page.find('>', at) - at);
      EXPECT_EQ(element.find(" src="), std::string::npos) << element;
      EXPECT_EQ(element.find(" href="), std::string::npos) << element;
    }
  // three.js is inside, with its licence.
  EXPECT_NE(page.find("REVISION=\"111\""), std::string::npos);
  EXPECT_NE(page.find("OrbitControls"), std::string::npos);
  EXPECT_NE(page.find("Permission is hereby granted, free of charge"), std::string::npos);
  // The tables carry plan.json's figures: every chart's area as the page prints it.
  const json plan = plan_json(dir);
  for (const json& c : plan["charts"]) {
    char area[32];
    std::snprintf(area, sizeof area, "<td>%.1f</td>", c["area_mm2"].get<double>());
    EXPECT_NE(page.find(area), std::string::npos) << area;
  }
  // verify.json's figures too.
  const json verify = json::parse(read_text(dir / "verify.json"));
  char p95[48];
  std::snprintf(p95, sizeof p95, "<td>%.4f</td>", verify["deviation"]["material_left"]["p95_mm"].get<double>());
  EXPECT_NE(page.find(p95), std::string::npos) << p95;
}

TEST(Report, PicturesHaveTheirSizeAndAreNotBlank) {
  const fs::path dir = shared_plan();
  const json plan = plan_json(dir);
  std::vector<std::string> expected = {"segmentation_A0", "segmentation_A90", "segmentation_A180", "segmentation_A270",
                                       "segmentation_top", "segmentation_bottom", "final", "deviation_A0", "deviation_A180"};
  for (const json& s : plan["steps"]) {
    // steps/NN_side_A90_target.stl -> step_NN_side_A90; steps/NN_mold.stl -> step_NN_mold
    std::string stem = fs::path(s["target"].get<std::string>()).stem().string();
    if (stem.ends_with("_target")) stem.resize(stem.size() - 7);
    expected.push_back("step_" + stem);
  }
  std::set<std::string> written;
  for (const auto& entry : fs::directory_iterator(dir / "images")) written.insert(entry.path().stem().string());
  EXPECT_EQ(written, std::set<std::string>(expected.begin(), expected.end()));
  for (const std::string& name : expected) {
    const Image image = decode_png(read_text(dir / "images" / (name + ".png")), name);
    EXPECT_EQ(image.width, 960) << name;
    EXPECT_EQ(image.height, 640) << name;
    EXPECT_GT(fraction_unlike(image, picture_background), 0.04) << name << " is (nearly) blank";
    std::set<std::uint32_t> colours;
    for (std::size_t i = 0; i + 2 < image.rgb.size(); i += 3)
      colours.insert(image.rgb[i] << 16 | image.rgb[i + 1] << 8 | image.rgb[i + 2]);
    EXPECT_GT(colours.size(), 50u) << name << " is not shaded";
  }
}

TEST(Report, SegmentationPicturesShowEveryChartInItsColour) {
  const fs::path dir = shared_plan();
  const std::map<int, Rgb> colours = chart_colors(dir);
  ASSERT_EQ(colours.size(), plan_json(dir)["charts"].size());
  std::vector<Image> views;
  for (const char* v : {"A0", "A90", "A180", "A270", "top", "bottom"})
    views.push_back(decode_png(read_text(dir / "images" / (std::string("segmentation_") + v + ".png")), v));
  // A rescue chart (below the clean-up's threshold, issue 18) may be a few square millimetres:
  // it shows, on fewer pixels.
  std::set<int> rescue;
  const json plan = plan_json(dir);
  for (const json& c : plan["charts"])
    if (c.value("rescue", false)) rescue.insert(c["id"].get<int>());
  for (const auto& [chart, colour] : colours) {
    long pixels = 0;
    for (const Image& image : views) pixels += pixels_of_color(image, colour);
    EXPECT_GT(pixels, rescue.count(chart) ? 10 : 100) << "chart " << chart << " (" << int(colour[0]) << "," << int(colour[1]) << "," << int(colour[2])
                           << ") does not show";
  }
  // The top region is seen from +X, blue; the bottom from -X, red (pipeline's palette).
  EXPECT_GT(pixels_of_color(views[4], Rgb{60, 60, 200}), 20000);
  EXPECT_GT(pixels_of_color(views[5], Rgb{200, 60, 60}), 20000);
  EXPECT_LT(pixels_of_color(views[4], Rgb{200, 60, 60}), pixels_of_color(views[4], Rgb{60, 60, 200}) / 10);
}

TEST(Report, RebuildingIsDeterministicAndQuick) {
  const fs::path dir = rotomill::test::fresh_temp_dir("report-rebuild");
  fs::copy(shared_plan(), dir / "plan", fs::copy_options::recursive);
  const std::string first = read_text(dir / "plan" / "report.html");
  const std::string first_final = read_text(dir / "plan" / "images" / "final.png");
  fs::remove_all(dir / "plan" / "images");
  fs::remove(dir / "plan" / "report.html");
  const auto start = std::chrono::steady_clock::now();
  const Outcome r = run_cli("report " + (dir / "plan").string(), dir);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::printf("[report] rotomill report on kitten's plan: %.2f s\n", seconds);
  EXPECT_NE(r.err.find("report.html"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(dir / "plan" / "report.html"), first);
  EXPECT_EQ(read_text(dir / "plan" / "images" / "final.png"), first_final);
  // No temporary is left beside the outputs.
  for (const auto& entry : fs::directory_iterator(dir / "plan"))
    EXPECT_EQ(entry.path().filename().string().find("tmp"), std::string::npos) << entry.path();
}

TEST(Report, BadInputExitsWith3NamingTheFile) {
  const fs::path dir = rotomill::test::fresh_temp_dir("report-bad");
  fs::create_directories(dir / "empty");
  Outcome r = run_cli("report " + (dir / "empty").string(), dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(error_line(r.err).find((dir / "empty" / "plan.json").string()), std::string::npos) << r.err;

  fs::create_directories(dir / "corrupt");
  std::ofstream(dir / "corrupt" / "plan.json") << "{\"format\": \"rotomill-plan\", \"charts\": [";
  r = run_cli("report " + (dir / "corrupt").string(), dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(error_line(r.err).find((dir / "corrupt" / "plan.json").string()), std::string::npos) << r.err;
  EXPECT_NE(error_line(r.err).find("not valid JSON"), std::string::npos) << r.err;

  fs::create_directories(dir / "other");
  std::ofstream(dir / "other" / "plan.json") << "{\"format\": \"something-else\"}";
  r = run_cli("report " + (dir / "other").string(), dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(error_line(r.err).find("not a RotoMill plan"), std::string::npos) << r.err;

  // A step file the plan lists is gone: the page is not written and the file is named.
  fs::copy(shared_plan(), dir / "partial", fs::copy_options::recursive);
  fs::remove(dir / "partial" / "report.html");
  const std::string target = plan_json(dir / "partial")["steps"][1]["target"].get<std::string>();
  fs::remove(dir / "partial" / target);
  r = run_cli("report " + (dir / "partial").string(), dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(error_line(r.err).find(target), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "partial" / "report.html"));

  // Exactly one error line.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(Report, NoReportSkipsItAndASegmentationOnlyPlanHasOne) {
  const fs::path dir = rotomill::test::fresh_temp_dir("report-flags");
  write_obj(dir / "capsule.obj", rotomill::test::make_capsule(Vec3(0.3, 0.2, 1).normalized(), 8, 30, 24, 12));
  Outcome r = run_cli("plan " + (dir / "capsule.obj").string() + " -o " + (dir / "b").string() + quick + " --segment-only", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "b" / "report.html"));
  EXPECT_TRUE(fs::exists(dir / "b" / "images" / "segmentation_A0.png"));
  EXPECT_FALSE(fs::exists(dir / "b" / "images" / "final.png"));  // no steps
  // Planned again without a report: the old one, which would not match, is gone.
  r = run_cli("plan " + (dir / "capsule.obj").string() + " -o " + (dir / "b").string() + quick + " --segment-only --no-report", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "b" / "plan.json"));
  EXPECT_FALSE(fs::exists(dir / "b" / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "b" / "images"));
}

// The page's JSON block (html.cpp), as report.js reads it.
json page_data(const fs::path& html) {
  const std::string page = read_text(html);
  const std::string open = "<script type=\"application/json\" id=\"rotomill-data\">";
  const auto begin = page.find(open);
  if (begin == std::string::npos) return json();
  const auto start = begin + open.size();
  return json::parse(page.substr(start, page.find("</script>", start) - start));
}

// The step's file stem ("02_side_A90"): its target file's stem less "_target".
std::string step_stem(const json& step) {
  const std::string name = fs::path(step["target"].get<std::string>()).stem().string();
  return name.substr(0, name.size() - 7);
}

// A copy of the shared plan in DIR/plan with a hand-made LinuxCNC program of its first two (side)
// steps in place of its own (the real ones take minutes to plan). In program coordinates (work
// offset 50 along X), at step 0's A: a rapid to (60,0,30), cuts to (60,0,20) (70,0,20) (70,5,20),
// up; at step 1's A: a rapid to (55,1,30), cuts to (55,1,25) (65,1,25). Returns plan.json as
// written, with `extra_programs` after the sides.
json plan_with_two_step_program(const fs::path& dir, const json& extra_programs = json::array()) {
  fs::copy(shared_plan(), dir / "plan", fs::copy_options::recursive);
  json plan = plan_json(dir / "plan");
  const json& s0 = plan["steps"][0];
  const json& s1 = plan["steps"][1];
  fs::create_directories(dir / "plan" / "gcode");
  std::ofstream(dir / "plan" / "gcode" / "01_sides.ngc")
      << "G21 G90\nG0 A" << s0["a_deg"].get<double>() << "\nG0 X60 Y0 Z30\nG1 Z20 F500\nG1 X70\nG1 Y5\nG0 Z30\n"
      << "G0 A" << s1["a_deg"].get<double>() << "\nG0 X55 Y1 Z30\nG1 Z25 F500\nG1 X65\nM2\n";
  plan["machine"] = {{"rotary_letter", "A"}};
  plan["programs"] = json::array();
  plan["programs"].push_back({{"name", "sides"},
                              {"files", {{"linuxcnc", "gcode/01_sides.ngc"}}},
                              {"work_offset_mm", {50.0, 0.0, 0.0}},
                              {"steps", {{{"name", step_stem(s0)}, {"a_deg", s0["a_deg"]}},
                                         {{"name", step_stem(s1)}, {"a_deg", s1["a_deg"]}}}}});
  for (const json& p : extra_programs) plan["programs"].push_back(p);
  std::ofstream(dir / "plan" / "plan.json") << plan.dump(1);
  return plan;
}

TEST(Report, ToolPathsAreDrawnOverTheStepTheyAreCutIn) {
  // A hand-made program of two side steps (the real ones take minutes to plan): the moves at each
  // step's A angle go to that step, less the work offset; rapids are left out.
  const fs::path dir = rotomill::test::fresh_temp_dir("report-paths");
  const json plan = plan_with_two_step_program(
      dir, json::array({{{"name", "top"}, {"files", {{"linuxcnc", "gcode/02_top.ngc"}}}, {"steps", json::array()}}}));
  ASSERT_EQ(plan["steps"][0]["kind"], "side");
  ASSERT_EQ(plan["steps"][1]["kind"], "side");
  const Outcome r = run_cli("report -q " + (dir / "plan").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json data = page_data(dir / "plan" / "report.html");
  ASSERT_EQ(data["paths"].size(), 2u);
  const json& p0 = data["paths"][0];
  const json& p1 = data["paths"][1];
  EXPECT_EQ(p0["step"], 0);
  EXPECT_EQ(p1["step"], 1);
  EXPECT_EQ(p0["points"]["vertices"], 4);  // (10,0,30) (10,0,20) (20,0,20) (20,5,20): one run
  EXPECT_EQ(p1["points"]["vertices"], 3);  // (5,1,30) (5,1,25) (15,1,25)
  const double min0[3] = {10, 0, 20}, min1[3] = {5, 1, 25};  // the runs' boxes, work offset taken off
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(p0["points"]["min"][k].get<double>(), min0[k], 1e-9);
    EXPECT_NEAR(p1["points"]["min"][k].get<double>(), min1[k], 1e-9);
  }
  // The missing program only costs its paths, and the page says so.
  bool noted = false;
  for (const json& n : data["notes"]) noted = noted || n.get<std::string>().find("02_top.ngc") != std::string::npos;
  EXPECT_TRUE(noted) << data["notes"].dump();
}

TEST(Report, WhatThePlanHoldsInMemoryReplacesItsFiles) {
  // The program of ToolPathsAreDrawnOverTheStepTheyAreCutIn, once as a LinuxCNC file and once as
  // the tool paths it was written from: the same runs of cuts over the same steps. The steps and
  // the model held in memory are taken instead of their files (a box for the target tells which).
  const fs::path dir = rotomill::test::fresh_temp_dir("report-memory");
  const json plan = plan_with_two_step_program(dir);

  const auto toolpath = [](std::vector<std::pair<MoveKind, Vec3>> moves) {
    Toolpath path;
    for (const auto& [kind, tip] : moves) path.moves.push_back({kind, tip, kind == MoveKind::feed ? 500.0 : 0.0});
    return path;
  };
  SetupProgram sides;
  sides.name = "sides";
  sides.work_offset = Vec3(50, 0, 0);
  sides.steps.resize(2);
  sides.steps[0].name = step_stem(plan["steps"][0]);
  sides.steps[0].paths.push_back(toolpath({{MoveKind::rapid, Vec3(10, 0, 30)}, {MoveKind::feed, Vec3(10, 0, 20)},
                                           {MoveKind::feed, Vec3(20, 0, 20)}, {MoveKind::feed, Vec3(20, 5, 20)},
                                           {MoveKind::rapid, Vec3(20, 5, 30)}}));
  sides.steps[1].name = step_stem(plan["steps"][1]);
  sides.steps[1].paths.push_back(
      toolpath({{MoveKind::rapid, Vec3(5, 1, 30)}, {MoveKind::feed, Vec3(5, 1, 25)}, {MoveKind::feed, Vec3(15, 1, 25)}}));
  const std::vector<SetupProgram> programs{sides};

  const report_internal::ReportPlan files = report_internal::read_report_plan(dir / "plan", ReportOptions{});
  std::vector<FabricationStep> steps(plan["steps"].size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    steps[i].name = files.steps[i].name;
    steps[i].target = test::make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  }
  const Mesh model = files.model;
  ASSERT_FALSE(model.empty());
  const report_internal::ReportPlan memory =
      report_internal::read_report_plan(dir / "plan", ReportOptions{}, {&model, &steps, &programs});
  ASSERT_EQ(files.paths.size(), 2u);
  ASSERT_EQ(memory.paths.size(), files.paths.size());
  for (std::size_t p = 0; p < files.paths.size(); ++p) {
    EXPECT_EQ(memory.paths[p].step_index, files.paths[p].step_index);
    EXPECT_EQ(memory.paths[p].points, files.paths[p].points);
    ASSERT_EQ(memory.paths[p].cuts.size(), files.paths[p].cuts.size());
    for (std::size_t c = 0; c < files.paths[p].cuts.size(); ++c) {
      ASSERT_EQ(memory.paths[p].cuts[c].size(), files.paths[p].cuts[c].size());
      for (std::size_t k = 0; k < files.paths[p].cuts[c].size(); ++k)
        EXPECT_NEAR((memory.paths[p].cuts[c][k] - files.paths[p].cuts[c][k]).norm(), 0.0, 1e-9);
    }
  }
  for (const report_internal::StepMeshes& s : memory.steps) EXPECT_EQ(s.target.num_faces(), 12) << s.name;
  for (const report_internal::StepMeshes& s : files.steps) EXPECT_GT(s.target.num_faces(), 12) << s.name;
  EXPECT_EQ(memory.model.num_faces(), model.num_faces());
  // A model that is not the plan's (other counts) is not taken: the input is read again.
  const Mesh other = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const report_internal::ReportPlan mismatched = report_internal::read_report_plan(dir / "plan", ReportOptions{}, {&other});
  EXPECT_EQ(mismatched.model.num_faces(), model.num_faces());
}

TEST(ReportInChromium, PageRunsOfflineWithNoErrorAndItsBrushPlansAgain) {
  if (chromium().empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it): browser test skipped";
  const fs::path plan_dir = shared_plan();
  const fs::path dir = rotomill::test::fresh_temp_dir("report-chromium");
  const std::string url = "'file://" + (plan_dir / "report.html").string() + "#selftest'";
  const Outcome r = run_command(chromium_command(dir / "profile") + " --enable-logging=stderr --v=0 --log-net-log='" +
                          (dir / "net.json").string() + "' --dump-dom " + url,
                      dir / "chromium.txt", dir / "dom.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The page logged nothing to the console (three.js warnings and errors included).
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);) EXPECT_EQ(line.find(":CONSOLE"), std::string::npos) << line;
  const std::string dom = read_text(dir / "dom.html");
  // (std::regex recurses per character: not for a page of megabytes.)
  const auto open = dom.find("<pre id=\"selftest\"");
  ASSERT_NE(open, std::string::npos) << "no self-test element in the page";
  const auto begin = dom.find('>', open) + 1, end = dom.find("</pre>", begin);
  ASSERT_NE(end, std::string::npos);
  ASSERT_GT(end, begin) << "the self-test wrote nothing";
  const json out = json::parse(unescape_html(dom.substr(begin, end - begin)));
  std::printf("[report] first frame in headless Chromium: %.0f ms (marks %s)\n", out["first_frame_ms"].get<double>(),
              out["marks"].dump().c_str());
  EXPECT_TRUE(out["errors"].empty()) << out["errors"].dump();
  EXPECT_TRUE(out["resources"].empty()) << out["resources"].dump();
  EXPECT_TRUE(page_requests(dir / "net.json").empty()) << "the page made requests";

  // The legend lists the plan's charts.
  const json plan = plan_json(plan_dir);
  std::vector<int> charts;
  for (const json& c : plan["charts"]) charts.push_back(c["id"].get<int>());
  EXPECT_EQ(out["legend"].get<std::vector<int>>(), charts);
  // The canvas shows the model, and each colouring draws.
  // The canvas shows the model in colour (a surface without light or normals draws black), in
  // each colouring.
  for (const char* view : {"charts", "saliency", "deviation"}) {
    EXPECT_GT(out[view]["drawn_fraction"].get<double>(), 0.03) << view;
    EXPECT_GT(out[view]["coloured_fraction"].get<double>(), 0.6 * out[view]["drawn_fraction"].get<double>()) << view;
  }
  EXPECT_NE(out["saliency"]["hash"], out["charts"]["hash"]);
  EXPECT_NE(out["deviation"]["hash"], out["charts"]["hash"]);
  // The step slider changes the view: first and last step differ in picture and caption.
  ASSERT_EQ(out["steps"].size(), 2u);
  EXPECT_EQ(out["steps"][0]["step"], 0);
  EXPECT_EQ(out["steps"][1]["step"].get<std::size_t>(), plan["steps"].size() - 1);
  EXPECT_NE(out["steps"][0]["stats"]["hash"], out["steps"][1]["stats"]["hash"]);
  EXPECT_NE(out["steps"][0]["caption"], out["steps"][1]["caption"]);
  EXPECT_GT(out["steps"][1]["stats"]["drawn_fraction"].get<double>(), 0.03);
  // After verify: a step with holder collisions shows them (red points over it, in its caption),
  // one set per step that has any, and the check box takes them away.
  std::size_t collided = 0;
  int first_collided = -1;
  const json verify = json::parse(read_text(plan_dir / "verify.json"));
  for (const json& v : verify["steps"])
    if (!v["holder_collision_points_mm"].empty()) {
      ++collided;
      for (std::size_t i = 0; i < plan["steps"].size() && first_collided < 0; ++i)
        if (plan["steps"][i]["index"] == v["index"]) first_collided = static_cast<int>(i);
    }
  EXPECT_EQ(out["collisions"]["objects"].get<std::size_t>(), collided);
  if (collided > 0) {
    EXPECT_EQ(out["collisions"]["step"].get<int>(), first_collided);
    EXPECT_NE(out["collisions"]["caption"].get<std::string>().find("holder would cut"), std::string::npos);
    EXPECT_NE(out["collisions"]["shown"]["hash"], out["collisions"]["hidden"]["hash"]);
  }

  // The brush's export plans again: one value per vertex of the input, some painted.
  ASSERT_GT(out["stamps"].get<int>(), 0);
  const std::string saliency = out["saliency_file"].get<std::string>();
  std::istringstream values(saliency);
  int count = 0, painted = 0;
  for (std::string line; std::getline(values, line);) {
    if (line.empty() || line[0] == '#') continue;
    ++count;
    painted += std::stod(line) > 0.0;
  }
  EXPECT_EQ(count, plan["model"]["vertices"].get<int>());
  EXPECT_GT(painted, 10);
  std::ofstream(dir / "saliency.txt") << saliency;
  const Outcome again = run_cli("plan " + rotomill::test::bundled_kitten().string() + " -o " + (dir / "again").string() + quick +
                                 " --segment-only --no-report --saliency " + (dir / "saliency.txt").string(),
                             dir);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const json replanned = plan_json(dir / "again");
  EXPECT_EQ(replanned["saliency"]["user_file"], (dir / "saliency.txt").string());
  // Combined by maximum with the automatic field: the painted patch raises the maximum.
  EXPECT_GT(replanned["saliency"]["max"].get<double>(), plan["saliency"]["max"].get<double>() + 0.2);
}

TEST(ReportInChromium, ScreenshotShowsTheModelInTheViewer) {
  if (chromium().empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it): browser test skipped";
  const fs::path plan_dir = shared_plan();
  const fs::path dir = rotomill::test::fresh_temp_dir("report-screenshot");
  const Outcome r = run_command(chromium_command(dir / "profile") + " --screenshot='" + (dir / "shot.png").string() + "' 'file://" +
                          (plan_dir / "report.html").string() + "'",
                      dir / "chromium.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image shot = decode_png(read_text(dir / "shot.png"), "screenshot");
  ASSERT_EQ(shot.width, 1400);
  ASSERT_EQ(shot.height, 1000);
  // The viewer: left of the 410 px side panel, below the header and the buttons.
  const int x1 = shot.width - 420, y0 = 120, y1 = 700;
  const double drawn = fraction_unlike(shot, viewer_background, 10, y0, x1, y1);
  std::printf("[report] screenshot: %.1f%% of the viewer drawn\n", 100.0 * drawn);
  EXPECT_GT(drawn, 0.03);
  // In the charts' colours, not only the grey of a background or a failed context.
  const std::map<int, Rgb> colours = chart_colors(plan_dir);
  Image viewer;
  viewer.width = x1 - 10;
  viewer.height = y1 - y0;
  for (int y = y0; y < y1; ++y)
    viewer.rgb.insert(viewer.rgb.end(), shot.rgb.begin() + 3 * (y * shot.width + 10), shot.rgb.begin() + 3 * (y * shot.width + x1));
  int shown = 0;
  for (const auto& [chart, colour] : colours) shown += pixels_of_color(viewer, colour) > 200;
  EXPECT_GE(shown, 3) << "chart colours seen in the viewer";
}
