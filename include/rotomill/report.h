// RotoMill module "report": a visual report of a plan, built from the plan's own files.
// DIR/report.html is one self-contained page (three.js and the display meshes inside, no network)
// with 3D views of the charts, the steps and the deviation, the plan's tables and a saliency brush;
// DIR/images/*.png are pictures drawn by a software rasteriser (no browser, no display).
// Every figure shown comes from plan.json / verify.json; nothing is recomputed. docs/report.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rotomill {

struct ReportOptions {
  int model_faces = 120000;  // faces of the segmented model in the page at most; more are simplified (count)
  int step_faces = 30000;    // faces of each step's stock or target in the page at most (count)
  int image_width = 960;     // width of each PNG picture (px)
  int image_height = 640;    // height of each PNG picture (px)
  int supersampling = 2;     // samples per pixel side in the pictures, for smooth edges (count)
  int path_points = 200000;  // tool-path points drawn in the page at most, over all programs (count)
  bool html = true;          // write DIR/report.html (-)
  bool images = true;        // write DIR/images/*.png (-)
};

struct ReportSummary {
  std::filesystem::path html;                 // the page written (empty when not asked for)
  std::vector<std::filesystem::path> images;  // the pictures written, in order
  std::size_t html_bytes = 0;                 // size of the page (bytes)
  std::vector<std::string> notes;             // what the report had to leave out, one line each
};

struct Mesh;
struct FabricationStep;
struct SetupProgram;

// What a caller that has just written the plan in `dir` still holds in memory: the report takes
// these instead of reading them back from the files they were written to (the same data, less the
// files' float rounding). Each may be left out; plan.json says what they are.
struct ReportSources {
  const Mesh* model = nullptr;                           // the validated input in the machine frame (the brush's mesh)
  const std::vector<FabricationStep>* steps = nullptr;   // the steps as plan.json lists them (stock and target, step frame)
  const std::vector<SetupProgram>* programs = nullptr;   // the programs as plan.json lists them (paths in their steps' frames)
};

// Writes the report of the plan in `dir` from plan.json, segmentation.ply, steps/*.stl, the
// input mesh (for the saliency brush), verify.json / verify_deviation.ply and the programs when
// present (or, for those given in `sources`, from memory). The page is written atomically;
// images/ is replaced as a whole.
// Throws InputError or IoError (exit code 3 both) naming the file when plan.json is missing, not
// JSON or not a plan, or segmentation.ply or a step file it lists is missing or unreadable; IoError
// when writing fails. The optional files (verify, programs, the input) only add notes.
ReportSummary write_report(const std::filesystem::path& dir, const ReportOptions& options = {},
                           const ReportSources& sources = {});

}  // namespace rotomill
