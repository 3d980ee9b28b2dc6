// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": reading a plan directory back (plan.json and the files it lists).
#include "report/plan_files.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "rotomill/post.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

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

Mesh read_listed_mesh(const fs::path& dir, const json& name) {
  if (!name.is_string()) return {};
  const fs::path path = dir / name.get<std::string>();
  Mesh mesh = read_mesh(path);  // names the file in its errors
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

// Cutting moves of every LinuxCNC program, grouped by program step. A side program indexes A
// between its steps; a move belongs to the step whose A angle it is cut at.
std::vector<StepPaths> read_paths(const fs::path& dir, const json& plan, const std::vector<StepMeshes>& steps,
                                  std::vector<std::string>& notes) {
  std::vector<StepPaths> out;
  if (!plan.contains("programs")) return out;
  const char rotary = plan.value("machine", json::object()).value("rotary_letter", std::string("A")).front();
  for (const json& program : plan["programs"]) {
    std::string file;
    const json& files = program.value("files", json::object());
    if (files.is_object() && files.contains("linuxcnc")) file = files["linuxcnc"].get<std::string>();
    if (file.empty()) {
      notes.push_back("program " + program.value("name", std::string("?")) + " has no LinuxCNC file: its paths are not drawn");
      continue;
    }
    GcodeProgramRead read;
    try {
      read = read_gcode(dir / file, rotary);
    } catch (const Error& e) {
      notes.push_back(std::string(e.what()) + ": its paths are not drawn");
      continue;
    }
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
      if (run == nullptr || run != &target.cuts.back() || !(run->back() - (m.from - offset)).isZero(1e-9)) {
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

}  // namespace

Mesh to_machine_frame(const Mesh& mesh, const Mat4& machine_to_step) {
  Mesh out = transformed(mesh, machine_to_step.inverse());
  if (machine_to_step.topLeftCorner<3, 3>().determinant() < 0.0)
    for (Face& f : out.faces) std::swap(f[1], f[2]);
  return out;
}

ReportPlan read_report_plan(const fs::path& dir, const ReportOptions& options) {
  ReportPlan r;
  r.dir = dir;
  r.plan = read_plan_json(dir);
  r.segmentation = read_segmentation(dir, r.notes);
  for (const json& step : r.plan.value("steps", json::array())) {
    StepMeshes s;
    s.index = step.value("index", 0);
    s.kind = step.value("kind", std::string());
    s.machine_to_step = matrix_of(step["transform"], dir / "plan.json", "steps[" + std::to_string(s.index) + "].transform");
    s.stock = read_listed_mesh(dir, step.value("stock", json()));
    s.target = read_listed_mesh(dir, step.value("target", json()));
    const std::string target = fs::path(step.value("target", std::string())).stem().string();
    s.name = target.size() > 7 && target.ends_with("_target") ? target.substr(0, target.size() - 7) : target;
    r.steps.push_back(std::move(s));
  }
  if (fs::exists(dir / "verify.json")) r.verify = read_json(dir / "verify.json");
  if (fs::exists(dir / "verify_gcode.json")) r.verify_gcode = read_json(dir / "verify_gcode.json");
  // The mesh-based verify first: it is the plan's own deviation; the programs' comes second.
  for (const char* name : {"verify_deviation.ply", "verify_gcode_deviation.ply"}) {
    if (!fs::exists(dir / name)) continue;
    r.deviation = read_deviation_ply(dir / name);
    break;
  }
  r.model = read_model(r.plan, r.notes);
  if (options.path_points > 0) r.paths = read_paths(dir, r.plan, r.steps, r.notes);
  return r;
}

}  // namespace rotomill::report_internal
