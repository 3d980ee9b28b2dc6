// RotoMill stage "io": mesh readers (OBJ, STL, OFF here; PLY in read_ply.cpp, 3MF in
// read_3mf.cpp) parsing an in-memory copy of the file.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/text_parsing.h"

namespace rotomill {
namespace {

using namespace io_detail;


// Merges exactly coincident vertices (keeping the first occurrence and its order) by sorting, so
// STL soups become indexed meshes in O(n log n). Requires finite coordinates (strict ordering).
void weld(Mesh& mesh) {
  const auto& v = mesh.vertices;
  std::vector<int> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  auto key = [&](int i) { return std::tuple(v[i].x(), v[i].y(), v[i].z()); };
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::tuple(key(a), a) < std::tuple(key(b), b); });
  std::vector<int> representative(v.size());
  bool any_duplicate = false;
  for (std::size_t k = 0; k < order.size(); ++k) {
    bool same = k > 0 && key(order[k]) == key(order[k - 1]);
    representative[order[k]] = same ? representative[order[k - 1]] : order[k];
    any_duplicate |= same;
  }
  if (!any_duplicate) return;
  std::vector<int> new_id(v.size());
  std::vector<Vec3> kept;
  for (std::size_t i = 0; i < v.size(); ++i) {
    // The representative is the smallest index of its group, so it already has its new id.
    if (representative[i] == static_cast<int>(i)) {
      new_id[i] = static_cast<int>(kept.size());
      kept.push_back(v[i]);
    } else {
      new_id[i] = new_id[representative[i]];
    }
  }
  for (Face& f : mesh.faces)
    for (int& idx : f) idx = new_id[idx];
  mesh.vertices = std::move(kept);
}

// Checks shared by all formats, then welding.
Mesh finish(Mesh mesh, const std::string& path) {
  if (mesh.faces.empty()) fail(path, "no faces");
  if (mesh.faces.size() > INT_MAX || mesh.vertices.size() > INT_MAX) fail(path, "too many faces or vertices");
  auto bad =
      std::count_if(mesh.vertices.begin(), mesh.vertices.end(), [](const Vec3& p) { return !p.allFinite(); });
  if (bad > 0)
    fail(path, std::to_string(bad) + " of " + std::to_string(mesh.vertices.size()) +
                   " vertices have non-finite (NaN or infinite) coordinates");
  weld(mesh);
  return mesh;
}


// ---- OBJ -----------------------------------------------------------------------------------

Mesh parse_obj(std::string_view text, const std::string& path) {
  TextCursor c(text, path);
  Mesh mesh;
  std::vector<int> poly;
  while (!c.at_end()) {
    std::string_view key = c.token();
    if (key == "v") {
      double x = c.number(), y = c.number(), z = c.number();  // optional w or colour ignored
      mesh.vertices.emplace_back(x, y, z);
    } else if (key == "f") {
      poly.clear();
      const auto nv = static_cast<long long>(mesh.vertices.size());
      while (!c.at_eol() && c.peek() != '#') {
        long long idx = c.integer(true);
        // 1-based, or negative relative to the vertices defined so far.
        long long zero_based = idx > 0 ? idx - 1 : nv + idx;
        if (idx == 0 || zero_based < 0 || zero_based >= nv)
          c.error("face index " + std::to_string(idx) + " out of range (" + std::to_string(nv) +
                  " vertices defined so far)");
        poly.push_back(static_cast<int>(zero_based));
      }
      if (poly.size() < 3) c.error("face with fewer than 3 vertices");
      add_fan(mesh, poly);
    }  // vt, vn, g, o, usemtl, comments...: not needed for milling
    c.next_line();
  }
  return mesh;
}

// ---- STL -----------------------------------------------------------------------------------


// Token based rather than line based, so unusual line breaking is accepted too.
Mesh parse_ascii_stl(std::string_view text, const std::string& path) {
  TextCursor c(text, path);
  Mesh mesh;
  std::vector<int> loop;
  bool in_loop = false;
  for (c.skip_space(false); !c.at_end(); c.skip_space(false)) {
    std::string_view key = c.token();
    if (iequals(key, "solid") || iequals(key, "endsolid")) {
      c.next_line();  // the rest is a free-form name
    } else if (iequals(key, "facet")) {
      if (!iequals(c.token(), "normal")) c.error("malformed 'facet normal'");
      for (int k = 0; k < 3; ++k) c.number();  // the stored normal: recomputed by whoever needs it
    } else if (iequals(key, "outer")) {
      if (!iequals(c.token(), "loop") || in_loop) c.error("malformed 'outer loop'");
      in_loop = true;
      loop.clear();
    } else if (iequals(key, "vertex")) {
      if (!in_loop) c.error("'vertex' outside 'outer loop'");
      double x = c.number(), y = c.number(), z = c.number();
      loop.push_back(static_cast<int>(mesh.vertices.size()));
      mesh.vertices.emplace_back(x, y, z);
    } else if (iequals(key, "endloop")) {
      if (!in_loop || loop.size() < 3) c.error("facet with fewer than 3 vertices");
      add_fan(mesh, loop);
      in_loop = false;
    } else if (!iequals(key, "endfacet")) {
      c.error("unexpected " + printable(key) + " in ASCII STL");
    }
    if (mesh.vertices.size() > INT_MAX / 2) c.error("too many vertices");
  }
  if (in_loop) c.error("truncated: facet without 'endloop'");
  return mesh;
}


Mesh parse_binary_stl(std::string_view data, const std::string& path) {
  if (data.size() < 84)
    fail(path, "truncated binary STL: " + std::to_string(data.size()) + " bytes, the header alone needs 84");
  const std::uint64_t count = load<std::uint32_t>(data.data() + 80, false);
  const std::uint64_t needed = 84 + 50 * count;
  if (data.size() < needed)
    fail(path, "truncated binary STL: header says " + std::to_string(count) + " triangles (" +
                   std::to_string(needed) + " bytes) but the file has " + std::to_string(data.size()) +
                   " bytes");
  Mesh mesh;
  mesh.vertices.reserve(3 * count);
  mesh.faces.reserve(count);
  for (std::uint64_t t = 0; t < count; ++t) {
    const char* p = data.data() + 84 + 50 * t + 12;  // skip the stored normal
    for (int k = 0; k < 3; ++k, p += 12)
      mesh.vertices.emplace_back(load<float>(p, false), load<float>(p + 4, false), load<float>(p + 8, false));
    int first = static_cast<int>(3 * t);
    mesh.faces.push_back({first, first + 1, first + 2});
  }
  return mesh;  // trailing bytes after the declared triangles are tolerated, as most readers do
}

// ---- OFF -----------------------------------------------------------------------------------

// "[ST][C][N]OFF": optional texture coordinates, colours and normals follow each vertex on its line.
bool is_off_magic(std::string_view s) {
  if (s.starts_with("ST")) s.remove_prefix(2);
  if (s.starts_with("C")) s.remove_prefix(1);
  if (s.starts_with("N")) s.remove_prefix(1);
  return s == "OFF";
}

Mesh parse_off(std::string_view text, const std::string& path) {
  TextCursor c(text, path);
  c.skip_space(true);
  if (!is_off_magic(c.token())) c.error("not an OFF file (missing 'OFF' header)");
  c.skip_space(true);
  long long nv = c.integer();
  c.skip_space(true);
  long long nf = c.integer();
  c.next_line();  // the edge count, ignored
  // The smallest vertex line is "0 0 0" and the smallest face "3 0 1 2", plus line breaks.
  if (nv < 0 || nf < 0 || nv > INT_MAX || nf > INT_MAX ||
      static_cast<std::size_t>(6 * nv + 8 * nf) > c.remaining() + 2)
    c.error("truncated OFF: header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
            " faces but only " + std::to_string(c.remaining()) + " bytes follow");
  Mesh mesh;
  mesh.vertices.reserve(nv);
  mesh.faces.reserve(nf);
  for (long long i = 0; i < nv; ++i) {
    c.skip_space(true);
    if (c.at_end())
      c.error("truncated OFF: " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    double x = c.number(), y = c.number(), z = c.number();
    mesh.vertices.emplace_back(x, y, z);
    c.next_line();
  }
  std::vector<int> poly;
  for (long long i = 0; i < nf; ++i) {
    c.skip_space(true);
    if (c.at_end()) c.error("truncated OFF: " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    long long n = c.integer();
    if (n < 3 || static_cast<std::size_t>(n) > c.remaining())
      c.error("face with invalid vertex count " + std::to_string(n));
    poly.clear();
    for (long long j = 0; j < n; ++j) {
      long long idx = c.integer();
      if (idx < 0 || idx >= nv)
        c.error("face index " + std::to_string(idx) + " out of range (" + std::to_string(nv) + " vertices)");
      poly.push_back(static_cast<int>(idx));
    }
    add_fan(mesh, poly);
    c.next_line();  // an optional face colour
  }
  return mesh;
}

// ---- Format detection ----------------------------------------------------------------------

enum class Format { binary_stl, ascii_stl, ply, off, obj, three_mf };

// Some Windows tools start text files with a UTF-8 byte order mark; it is not part of the data.
std::string_view strip_bom(std::string_view data) {
  if (data.starts_with("\xEF\xBB\xBF")) data.remove_prefix(3);
  return data;
}

bool has_nul(std::string_view data) { return data.substr(0, 4096).find('\0') != std::string_view::npos; }

// Whether text reads as OBJ: its first statements (comments and blank lines aside) are OBJ
// statements, with at least one vertex among them.
bool looks_like_obj(std::string_view text) {
  static const std::array<std::string_view, 14> keywords = {"v", "vn", "vt", "vp", "f", "l", "p", "o", "g", "s",
                                                           "mtllib", "usemtl", "cstype", "deg"};
  int statements = 0;
  bool vertex = false;
  std::size_t at = 0;
  while (at < text.size() && statements < 64) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string_view::npos || line[start] == '#') continue;
    line.remove_prefix(start);
    const std::string_view word = line.substr(0, line.find_first_of(" \t\r"));
    if (std::find(keywords.begin(), keywords.end(), word) == keywords.end()) return false;
    vertex = vertex || word == "v";
    ++statements;
  }
  return vertex;
}

Format detect_format(std::string_view data, const fs::path& path, const std::string& name) {
  // Content first: the exact binary STL size is checked before "solid", because many binary STL
  // exporters start their 80-byte header with "solid" too.
  if (data.size() >= 84 &&
      data.size() == 84 + 50 * std::uint64_t{load<std::uint32_t>(data.data() + 80, false)})
    return Format::binary_stl;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  // A ZIP package's local file header: 3MF (the only packaged format read).
  if (data.starts_with(std::string_view("PK\x03\x04", 4))) return Format::three_mf;
  if (ext == ".3mf") fail(name, "not a 3MF file (not a ZIP package)");
  const std::string_view text = strip_bom(data);
  TextCursor c(text, name);
  c.skip_space(true);
  std::string_view first = c.token();
  if (iequals(first, "solid")) return has_nul(data) ? Format::binary_stl : Format::ascii_stl;
  if (text.starts_with("ply\n") || text.starts_with("ply\r\n")) return Format::ply;
  if (is_off_magic(first)) return Format::off;
  if (!has_nul(data) && looks_like_obj(text)) return Format::obj;
  if (ext == ".stl") return Format::binary_stl;  // reports the size mismatch precisely
  if (ext == ".ply") fail(name, "not a PLY file (missing 'ply' magic)");
  if (ext == ".off") fail(name, "not an OFF file (missing 'OFF' header)");
  if (ext == ".obj") {
    if (has_nul(data)) fail(name, "binary data in an OBJ file");
    return Format::obj;
  }
  fail(name, "unrecognised mesh format (expected OBJ, STL, PLY, OFF or 3MF)");
}

}  // namespace

Mesh read_mesh(const fs::path& path, std::vector<std::string>* warnings) {
  return parse_mesh(read_whole_file(path), path, warnings);
}

Mesh parse_mesh(std::string_view data, const fs::path& path, std::vector<std::string>* warnings) {
  const std::string name = path.string();
  if (data.empty()) fail(name, "empty file");
  const std::string_view text = strip_bom(data);
  const Format format = detect_format(data, path, name);
  if (warnings) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    const bool stl = format == Format::binary_stl || format == Format::ascii_stl;
    const char* what = stl                        ? "STL"
                       : format == Format::ply      ? "PLY"
                       : format == Format::off      ? "OFF"
                       : format == Format::three_mf ? "3MF"
                                                    : "OBJ";
    const bool agrees = (stl && ext == ".stl") || (format == Format::ply && ext == ".ply") ||
                        (format == Format::off && ext == ".off") || (format == Format::obj && ext == ".obj") ||
                        (format == Format::three_mf && ext == ".3mf");
    if (!agrees)
      warnings->push_back(name + ": read as " + what + " (its contents), " +
                          (ext.empty() ? std::string("the name has no extension") : "not as its extension " + ext + " says"));
  }
  switch (format) {
    case Format::binary_stl: return finish(parse_binary_stl(data, name), name);
    case Format::ascii_stl: return finish(parse_ascii_stl(text, name), name);
    case Format::ply: return finish(parse_ply(text, name, {}).mesh, name);
    case Format::off: return finish(parse_off(text, name), name);
    case Format::obj: return finish(parse_obj(text, name), name);
    case Format::three_mf: return finish(parse_3mf(data, name), name);
  }
  fail(name, "unrecognised mesh format");
}

std::vector<double> read_ply_vertex_property(const fs::path& path, const std::string& name) {
  const std::string file = path.string();
  const std::string data = read_whole_file(path);
  if (data.empty()) fail(file, "empty file");
  if (name.empty()) fail(file, "empty PLY vertex property name requested");
  return parse_ply(strip_bom(data), file, {}, name).vertex_property;
}

std::vector<int> read_ply_face_int_property(const fs::path& path, const std::string& name) {
  const std::string file = path.string();
  const std::string data = read_whole_file(path);
  if (data.empty()) fail(file, "empty file");
  if (name.empty()) fail(file, "empty PLY face property name requested");
  return parse_ply(strip_bom(data), file, name).face_property;
}

}  // namespace rotomill

