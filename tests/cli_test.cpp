// SPDX-License-Identifier: GPL-3.0-or-later
// End-to-end tests of the rotomill program: exit codes, one-line errors, outputs.
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/pipeline.h"
#include "support/cli.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

using namespace rotomill;
namespace fs = std::filesystem;

namespace {

using RunResult = rotomill::test::CommandRun;
using rotomill::test::run_cli;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Expects exit `code`, no crash, and an error line that names `file`.
void expect_error(const RunResult& r, int code, const std::string& file, const std::string& fragment) {
  EXPECT_FALSE(r.signalled) << r.err;
  EXPECT_EQ(r.exit_code, code) << r.err;
  const auto pos = r.err.find("error:");
  ASSERT_NE(pos, std::string::npos) << r.err;
  const std::string line = r.err.substr(pos, r.err.find('\n', pos) - pos);
  EXPECT_NE(line.find(file), std::string::npos) << line;
  EXPECT_NE(line.find(fragment), std::string::npos) << line;
}

// Fast options: a coarse axis search, light smoothing and a coarse fabrication grid.
// Small options for a fast plan; without programs unless a test is about them.
std::string quick_with_programs() { return " -q --axis-candidates 64 --smooth-iterations 20 --fabrication-grid 1"; }
std::string quick() { return quick_with_programs() + " --no-gcode"; }

}  // namespace

TEST(Cli, BadInputsGiveExitCode3AndNameTheFile) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-bad");
  write_text(dir / "empty.obj", "");
  write_text(dir / "garbage.stl", std::string("\x01\x02\xff\xfe garbage \x00\x13", 16));
  write_text(dir / "nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n");
  write_text(dir / "truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 ");
  Mesh open = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 16, 8);
  open.faces.pop_back();
  write_obj(dir / "open.obj", open);
  Mesh fin = rotomill::test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  fin.vertices.push_back(Vec3(0.5, -1, -1));
  fin.faces.push_back({fin.faces[0][0], fin.faces[0][1], fin.num_vertices() - 1});
  write_obj(dir / "nonmanifold.obj", fin);
  write_obj(dir / "two.obj", concatenated(rotomill::test::make_sphere(Vec3::Zero(), 1, 12, 6),
                                                          rotomill::test::make_sphere(Vec3(4, 0, 0), 1, 12, 6)));
  const fs::path out = dir / "out";
  expect_error(run_cli("plan " + (dir / "empty.obj").string() + " -o " + out.string() + quick(), dir), 3, "empty.obj", "empty");
  expect_error(run_cli("plan " + (dir / "garbage.stl").string() + " -o " + out.string() + quick(), dir), 3, "garbage.stl", "");
  expect_error(run_cli("plan " + (dir / "nan.obj").string() + " -o " + out.string() + quick(), dir), 3, "nan.obj", "");
  expect_error(run_cli("plan " + (dir / "truncated.obj").string() + " -o " + out.string() + quick(), dir), 3, "truncated.obj", "");
  expect_error(run_cli("plan " + (dir / "open.obj").string() + " -o " + out.string() + quick(), dir), 3, "open.obj", "open");
  expect_error(run_cli("plan " + (dir / "nonmanifold.obj").string() + " -o " + out.string() + quick(), dir), 3, "nonmanifold.obj", "non-manifold");
  expect_error(run_cli("plan " + (dir / "two.obj").string() + " -o " + out.string() + quick(), dir), 3, "two.obj", "components");
  expect_error(run_cli("plan " + (dir / "missing.obj").string() + " -o " + out.string() + quick(), dir), 3, "missing.obj", "cannot open");
  EXPECT_FALSE(fs::exists(out / "plan.json")) << "no output after a failure";

  // --repair and --largest-component turn two of them into plans.
  EXPECT_EQ(run_cli("plan " + (dir / "open.obj").string() + " -o " + out.string() + quick() + " --repair", dir).exit_code, 0);
  EXPECT_EQ(run_cli("plan " + (dir / "two.obj").string() + " -o " + (dir / "out2").string() + quick() + " --largest-component", dir).exit_code, 0);
}

TEST(Cli, InvertedNormalsAreFlippedWithAWarning) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-flip");
  Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 24, 12);
  flip_orientation(sphere);
  write_obj(dir / "inside_out.obj", sphere);
  const RunResult r = run_cli("plan " + (dir / "inside_out.obj").string() + " -o " + (dir / "out").string() +
                                  " --axis-candidates 64 --smooth-iterations 20", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("flipped"), std::string::npos) << r.err;
}

TEST(Cli, UsageErrorsGiveExitCode2) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-usage");
  EXPECT_EQ(run_cli("", dir).exit_code, 2);
  EXPECT_EQ(run_cli("plan", dir).exit_code, 2);
  EXPECT_EQ(run_cli("plan x.obj -o out --stock-diameter -3", dir).exit_code, 2);
  EXPECT_EQ(run_cli("plan x.obj -o out --no-such-option", dir).exit_code, 2);
  EXPECT_EQ(run_cli("--help", dir).exit_code, 0);
  write_text(dir / "file", "x");
  Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 12, 6);
  write_obj(dir / "s.obj", sphere);
  expect_error(run_cli("plan " + (dir / "s.obj").string() + " -o " + (dir / "file").string(), dir), 2, "file", "not a directory");
}

TEST(Cli, HelpListsEveryOptionWithDefaults) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-help");
  const std::string command = std::string(ROTOMILL_CLI_PATH) + " plan --help > '" + (dir / "help.txt").string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream in(dir / "help.txt");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string help = ss.str();
  for (const char* option : {"--stock-diameter", "--stock-length", "--stock-margin", "--model-length", "--no-scale",
                             "--smooth-iterations", "--remesh-edge", "--axis-candidates", "--repair",
                             "--largest-component", "--segment-only", "--quiet"})
    EXPECT_NE(help.find(option), std::string::npos) << option;
  EXPECT_NE(help.find("[mm]"), std::string::npos);
  EXPECT_NE(help.find("60"), std::string::npos);   // default stock diameter
  EXPECT_NE(help.find("2000"), std::string::npos); // default axis candidates
}

TEST(Cli, ModelThatCannotFitGivesExitCode4WithTheLargestLength) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-fit");
  const RunResult r = run_cli("plan " + rotomill::test::bundled_kitten().string() + " -o " + (dir / "out").string() +
                                  quick() + " --model-length 500", dir);
  expect_error(r, 4, "kitten.obj", "largest model length that fits is");
  const RunResult no_scale = run_cli("plan " + rotomill::test::bundled_kitten().string() + " -o " + (dir / "out").string() +
                                         quick() + " --no-scale --stock-diameter 10 --stock-length 20", dir);
  expect_error(no_scale, 4, "kitten.obj", "does not fit");
  EXPECT_FALSE(fs::exists(dir / "out" / "plan.json"));
}

// Ctrl-C or SIGTERM while planning: exit 128 + the signal, the output directories this run made
// taken away again, an existing directory's earlier plan left as it was.
TEST(Cli, AnInterruptLeavesNoPartialOutput) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-interrupt");
  const std::string plan = std::string(ROTOMILL_CLI_PATH) + " plan " + rotomill::test::bundled_kitten().string() + " -q";
  const auto interrupted = [&](const fs::path& out, const char* signal, const std::string& extra) {
    // the plan in the background, the signal a second into its work, then its exit status
    const std::string script = "{ " + plan + extra + " -o " + out.string() + " & pid=$!; sleep 1; kill -" + signal +
                               " $pid; wait $pid; echo $? > " + (dir / "status").string() + "; }";
    (void)rotomill::test::run_command(script, dir / "stderr.txt");
    return std::stoi(rotomill::test::read_text(dir / "status"));
  };
  EXPECT_EQ(interrupted(dir / "new" / "deeper", "INT", ""), 130);
  EXPECT_FALSE(fs::exists(dir / "new"));
  EXPECT_NE(rotomill::test::read_text(dir / "stderr.txt").find("interrupted"), std::string::npos);

  ASSERT_EQ(run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " --no-report -o " + (dir / "old").string(), dir)
                .exit_code,
            0);
  const std::string before = rotomill::test::read_text(dir / "old" / "plan.json");
  std::vector<std::string> files_before;
  for (const auto& e : fs::recursive_directory_iterator(dir / "old")) files_before.push_back(e.path().string());
  EXPECT_EQ(interrupted(dir / "old", "TERM", " --stock-diameter 80"), 143);
  EXPECT_EQ(rotomill::test::read_text(dir / "old" / "plan.json"), before);
  std::vector<std::string> files_after;
  for (const auto& e : fs::recursive_directory_iterator(dir / "old")) files_after.push_back(e.path().string());
  std::sort(files_before.begin(), files_before.end());
  std::sort(files_after.begin(), files_after.end());
  EXPECT_EQ(files_after, files_before);  // no temporary left either
}

// A mesh whose plan would need more memory than there is is refused at once, with the way out
// (a coarser working mesh), never killed half-way; nothing is written.
TEST(Cli, AMeshTooBigForTheMemoryIsRefusedBeforeTheWork) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-memory");
  const RunResult r = run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " --max-memory 100 -o " +
                                  (dir / "out").string(),
                              dir);
  expect_error(r, 4, "kitten.obj", "faces would need about");
  EXPECT_NE(r.err.find("--remesh-edge"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // The estimate grows with the faces: a million faces ask for more than 1.5 GB.
  EXPECT_GT(rotomill::estimated_plan_memory_mb(1000000), 1500.0);
  EXPECT_LT(rotomill::estimated_plan_memory_mb(37000), 600.0);
}

// An input finer than --max-working-faces is planned on a simplified copy: plan.json says so and
// how far the copy's surface lies from the model, the plan is made, and its restored part keeps
// to the model (the detail is brought back from the model itself, not from the copy).
TEST(Cli, AFineInputIsPlannedOnASimplifiedCopy) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-simplified");
  const RunResult r = run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " --max-working-faces 12000 -o " +
                                  (dir / "out").string(),
                              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json plan = nlohmann::json::parse(rotomill::test::read_text(dir / "out" / "plan.json"));
  const nlohmann::json& working = plan["working_mesh"];
  EXPECT_TRUE(working["simplified"].get<bool>());
  EXPECT_LE(working["faces"].get<int>(), 15000);  // about the budget: curved parts may keep a few more
  EXPECT_GT(working["faces"].get<int>(), 3000);
  EXPECT_GT(working["simplification_error_mm"].get<double>(), 0.0);
  EXPECT_EQ(plan["model"]["faces"].get<int>(), plan["input"]["faces"].get<int>());  // the model is the input's
  const double diagonal = plan["model"]["bounding_box_diagonal_mm"].get<double>();
  EXPECT_LT(plan["details"]["restored_vs_model"]["hausdorff_mm"].get<double>(), 0.01 * diagonal);
  EXPECT_GE(plan["charts"].size(), 3u);
  // Left alone below the budget.
  const RunResult same = run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " -o " + (dir / "same").string(), dir);
  ASSERT_EQ(same.exit_code, 0) << same.err;
  EXPECT_FALSE(nlohmann::json::parse(rotomill::test::read_text(dir / "same" / "plan.json"))["working_mesh"]["simplified"].get<bool>());
  // The memory asked of a million faces falls with the working budget.
  EXPECT_LT(rotomill::estimated_plan_memory_mb(1000000, 80000), 0.5 * rotomill::estimated_plan_memory_mb(1000000));
}

TEST(Cli, NeverOverwritesTheInput) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-protect");
  fs::create_directories(dir / "out");
  Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 16, 8);
  write_ply(dir / "out" / "plan.json", sphere);  // an input that sits where an output will go
  const auto before = fs::file_size(dir / "out" / "plan.json");
  const RunResult r = run_cli("plan " + (dir / "out" / "plan.json").string() + " -o " + (dir / "out").string() + quick(), dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("refusing to overwrite"), std::string::npos) << r.err;
  EXPECT_EQ(fs::file_size(dir / "out" / "plan.json"), before);
}

TEST(Cli, PlanOnKittenWritesPlanAndSegmentation) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-kitten");
  const fs::path out = dir / "out";
  const RunResult r = run_cli("plan " + rotomill::test::bundled_kitten().string() + " -o " + out.string() +
                                  " --axis-candidates 200 --model-length 70 --stock-diameter 72 --stock-length 88", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("axis search"), std::string::npos) << "progress on stderr";
  std::ifstream in(out / "plan.json");
  const nlohmann::json plan = nlohmann::json::parse(in);
  EXPECT_EQ(plan["units"], "mm");
  EXPECT_EQ(plan["input"]["faces"], 37128);
  EXPECT_EQ(plan["transform"].size(), 4u);
  EXPECT_NEAR(plan["fit"]["model_length"].get<double>(), 70.0, 1e-6);
  EXPECT_TRUE(plan["fit"]["fits"].get<bool>());
  EXPECT_EQ(plan["axis"]["top_candidates"].size(), 5u);
  for (const char* key : {"read", "validate", "prefilter", "axis search", "total"}) EXPECT_TRUE(plan["timings_s"].contains(key)) << key;
  // The transform maps the input into the stock.
  Mesh input = read_mesh(rotomill::test::bundled_kitten());
  Mat4 t;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t(i, j) = plan["transform"][i][j].get<double>();
  const Mesh placed = transformed(input, t);
  for (const Vec3& p : placed.vertices) {
    EXPECT_LE(std::hypot(p.y(), p.z()), 36.0 - 1.0 + 1e-6);
    EXPECT_LE(std::abs(p.x()), 44.0 - 1.0 + 1e-6);
  }
  // The segmentation carries one label and one chart per face, consistent with plan.json.
  const Mesh seg = read_mesh(out / "segmentation.ply");
  const std::vector<int> labels = read_ply_face_int_property(out / "segmentation.ply", "label");
  const std::vector<int> charts = read_ply_face_int_property(out / "segmentation.ply", "chart");
  ASSERT_EQ(static_cast<int>(labels.size()), seg.num_faces());
  ASSERT_EQ(static_cast<int>(charts.size()), seg.num_faces());
  const int side_count = plan["segmentation"]["side_directions"].get<int>();
  EXPECT_EQ(plan["directions"].size(), static_cast<std::size_t>(side_count + 2));
  std::map<int, double> chart_area;
  for (const auto& c : plan["charts"]) chart_area[c["id"].get<int>()] = c["area_mm2"].get<double>();
  const auto areas = face_areas(seg);
  std::map<int, double> measured;
  for (int f = 0; f < seg.num_faces(); ++f) {
    ASSERT_GE(labels[f], 0);
    ASSERT_LE(labels[f], side_count + 1);
    ASSERT_TRUE(chart_area.count(charts[f])) << "face chart missing from plan.json";
    EXPECT_EQ(plan["charts"][charts[f]]["label"].get<int>(), labels[f]);
    measured[charts[f]] += areas[f];
  }
  for (const auto& [id, area] : chart_area) EXPECT_NEAR(measured[id], area, 1e-6 * area);
  // One program per set-up, each listed in plan.json and written.
  ASSERT_TRUE(plan.contains("programs"));
  EXPECT_GE(plan["programs"].size(), 3u);
  for (const auto& p : plan["programs"]) EXPECT_TRUE(fs::exists(out / p["files"]["linuxcnc"].get<std::string>())) << p["name"];
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << "temporary file left: " << entry.path();
}

TEST(Cli, SameInputSameOutputWhateverTheThreadCount) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-determinism");
  const std::string args = "plan " + rotomill::test::bundled_kitten().string() + quick_with_programs();
  ASSERT_EQ(run_cli(args + " -o " + (dir / "a").string(), dir).exit_code, 0);
  ASSERT_EQ(run_cli(args + " --threads 1 -o " + (dir / "b").string(), dir).exit_code, 0);
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  EXPECT_EQ(slurp(dir / "a" / "segmentation.ply"), slurp(dir / "b" / "segmentation.ply"));
  nlohmann::json a = nlohmann::json::parse(slurp(dir / "a" / "plan.json"));
  nlohmann::json b = nlohmann::json::parse(slurp(dir / "b" / "plan.json"));
  for (nlohmann::json* doc : {&a, &b}) {
    doc->erase("timings_s");
    if (doc->contains("fabrication")) {
      (*doc)["fabrication"].erase("timings_s");
      (*doc)["fabrication"].erase("seconds");
    }
  }
  EXPECT_EQ(a, b);
  // The fabrication steps too, byte for byte.
  int compared = 0;
  for (const auto& entry : fs::directory_iterator(dir / "a" / "steps")) {
    EXPECT_EQ(slurp(entry.path()), slurp(dir / "b" / "steps" / entry.path().filename())) << entry.path().filename();
    ++compared;
  }
  EXPECT_GT(compared, 0);
  // And the programs.
  int programs = 0;
  for (const auto& entry : fs::directory_iterator(dir / "a" / "gcode")) {
    EXPECT_EQ(slurp(entry.path()), slurp(dir / "b" / "gcode" / entry.path().filename())) << entry.path().filename();
    ++programs;
  }
  EXPECT_GE(programs, 3);
}

TEST(Cli, StockMeshIsCheckedFirstAndMustHoldTheModel) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-stock");
  {
    std::ofstream garbage(dir / "garbage.stl", std::ios::binary);
    garbage << "solid\x01\x02 not a mesh";
  }
  const std::string base = "plan " + rotomill::test::bundled_kitten().string() + quick();
  expect_error(run_cli(base + " -o " + (dir / "a").string() + " --stock " + (dir / "garbage.stl").string(), dir), 3,
               "garbage.stl", "");
  // A bar half the size of the stock cylinder cannot hold the scaled kitten: exit 4, by how much.
  write_obj(dir / "bar.obj", rotomill::test::make_box(Vec3(-25, -15, -15), Vec3(25, 15, 15)));
  expect_error(run_cli(base + " -o " + (dir / "b").string() + " --stock " + (dir / "bar.obj").string(), dir), 4,
               "stock mesh", "misses it by");
}

TEST(Cli, PlanWithVerifySimulatesTheSteps) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-plan-verify");
  const std::string base = "plan " + rotomill::test::bundled_kitten().string() + quick();
  expect_error(run_cli(base + " -o " + (dir / "x").string() + " --segment-only --verify", dir), 2, "--verify", "segment-only");
  ASSERT_EQ(run_cli(base + " -o " + (dir / "out").string() + " --verify", dir).exit_code, 0);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir / "out" / "verify.json"));
  EXPECT_GT(report["deviation"]["within_tolerance"]["area_fraction"].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(dir / "out" / "simulated.stl"));
}

TEST(Cli, UserSaliencyFileIsCheckedAndUsed) {
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-saliency");
  const Mesh sphere = rotomill::test::make_sphere(Vec3::Zero(), 1.0, 24, 12);
  write_obj(dir / "s.obj", sphere);
  {
    std::ofstream bad(dir / "bad.txt");
    for (int i = 0; i < 7; ++i) bad << "0.5\n";  // matches neither the face nor the vertex count
  }
  expect_error(run_cli("plan " + (dir / "s.obj").string() + " -o " + (dir / "out").string() + quick() +
                           " --saliency " + (dir / "bad.txt").string(), dir),
               3, "bad.txt", "");
  {
    std::ofstream good(dir / "good.txt");
    for (int f = 0; f < sphere.num_faces(); ++f) good << (f % 2 ? 1.0 : 0.0) << "\n";
  }
  const RunResult ok = run_cli("plan " + (dir / "s.obj").string() + " -o " + (dir / "out").string() + quick() +
                                   " --no-auto-saliency --saliency " + (dir / "good.txt").string(), dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  std::ifstream in(dir / "out" / "plan.json");
  const nlohmann::json plan = nlohmann::json::parse(in);
  EXPECT_FALSE(plan["saliency"]["automatic"].get<bool>());
  EXPECT_DOUBLE_EQ(plan["saliency"]["max"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(plan["saliency"]["min"].get<double>(), 0.0);
}

// verify --gcode simulates the programs as written: the plan's own programs meet nothing; the
// same programs with the holder brought down near the flutes, or with a rapid driven into the
// part, are caught, at the line that does it.
TEST(Cli, VerifyGcodeFindsTheAssemblyWhereTheProgramsPutIt) {
  using nlohmann::json;
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-verify-gcode");
  ASSERT_EQ(run_cli("plan " + rotomill::test::bundled_kitten().string() + quick_with_programs() + " --no-report -o " +
                        (dir / "plan").string(),
                    dir)
                .exit_code,
            0);
  const auto verify = [&](const fs::path& plan_dir) {
    const RunResult r = run_cli("verify " + plan_dir.string() + " --gcode --resolution 0.2 -q", dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(rotomill::test::read_text(plan_dir / "verify_gcode.json"));
  };
  const auto collisions = [](const json& report) {
    long n = 0;
    for (const json& p : report["programs"]) n += p["collisions"].get<long>();
    return n;
  };
  // The mesh-based verification first: the programs' deviation is compared with its own.
  const RunResult mesh_verify = run_cli("verify " + (dir / "plan").string() + " --resolution 0.2 -q", dir);
  ASSERT_EQ(mesh_verify.exit_code, 0) << mesh_verify.err;
  const json clean = verify(dir / "plan");
  ASSERT_TRUE(clean.contains("mesh_verify_agreement")) << clean.dump();
  const json& agreement = clean["mesh_verify_agreement"];
  EXPECT_NEAR(agreement["bound_mm"].get<double>(), std::sqrt(3.0) * 0.2, 1e-9);
  EXPECT_GT(agreement["agree_area_fraction"].get<double>(), 0.5);
  const double model_area = clean["deviation"]["within_tolerance"]["area_mm2"].get<double>() /
                            clean["deviation"]["within_tolerance"]["area_fraction"].get<double>();
  EXPECT_NEAR(agreement["agree_area_fraction"].get<double>() * model_area + agreement["programs_leave_more_mm2"].get<double>() +
                  agreement["programs_gouge_more_mm2"].get<double>(),
              model_area, 1e-6 * model_area);
  long positions = 0;
  for (const json& p : clean["programs"]) {
    positions += p["positions"].get<long>();
    EXPECT_EQ(p["zone_entries"].get<long>(), 0) << p["name"];
  }
  EXPECT_EQ(collisions(clean), 0);
  EXPECT_GT(positions, 10000);

  // The holder 2 mm above the flutes of both tools: it meets the material wherever a step goes
  // deeper than that.
  fs::copy(dir / "plan", dir / "short", fs::copy_options::recursive);
  {
    json plan = json::parse(rotomill::test::read_text(dir / "short" / "plan.json"));
    for (const char* role : {"roughing", "finishing"}) {
      json& tool = plan["tools"][role];
      const double flutes = tool["flute_length_mm"].get<double>();
      tool["stick_out_mm"] = flutes + 2.0;
      tool["neck_length_mm"] = std::min(tool["neck_length_mm"].get<double>(), flutes + 2.0);
      tool["taper_length_mm"] = 0.0;
    }
    write_text(dir / "short" / "plan.json", plan.dump(1));
  }
  const json short_tools = verify(dir / "short");
  EXPECT_GT(collisions(short_tools), 0);
  bool holder = false;
  for (const json& p : short_tools["programs"])
    holder = holder || p["collision_part"].get<std::string>().find("holder") != std::string::npos;
  EXPECT_TRUE(holder) << short_tools["programs"].dump();

  // A rapid down to the rotary axis at the end of the side program, at the safe height over the
  // middle of the stock first (X0 is the stock's chuck-side face): through the part's core.
  fs::copy(dir / "plan", dir / "rapid", fs::copy_options::recursive);
  const json plan = json::parse(rotomill::test::read_text(dir / "plan" / "plan.json"));
  const double middle = 0.5 * plan["stock"]["length"].get<double>();
  std::string sides_file;
  for (const json& p : plan["programs"])
    if (p["name"] == "sides") sides_file = p["files"]["linuxcnc"].get<std::string>();
  ASSERT_FALSE(sides_file.empty());
  std::string program = rotomill::test::read_text(dir / "rapid" / sides_file);
  const std::size_t end = program.rfind("M5\n");
  ASSERT_NE(end, std::string::npos);
  program.insert(end, "G0 X" + std::to_string(middle) + " Y0\nG0 Z0\n");
  const long line = static_cast<long>(std::count(program.begin(), program.begin() + static_cast<long>(end), '\n')) + 2;
  write_text(dir / "rapid" / sides_file, program);
  const json rapid = verify(dir / "rapid");
  for (const json& p : rapid["programs"]) {
    if (p["name"] != "sides") continue;
    EXPECT_GT(p["collisions"].get<long>(), 0);
    EXPECT_EQ(p["first_collision_line"].get<long>(), line);
  }
}

// The walls leave room for the tools: a finisher sticking out 15 mm under a 20 mm holder needs
// walls leaning atan(9.5 / 15) = 32.3 deg, so the plan leans them 33.3 deg; a --wall-angle
// below that is kept and warned about.
TEST(Cli, WallsLeanAsFarAsTheToolsNeed) {
  using nlohmann::json;
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-wall-angle");
  write_text(dir / "short.json", R"({"tools": {"finishing": {"stick_out": 15.0}}})");
  const std::string base = "plan " + rotomill::test::bundled_kitten().string() + quick() + " --no-report --tools " +
                           (dir / "short.json").string();
  const double needed = std::atan2(9.5, 15.0) * 180.0 / M_PI;
  ASSERT_EQ(run_cli(base + " -o " + (dir / "auto").string(), dir).exit_code, 0);
  const json automatic = json::parse(rotomill::test::read_text(dir / "auto" / "plan.json"));
  EXPECT_NEAR(automatic["fabrication"]["wall_angle_needed_deg"].get<double>(), needed, 1e-9);
  EXPECT_NEAR(automatic["fabrication"]["wall_angle_deg"].get<double>(), needed + 1.0, 1e-9);
  EXPECT_TRUE(automatic["fabrication"]["wall_angle_from_tools"].get<bool>());

  const RunResult low = run_cli(base + " --wall-angle 20 -o " + (dir / "low").string(), dir);
  ASSERT_EQ(low.exit_code, 0) << low.err;
  const json kept = json::parse(rotomill::test::read_text(dir / "low" / "plan.json"));
  EXPECT_EQ(kept["fabrication"]["wall_angle_deg"].get<double>(), 20.0);
  EXPECT_FALSE(kept["fabrication"]["wall_angle_from_tools"].get<bool>());
  bool warned = false;
  for (const json& w : kept["warnings"]) warned = warned || w.get<std::string>().find("--wall-angle 20.0") != std::string::npos;
  EXPECT_TRUE(warned) << kept["warnings"].dump();

  // The default tools need less than the paper's 25 deg: the plan keeps it.
  ASSERT_EQ(run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " --no-report -o " + (dir / "default").string(), dir)
                .exit_code,
            0);
  const json paper = json::parse(rotomill::test::read_text(dir / "default" / "plan.json"));
  EXPECT_EQ(paper["fabrication"]["wall_angle_deg"].get<double>(), 25.0);
}

// The format comes from the bytes: an OBJ named .stl, or with no extension, is read as OBJ (with a
// note); an output directory that cannot take files is refused before any planning.
TEST(Cli, FormatByContentAndAnOutputThatCannotBeWrittenFailsFirst) {
  using nlohmann::json;
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-format");
  const std::string obj = rotomill::test::read_text(rotomill::test::bundled_kitten());
  write_text(dir / "kitten.stl", obj);
  write_text(dir / "kitten", obj);
  for (const char* name : {"kitten.stl", "kitten"}) {
    const fs::path out = dir / (std::string("out-") + name);
    const RunResult r = run_cli("plan " + (dir / name).string() + quick() + " --segment-only -o " + out.string(), dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json plan = json::parse(rotomill::test::read_text(out / "plan.json"));
    bool noted = false;
    for (const json& w : plan["warnings"]) noted = noted || w.get<std::string>().find("read as OBJ") != std::string::npos;
    EXPECT_TRUE(noted) << name << ": " << plan["warnings"].dump();
  }
  // A path under a file, and one where no directory can be made.
  write_text(dir / "a-file", "x");
  expect_error(run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " -o " + (dir / "a-file" / "out").string(), dir),
               3, (dir / "a-file" / "out").string(), "cannot make the output directory");
  expect_error(run_cli("plan " + rotomill::test::bundled_kitten().string() + quick() + " -o /proc/rotomill-test/out", dir), 3,
               "/proc/rotomill-test/out", "output directory");
  EXPECT_FALSE(fs::exists("/proc/rotomill-test"));
}

// A surface that crosses itself, and two shells that overlap: refused with the count and the
// hint, and with --repair planned from the outer envelope of the solid.
TEST(Cli, SelfIntersectingInputsAreNamedAndRepairedToTheirOuterEnvelope) {
  using nlohmann::json;
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-self-intersecting");
  // A sphere with one vertex pulled through to the far side: a spike crossing the surface.
  Mesh spiked = rotomill::test::make_sphere(Vec3::Zero(), 10.0, 24, 12);
  int top = 0;
  for (int v = 0; v < spiked.num_vertices(); ++v)
    if (spiked.vertices[v].z() > spiked.vertices[top].z()) top = v;
  spiked.vertices[top] = Vec3(0.5, 0.3, -14.0);
  write_obj(dir / "spiked.obj", spiked);
  Mesh two = concatenated(rotomill::test::make_box(Vec3(-8, -5, -5), Vec3(4, 5, 5)),
                          rotomill::test::make_box(Vec3(-2, -4, -4), Vec3(9, 4, 4)));
  write_obj(dir / "overlapping.obj", two);
  expect_error(run_cli("plan " + (dir / "spiked.obj").string() + quick() + " -o " + (dir / "a").string(), dir), 3, "spiked.obj",
               "intersects itself");
  const RunResult refused = run_cli("plan " + (dir / "spiked.obj").string() + quick() + " -o " + (dir / "a").string(), dir);
  EXPECT_NE(refused.err.find("--repair"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir / "a"));
  for (const char* name : {"spiked.obj", "overlapping.obj"}) {
    const fs::path out = dir / (std::string("repaired-") + name);
    const RunResult r = run_cli("plan " + (dir / name).string() + quick() + " --repair --segment-only -o " + out.string(), dir);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const json plan = json::parse(rotomill::test::read_text(out / "plan.json"));
    bool envelope = false;
    double within = -1.0;
    for (const json& w : plan["warnings"]) {
      const std::string text = w.get<std::string>();
      envelope = envelope || text.find("replaced by the outer envelope") != std::string::npos;
      const std::size_t at = text.find("lies within ");
      if (at != std::string::npos) within = std::stod(text.substr(at + 12));
    }
    EXPECT_TRUE(envelope) << name << ": " << plan["warnings"].dump();
    // measured: its vertices within a voxel or so of the input's surface (voxels of about 0.2)
    EXPECT_GE(within, 0.0) << plan["warnings"].dump();
    EXPECT_LT(within, 0.5) << plan["warnings"].dump();
  }
}

// Self-crossing solids of the kinds scans and sculpts bring, planned all the way to programs
// with --repair: two overlapping spheres, and a torus with a stretch of its ring pushed in
// through the opposite side. Never an internal error.
TEST(Cli, SelfCrossingSolidsPlanToProgramsWithRepair) {
  using nlohmann::json;
  const fs::path dir = rotomill::test::fresh_temp_dir("cli-self-crossing");
  write_obj(dir / "spheres.obj", concatenated(rotomill::test::make_sphere(Vec3(-4, 0, 0), 10.0, 32, 16),
                                              rotomill::test::make_sphere(Vec3(6, 1, 2), 8.0, 32, 16)));
  Mesh torus = rotomill::test::make_torus(15.0, 5.0, 48, 16);
  for (Vec3& p : torus.vertices)
    if (p.x() > 12.0 && std::abs(p.y()) < 4.0) p.x() -= 26.0;  // through the hole into the far side of the ring
  write_obj(dir / "torus.obj", torus);
  for (const char* name : {"spheres.obj", "torus.obj"}) {
    const RunResult refused = run_cli("plan " + (dir / name).string() + quick() + " -o " + (dir / "refused").string(), dir);
    EXPECT_EQ(refused.exit_code, 3) << name << ": " << refused.err;
    const fs::path out = dir / (std::string("plan-") + name);
    const RunResult r =
        run_cli("plan " + (dir / name).string() + quick_with_programs() + " --repair --no-report -o " + out.string(), dir);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const json plan = json::parse(rotomill::test::read_text(out / "plan.json"));
    EXPECT_GE(plan["steps"].size(), 3u) << name;
    ASSERT_FALSE(plan["programs"].empty()) << name;
    for (const json& p : plan["programs"])
      EXPECT_TRUE(fs::exists(out / p["files"]["linuxcnc"].get<std::string>())) << name << " " << p.dump();
  }
}
