// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": reading a plan directory back (plan.json and the files it lists).
#include "report/plan_files.h"

#include "rotomill/errors.h"
#include "rotomill/fabrication.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/post.h"

#include <meshoptimizer.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string_view>

namespace rotomill::report_internal {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path.string() + ": cannot read");
  return text;
}

json read_json(const fs::path& path) {
  try {
    return json::parse(slurp(path));
  } catch (const json::exception& e) {
    // nlohmann's message has the byte position; keep the one line.
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw InputError(path.string() + ": not valid JSON (" + what + ")");
  }
}

json read_plan_json(const fs::path& dir) {
  const fs::path path = dir / "plan.json";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(path.string() + ": no plan here (write one with `rotomill plan MESH -o " + dir.string() + "`)");
  json plan = read_json(path);
  if (!plan.is_object() || plan.value("format", std::string()) != "rotomill-plan")
    throw InputError(path.string() + ": not a RotoMill plan (no \"format\": \"rotomill-plan\")");
  for (const char* key : {"charts", "directions", "transform", "stock"})
    if (!plan.contains(key)) throw InputError(path.string() + ": not a complete plan (no \"" + std::string(key) + "\")");
  return plan;
}

Mat4 matrix_of(const json& rows, const fs::path& file, const std::string& what) {
  Mat4 m = Mat4::Identity();
  if (!rows.is_array() || rows.size() != 4) throw InputError(file.string() + ": " + what + " is not a 4x4 matrix");
  for (int r = 0; r < 4; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 4) throw InputError(file.string() + ": " + what + " is not a 4x4 matrix");
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  }
  return m;
}

// A binary STL as the plan writes its steps, welded on exactly equal points as read_mesh welds
// them, by meshoptimizer's hash rather than a sort (the steps are most of what the report reads).
// Anything else goes to read_mesh.
Mesh read_step_mesh(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec || size < 84) return read_mesh(path);
  std::ifstream in(path, std::ios::binary);
  char header[84];
  if (!in.read(header, 84)) return read_mesh(path);
  std::uint32_t count = 0;
  std::memcpy(&count, header + 80, 4);
  if (count == 0 || size != 84 + 50ull * count) return read_mesh(path);  // ASCII, or not what the plan writes
  std::string body(50ull * count, '\0');
  if (!in.read(body.data(), static_cast<std::streamsize>(body.size()))) return read_mesh(path);
  std::vector<float> corners(9ull * count);
  for (std::uint32_t f = 0; f < count; ++f) std::memcpy(&corners[9ull * f], body.data() + 50ull * f + 12, 36);
  for (float x : corners)
    if (!std::isfinite(x)) return read_mesh(path);  // read_mesh names the problem
  std::vector<unsigned int> remap(3ull * count);
  const std::size_t vertices = meshopt_generateVertexRemap(remap.data(), nullptr, remap.size(), corners.data(), remap.size(),
                                                           3 * sizeof(float));
  Mesh mesh;
  mesh.vertices.resize(vertices);
  for (std::size_t i = 0; i < remap.size(); ++i)
    mesh.vertices[remap[i]] = Vec3(corners[3 * i], corners[3 * i + 1], corners[3 * i + 2]);
  mesh.faces.resize(count);
  for (std::uint32_t f = 0; f < count; ++f)
    mesh.faces[f] = {static_cast<int>(remap[3 * f]), static_cast<int>(remap[3 * f + 1]), static_cast<int>(remap[3 * f + 2])};
  return mesh;
}

Mesh read_listed_mesh(const fs::path& dir, const json& name) {
  if (!name.is_string()) return {};
  const fs::path path = dir / name.get<std::string>();
  Mesh mesh = read_step_mesh(path);  // read_mesh names the file in its errors
  if (mesh.empty()) throw InputError(path.string() + ": no faces");
  return mesh;
}

SegmentedModel read_segmentation(const fs::path& dir, std::vector<std::string>& notes) {
  const fs::path path = dir / "segmentation.ply";
  SegmentedModel s;
  s.mesh = read_mesh(path);
  s.chart = read_ply_face_int_property(path, "chart");
  s.label = read_ply_face_int_property(path, "label");
  const std::vector<int> r = read_ply_face_int_property(path, "red");
  const std::vector<int> g = read_ply_face_int_property(path, "green");
  const std::vector<int> b = read_ply_face_int_property(path, "blue");
  const auto n = static_cast<std::size_t>(s.mesh.num_faces());
  if (s.chart.size() != n || s.label.size() != n || r.size() != n)
    throw InputError(path.string() + ": per-face properties do not match the faces");
  s.colors.resize(n);
  for (std::size_t f = 0; f < n; ++f)
    s.colors[f] = {static_cast<std::uint8_t>(r[f]), static_cast<std::uint8_t>(g[f]), static_cast<std::uint8_t>(b[f])};
  try {
    const std::vector<int> permille = read_ply_face_int_property(path, "saliency_permille");
    if (permille.size() == n) {
      s.saliency.resize(n);
      for (std::size_t f = 0; f < n; ++f) s.saliency[f] = std::clamp(permille[f] / 1000.0, 0.0, 1.0);
    }
  } catch (const InputError&) {
    notes.push_back(path.string() + " has no saliency_permille (written by an older RotoMill): no saliency colouring");
  }
  return s;
}

// The small binary PLY that verify writes (write_deviation_ply): double x y z, float deviation,
// uchar red green blue per vertex, then the faces. Read here directly because the mesh reader
// welds coincident vertices, which would break the one value per vertex.
DeviationModel read_deviation_ply(const fs::path& path) {
  const std::string data = slurp(path);
  const auto bad = [&](const std::string& what) -> DeviationModel { throw InputError(path.string() + ": " + what); };
  const std::size_t header_end = data.find("end_header\n");
  if (data.rfind("ply\n", 0) != 0 || header_end == std::string::npos) return bad("not a PLY file");
  std::istringstream header(data.substr(0, header_end));
  std::string line;
  long long vertices = -1, faces = -1;
  std::vector<std::pair<std::string, std::string>> vertex_props;  // (type, name)
  std::string element;
  bool little = false, face_list_ok = false;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "format") {
      std::string f;
      words >> f;
      little = f == "binary_little_endian";
    } else if (key == "element") {
      long long count = -1;
      words >> element >> count;
      if (element == "vertex") vertices = count;
      if (element == "face") faces = count;
    } else if (key == "property" && element == "vertex") {
      std::string type, name;
      words >> type >> name;
      vertex_props.emplace_back(type, name);
    } else if (key == "property" && element == "face") {
      std::string list, count_type, index_type;
      words >> list >> count_type >> index_type;
      face_list_ok = list == "list" && count_type == "uchar" && index_type == "int";
    }
  }
  if (!little || vertices < 0 || faces < 0 || !face_list_ok) return bad("not a deviation PLY as verify writes it");
  std::size_t stride = 0;
  int x_at = -1, dev_at = -1, red_at = -1;
  for (const auto& [type, name] : vertex_props) {
    const std::size_t size = type == "double" ? 8 : type == "float" ? 4 : type == "uchar" ? 1 : 0;
    if (size == 0) return bad("unexpected vertex property type " + type);
    if (name == "x" && type == "double") x_at = static_cast<int>(stride);
    if (name == "deviation" && type == "float") dev_at = static_cast<int>(stride);
    if (name == "red" && type == "uchar") red_at = static_cast<int>(stride);
    stride += size;
  }
  if (x_at < 0 || dev_at < 0 || red_at < 0) return bad("no x, deviation or colour per vertex");
  std::size_t pos = header_end + std::strlen("end_header\n");
  if (data.size() < pos + stride * static_cast<std::size_t>(vertices) + 13 * static_cast<std::size_t>(faces))
    return bad("truncated");
  DeviationModel d;
  d.file = path;
  d.mesh.vertices.resize(vertices);
  d.deviation.resize(vertices);
  d.colors.resize(vertices);
  for (long long v = 0; v < vertices; ++v, pos += stride) {
    double xyz[3];
    std::memcpy(xyz, data.data() + pos + x_at, sizeof xyz);  // y and z follow x as verify writes them
    d.mesh.vertices[v] = Vec3(xyz[0], xyz[1], xyz[2]);
    std::memcpy(&d.deviation[v], data.data() + pos + dev_at, sizeof(float));
    std::memcpy(d.colors[v].data(), data.data() + pos + red_at, 3);
  }
  d.mesh.faces.resize(faces);
  for (long long f = 0; f < faces; ++f, pos += 13) {
    if (static_cast<unsigned char>(data[pos]) != 3) return bad("face " + std::to_string(f) + " is not a triangle");
    std::memcpy(d.mesh.faces[f].data(), data.data() + pos + 1, 12);
    for (int k : d.mesh.faces[f])
      if (k < 0 || k >= vertices) return bad("face " + std::to_string(f) + " has a vertex index out of range");
  }
  return d;
}

// The validated input in the machine frame, as the pipeline had it when it read the user's
// saliency (the brush exports one value per vertex of this mesh). Optional: a moved or changed
// input only costs the brush.
Mesh read_model(const json& plan, std::vector<std::string>& notes) {
  const std::string input = plan.value("input", json::object()).value("path", std::string());
  if (input.empty()) return {};
  try {
    Mesh mesh = read_mesh(input);
    ValidationOptions validation;
    const json& o = plan.value("options", json::object());
    validation.repair = o.value("repair", false);
    validation.largest_component = o.value("largest_component", false);
    std::vector<std::string> ignored;
    validate_solid(mesh, input, validation, ignored);
    const json& model = plan.value("model", json::object());
    if (mesh.num_vertices() != model.value("vertices", -1) || mesh.num_faces() != model.value("faces", -1)) {
      notes.push_back(input + " no longer matches the plan's model (" + std::to_string(mesh.num_vertices()) +
                      " vertices now): no saliency brush");
      return {};
    }
    return transformed(mesh, matrix_of(plan["transform"], "plan.json", "transform"));
  } catch (const Error& e) {
    notes.push_back(std::string("the input mesh cannot be read again (") + e.what() + "): no saliency brush");
    return {};
  }
}

// The LinuxCNC file of a program, relative to the plan directory, or empty.
std::string linuxcnc_file(const json& program) {
  const json& files = program.value("files", json::object());
  return files.is_object() && files.contains("linuxcnc") && files["linuxcnc"].is_string() ? files["linuxcnc"].get<std::string>()
                                                                                          : std::string();
}

// Cutting moves of every LinuxCNC program (as read, one entry per plan.json program, absent when
// it could not be read), grouped by program step. A side program indexes A between its steps; a
// move belongs to the step whose A angle it is cut at.
std::vector<StepPaths> group_paths(const json& plan, const std::vector<std::optional<GcodeProgramRead>>& reads,
                                   const std::vector<StepMeshes>& steps) {
  std::vector<StepPaths> out;
  for (std::size_t g = 0; g < reads.size(); ++g) {
    if (!reads[g]) continue;
    const json& program = plan["programs"][g];
    const GcodeProgramRead& read = *reads[g];
    const json offset_json = program.value("work_offset_mm", json::array({0.0, 0.0, 0.0}));
    const Vec3 offset(offset_json[0].get<double>(), offset_json[1].get<double>(), offset_json[2].get<double>());
    const json& program_steps = program.value("steps", json::array());
    for (const json& ps : program_steps) {
      StepPaths paths;
      paths.program = program.value("name", std::string());
      paths.step = ps.value("name", std::string());
      for (std::size_t s = 0; s < steps.size(); ++s)
        if (steps[s].name == paths.step) paths.step_index = static_cast<int>(s);
      out.push_back(std::move(paths));
    }
    if (program_steps.empty()) continue;
    const std::size_t first = out.size() - program_steps.size();
    // Which of the program's steps a move is cut in: by its A angle when the steps differ in A.
    const auto step_of = [&](double a) {
      std::size_t best = 0;
      double best_gap = 1e300;
      for (std::size_t k = 0; k < program_steps.size(); ++k) {
        const json& ak = program_steps[k].value("a_deg", json());
        if (!ak.is_number()) continue;
        double gap = std::fmod(std::abs(ak.get<double>() - a), 360.0);
        gap = std::min(gap, 360.0 - gap);
        if (gap < best_gap) best_gap = gap, best = k;
      }
      return first + best;
    };
    std::vector<Vec3>* run = nullptr;
    for (const GcodeMove& m : read.moves) {
      if (m.rapid) {
        run = nullptr;
        continue;
      }
      StepPaths& target = out[step_of(m.a)];
      if (run == nullptr || target.cuts.empty() || run != &target.cuts.back() || !(run->back() - (m.from - offset)).isZero(1e-9)) {
        target.cuts.emplace_back();
        run = &target.cuts.back();
        run->push_back(m.from - offset);
        ++target.points;
      }
      run->push_back(m.to - offset);
      ++target.points;
    }
  }
  return out;
}

// The same grouping from the programs in memory: each program step's feed moves, in runs
// broken by the rapids and by the change of path (a tool change goes up and over).
std::vector<StepPaths> paths_from_programs(const json& plan, const std::vector<SetupProgram>& programs,
                                           const std::vector<StepMeshes>& steps) {
  std::vector<StepPaths> out;
  const json& listed = plan.value("programs", json::array());
  for (std::size_t g = 0; g < programs.size() && g < listed.size(); ++g) {
    // (whatever the posts written: the paths are the programs' own, before any dialect)
    for (const StepToolpaths& st : programs[g].steps) {
      StepPaths paths;
      paths.program = programs[g].name;
      paths.step = st.name;
      for (std::size_t s = 0; s < steps.size(); ++s)
        if (steps[s].name == paths.step) paths.step_index = static_cast<int>(s);
      for (const Toolpath& path : st.paths) {
        std::vector<Vec3>* run = nullptr;
        for (std::size_t k = 1; k < path.moves.size(); ++k) {
          const Move& m = path.moves[k];
          if (m.kind == MoveKind::rapid) {
            run = nullptr;
            continue;
          }
          if (run == nullptr) {
            paths.cuts.emplace_back();
            run = &paths.cuts.back();
            run->push_back(path.moves[k - 1].tip);
            ++paths.points;
          }
          run->push_back(m.tip);
          ++paths.points;
        }
      }
      out.push_back(std::move(paths));
    }
  }
  return out;
}

// Runs every job, two at a time on two cores; the first failure in job order is rethrown, so
// that the message does not depend on timing.
void run_all(const std::vector<std::function<void()>>& jobs) {
  std::vector<std::exception_ptr> failed(jobs.size());
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t i) {
    try {
      jobs[i]();
    } catch (...) {
      failed[i] = std::current_exception();
    }
  });
  for (const auto& e : failed)
    if (e) std::rethrow_exception(e);
}

}  // namespace

Mesh stock_of(const std::vector<StepMeshes>& steps, std::size_t step) {
  const StepMeshes& s = steps[step];
  if (s.stock_from < 0) return s.stock;
  return transformed(steps[s.stock_from].target, s.machine_to_step * steps[s.stock_from].machine_to_step.inverse());
}

Mesh to_machine_frame(const Mesh& mesh, const Mat4& machine_to_step) {
  Mesh out = transformed(mesh, machine_to_step.inverse());
  if (machine_to_step.topLeftCorner<3, 3>().determinant() < 0.0)
    for (Face& f : out.faces) std::swap(f[1], f[2]);
  return out;
}

ReportPlan read_report_plan(const fs::path& dir, const ReportOptions& options, const ReportSources& sources) {
  ReportPlan r;
  r.dir = dir;
  r.plan = read_plan_json(dir);
  // What to read is decided first; the files are then read side by side.
  std::vector<std::function<void()>> jobs;
  std::vector<std::string> segmentation_notes, model_notes;
  jobs.push_back([&] { r.segmentation = read_segmentation(dir, segmentation_notes); });
  const json steps = r.plan.value("steps", json::array());
  r.steps.resize(steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const json& step = steps[i];
    StepMeshes& s = r.steps[i];
    s.index = step.value("index", 0);
    s.kind = step.value("kind", std::string());
    s.machine_to_step = matrix_of(step["transform"], dir / "plan.json", "steps[" + std::to_string(s.index) + "].transform");
    const std::string target = fs::path(step.value("target", std::string())).stem().string();
    s.name = target.size() > 7 && target.ends_with("_target") ? target.substr(0, target.size() - 7) : target;
    // From memory when the caller holds the same step (its name is the file's stem).
    const FabricationStep* held =
        sources.steps && sources.steps->size() == steps.size() && (*sources.steps)[i].name == s.name ? &(*sources.steps)[i] : nullptr;
    if (held && held->target.empty()) held = nullptr;
    if (held) s.target = held->target;
    else jobs.push_back([&dir, &s, target = step.value("target", json())] { s.target = read_listed_mesh(dir, target); });
    const json& stock = step.value("stock", json());
    if (!stock.is_string()) continue;
    // The stock file repeats the last milled target (the mold aside) in this step's frame
    // (plan-json.md); reading it again would only cost time. The sizes tell when it does not.
    for (int j = static_cast<int>(i) - 1; j >= 0; --j) {
      if (r.steps[j].kind == "mold") continue;
      std::error_code ec, ec2;
      const auto stock_size = fs::file_size(dir / stock.get<std::string>(), ec);
      const auto target_size = fs::file_size(dir / steps[j].value("target", std::string()), ec2);
      if (!ec && !ec2 && stock_size == target_size) s.stock_from = j;
      break;
    }
    if (s.stock_from >= 0) continue;
    if (held && !held->stock.empty()) s.stock = held->stock;
    else jobs.push_back([&dir, &s, stock] { s.stock = read_listed_mesh(dir, stock); });
  }
  if (fs::exists(dir / "verify.json")) r.verify = read_json(dir / "verify.json");
  if (fs::exists(dir / "verify_gcode.json")) r.verify_gcode = read_json(dir / "verify_gcode.json");
  // The mesh-based verify first: it is the plan's own deviation; the programs' comes second.
  for (const char* name : {"verify_deviation.ply", "verify_gcode_deviation.ply"}) {
    if (!fs::exists(dir / name)) continue;
    jobs.push_back([&r, path = dir / name] { r.deviation = read_deviation_ply(path); });
    break;
  }
  const json& model_counts = r.plan.value("model", json::object());
  if (sources.model && sources.model->num_vertices() == model_counts.value("vertices", -1) &&
      sources.model->num_faces() == model_counts.value("faces", -1))
    r.model = *sources.model;
  else
    jobs.push_back([&] { r.model = read_model(r.plan, model_notes); });
  const json programs = r.plan.value("programs", json::array());
  const bool held_programs = sources.programs && sources.programs->size() == programs.size();
  std::vector<std::optional<GcodeProgramRead>> reads(options.path_points > 0 && !held_programs ? programs.size() : 0);
  std::vector<std::string> program_notes(reads.size());
  const char rotary = r.plan.value("machine", json::object()).value("rotary_letter", std::string("A")).append("A").front();
  for (std::size_t g = 0; g < reads.size(); ++g) {
    const std::string file = linuxcnc_file(programs[g]);
    if (file.empty()) {
      program_notes[g] = "program " + programs[g].value("name", std::string("?")) + " has no LinuxCNC file: its paths are not drawn";
      continue;
    }
    jobs.push_back([&, g, path = dir / file] {
      try {
        reads[g] = read_gcode(path, rotary);
      } catch (const Error& e) {
        program_notes[g] = std::string(e.what()) + ": its paths are not drawn";
      }
    });
  }
  run_all(jobs);
  r.notes = segmentation_notes;
  r.notes.insert(r.notes.end(), model_notes.begin(), model_notes.end());
  for (const std::string& n : program_notes)
    if (!n.empty()) r.notes.push_back(n);
  if (!reads.empty()) r.paths = group_paths(r.plan, reads, r.steps);
  if (held_programs && options.path_points > 0) r.paths = paths_from_programs(r.plan, *sources.programs, r.steps);
  return r;
}

}  // namespace rotomill::report_internal
