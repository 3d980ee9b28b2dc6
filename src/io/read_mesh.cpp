// RotoMill stage "io": mesh readers (OBJ, STL, PLY, OFF) parsing an in-memory copy of the file.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <numeric>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>

namespace rotomill {
namespace {

namespace fs = std::filesystem;

// Every parse error is an InputError whose message starts with the file (and line when known).
[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// Quotes a token from the file for a message: short, one line, printable even for binary data.
std::string printable(std::string_view s) {
  std::string out(s.substr(0, 24));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return "'" + out + (s.size() > 24 ? "...'" : "'");
}

// The whole file in memory: one read is much faster than line-by-line streams, and every
// parser can then check declared counts against the bytes that really exist.
std::string read_whole_file(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path.string() + ": cannot open file: is a directory");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw IoError(path.string() + ": cannot open file: " + std::strerror(errno));
  // Read straight into a buffer of the announced size, then keep going for files without a
  // size (pipes) or that grew meanwhile.
  std::string data;
  try {
    if (auto size = fs::file_size(path, ec); !ec) data.resize(size);
  } catch (const std::bad_alloc&) {
    throw IoError(path.string() + ": cannot read file: too large to load into memory");
  }
  data.resize(std::fread(data.data(), 1, data.size(), file.get()));
  std::array<char, 1 << 16> chunk{};
  while (std::size_t n = std::fread(chunk.data(), 1, chunk.size(), file.get())) data.append(chunk.data(), n);
  if (std::ferror(file.get())) throw IoError(path.string() + ": cannot read file: " + std::strerror(errno));
  return data;
}

// A position in text data that knows its line number, for precise error messages.
class TextCursor {
 public:
  TextCursor(std::string_view text, std::string path, long first_line = 1)
      : p_(text.data()), end_(text.data() + text.size()), path_(std::move(path)), line_(first_line) {}

  [[nodiscard]] bool at_end() const { return p_ == end_; }
  [[nodiscard]] const char* position() const { return p_; }
  [[nodiscard]] std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  [[nodiscard]] long line() const { return line_; }
  [[nodiscard]] char peek() const { return p_ == end_ ? '\0' : *p_; }

  // True when nothing but blanks is left on the current line.
  bool at_eol() {
    skip_blanks();
    return p_ == end_ || *p_ == '\n';
  }
  void next_line() {
    const void* nl = std::memchr(p_, '\n', remaining());
    if (nl == nullptr) {
      p_ = end_;
    } else {
      p_ = static_cast<const char*>(nl) + 1;
      ++line_;
    }
  }
  // Skips whitespace across lines and, when asked, '#' comments to the end of their line.
  void skip_space(bool comments) {
    for (;;) {
      skip_blanks();
      if (p_ == end_) return;
      if (*p_ == '\n') {
        ++p_;
        ++line_;
      } else if (comments && *p_ == '#') {
        next_line();
      } else {
        return;
      }
    }
  }
  // The next whitespace-delimited token on the current line (empty at the end of the line).
  std::string_view token() {
    skip_blanks();
    const char* start = p_;
    while (p_ != end_ && !is_space(*p_)) ++p_;
    return {start, static_cast<std::size_t>(p_ - start)};
  }
  // A number on the current line; std::from_chars also accepts "nan"/"inf", caught later.
  double number() {
    skip_blanks();
    const char* s = p_;
    if (s != end_ && *s == '+') ++s;  // from_chars rejects an explicit plus sign
    double value = 0.0;
    auto [q, ec] = std::from_chars(s, end_, value);
    if (ec != std::errc() || (q != end_ && !is_space(*q))) bad_number(ec);
    p_ = q;
    return value;
  }
  // An integer on the current line; with `obj_refs`, a trailing "/vt/vn" is accepted and skipped.
  long long integer(bool obj_refs = false) {
    skip_blanks();
    const char* s = p_;
    if (s != end_ && *s == '+') ++s;
    long long value = 0;
    auto [q, ec] = std::from_chars(s, end_, value);
    if (ec != std::errc() || (q != end_ && !is_space(*q) && !(obj_refs && *q == '/'))) bad_number(ec);
    p_ = q;
    while (obj_refs && p_ != end_ && !is_space(*p_)) ++p_;
    return value;
  }
  [[noreturn]] void error(const std::string& what) const { fail(path_ + ":" + std::to_string(line_), what); }

 private:
  void skip_blanks() {
    while (p_ != end_ && *p_ != '\n' && is_space(*p_)) ++p_;
  }
  [[noreturn]] void bad_number(std::errc ec) {
    std::string_view tok = token();
    if (tok.empty()) error("expected a number, found the end of the line");
    error((ec == std::errc::result_out_of_range ? "number out of range " : "cannot parse number ") +
          printable(tok));
  }

  const char* p_;
  const char* end_;
  std::string path_;
  long line_;
};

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

// Appends polygon `poly` (vertex ids) as a triangle fan.
void add_fan(Mesh& mesh, const std::vector<int>& poly) {
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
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

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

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

template <typename T>
T load(const char* p, bool big_endian) {
  std::array<char, sizeof(T)> bytes{};
  std::memcpy(bytes.data(), p, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(bytes.begin(), bytes.end());
  return std::bit_cast<T>(bytes);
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

// ---- PLY -----------------------------------------------------------------------------------

enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };
enum class PlyFormat { ascii, little, big };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::f32;
  bool is_list = false;
  PlyType count_type = PlyType::u8;
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

std::size_t type_size(PlyType t) {
  constexpr std::array<std::size_t, 8> sizes{1, 1, 2, 2, 4, 4, 4, 8};
  return sizes[static_cast<int>(t)];
}

// The classic type names and the sized aliases of the PLY specification.
PlyType parse_ply_type(std::string_view s, const TextCursor& c) {
  if (s == "char" || s == "int8") return PlyType::i8;
  if (s == "uchar" || s == "uint8") return PlyType::u8;
  if (s == "short" || s == "int16") return PlyType::i16;
  if (s == "ushort" || s == "uint16") return PlyType::u16;
  if (s == "int" || s == "int32") return PlyType::i32;
  if (s == "uint" || s == "uint32") return PlyType::u32;
  if (s == "float" || s == "float32") return PlyType::f32;
  if (s == "double" || s == "float64") return PlyType::f64;
  c.error("unknown PLY property type " + printable(s));
}

// Reads successive values of the PLY body in either encoding, always checking for truncation.
class PlyReader {
 public:
  PlyReader(std::string_view body, long first_line, PlyFormat format, const std::string& path)
      : cursor_(body, path, first_line),
        p_(body.data()),
        end_(body.data() + body.size()),
        format_(format),
        path_(path) {}

  [[nodiscard]] std::size_t remaining() const {
    return format_ == PlyFormat::ascii ? cursor_.remaining() : static_cast<std::size_t>(end_ - p_);
  }
  double value(PlyType t) {
    if (format_ == PlyFormat::ascii) {
      cursor_.skip_space(false);
      if (cursor_.at_end()) truncated();
      return cursor_.number();
    }
    if (remaining() < type_size(t)) truncated();
    const bool big = format_ == PlyFormat::big;
    const char* p = p_;
    p_ += type_size(t);
    switch (t) {
      case PlyType::i8: return load<std::int8_t>(p, big);
      case PlyType::u8: return load<std::uint8_t>(p, big);
      case PlyType::i16: return load<std::int16_t>(p, big);
      case PlyType::u16: return load<std::uint16_t>(p, big);
      case PlyType::i32: return load<std::int32_t>(p, big);
      case PlyType::u32: return load<std::uint32_t>(p, big);
      case PlyType::f32: return load<float>(p, big);
      case PlyType::f64: return load<double>(p, big);
    }
    return 0.0;
  }
  // A value that must be an integer in [lo, hi] (list counts, indices, int properties).
  long long integer(PlyType t, long long lo, long long hi, const char* what) {
    double v = value(t);
    if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi)) || v != std::floor(v))
      fail(path_, std::string("invalid ") + what + " " + std::to_string(v) + " in PLY data");
    return static_cast<long long>(v);
  }
  [[noreturn]] void truncated() const {
    fail(path_, "truncated PLY data (file ends before all declared elements)");
  }

 private:
  TextCursor cursor_;
  const char* p_;
  const char* end_;
  PlyFormat format_;
  std::string path_;
};

struct PlyResult {
  Mesh mesh;
  std::vector<int> face_property;  // the values of `wanted_face_property`, if requested
};

// Parses any PLY mesh. `wanted_face_property` (may be empty) names a scalar face property to return.
PlyResult parse_ply(std::string_view data, const std::string& path, const std::string& wanted_face_property) {
  TextCursor c(data, path);
  if (c.token() != "ply") fail(path, "not a PLY file (missing 'ply' magic)");
  c.next_line();
  std::optional<PlyFormat> format;
  std::vector<PlyElement> elements;
  for (;;) {
    if (c.at_end()) c.error("truncated PLY header (no 'end_header')");
    std::string_view key = c.token();
    if (key == "format") {
      std::string_view f = c.token();
      if (f == "ascii") {
        format = PlyFormat::ascii;
      } else if (f == "binary_little_endian") {
        format = PlyFormat::little;
      } else if (f == "binary_big_endian") {
        format = PlyFormat::big;
      } else {
        c.error("unknown PLY format " + printable(f));
      }
    } else if (key == "element") {
      PlyElement e;
      e.name = std::string(c.token());
      std::string_view n = c.token();
      auto [q, ec] = std::from_chars(n.data(), n.data() + n.size(), e.count);
      if (e.name.empty() || ec != std::errc() || q != n.data() + n.size())
        c.error("malformed 'element' line");
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) c.error("'property' before any 'element'");
      PlyProperty prop;
      std::string_view type = c.token();
      prop.is_list = type == "list";
      if (prop.is_list) prop.count_type = parse_ply_type(c.token(), c);
      prop.type = parse_ply_type(prop.is_list ? c.token() : type, c);
      prop.name = std::string(c.token());
      if (prop.name.empty()) c.error("property without a name");
      elements.back().properties.push_back(std::move(prop));
    } else if (key == "end_header") {
      c.next_line();
      break;
    } else if (!key.empty() && key != "comment" && key != "obj_info") {
      c.error("unexpected PLY header line starting with " + printable(key));
    }
    c.next_line();
  }
  if (!format) fail(path, "PLY header has no 'format' line");

  // Guard every declared count against the bytes that follow before anything is allocated.
  const std::size_t body_size = data.size() - static_cast<std::size_t>(c.position() - data.data());
  std::uint64_t num_vertices = 0;
  const PlyElement* face_element = nullptr;
  for (const PlyElement& e : elements) {
    std::uint64_t min_bytes = 0;  // per element instance
    for (const PlyProperty& p : e.properties)
      min_bytes += *format == PlyFormat::ascii ? 1 : type_size(p.is_list ? p.count_type : p.type);
    if (min_bytes > 0 && e.count > body_size / min_bytes)
      fail(path, "truncated PLY: header declares " + std::to_string(e.count) + " '" + e.name +
                     "' elements but only " + std::to_string(body_size) + " bytes of data follow");
    if (e.name == "vertex") num_vertices = e.count;
    if (e.name == "face") face_element = &e;
  }
  if (num_vertices > INT_MAX) fail(path, "too many vertices");
  bool have_wanted = wanted_face_property.empty();
  if (face_element != nullptr)
    for (const PlyProperty& p : face_element->properties)
      if (p.name == wanted_face_property) {
        if (p.is_list) fail(path, "PLY face property '" + wanted_face_property + "' is a list, not an int");
        have_wanted = true;
      }
  if (!have_wanted) fail(path, "PLY file has no face property '" + wanted_face_property + "'");

  PlyReader reader(data.substr(data.size() - body_size), c.line(), *format, path);
  PlyResult result;
  Mesh& mesh = result.mesh;
  std::vector<int> poly;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    // Role of each property: 0..2 = x,y,z; 3 = face indices; 4 = wanted face property; -1 = skip.
    std::vector<int> role(e.properties.size(), -1);
    bool has_indices = false;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& p = e.properties[k];
      if (is_vertex && !p.is_list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z')
        role[k] = p.name[0] - 'x';
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index") && !has_indices) {
        role[k] = 3;
        has_indices = true;
      }
      if (is_face && !p.is_list && !wanted_face_property.empty() && p.name == wanted_face_property)
        role[k] = 4;
    }
    if (is_vertex && std::count_if(role.begin(), role.end(), [](int r) { return r >= 0; }) != 3)
      fail(path, "PLY vertex element lacks x, y and z properties");
    if (is_face && !has_indices && e.count > 0) fail(path, "PLY face element has no 'vertex_indices' list");
    if (e.properties.empty()) continue;  // nothing to read, however large the count
    if (is_vertex) mesh.vertices.reserve(e.count);
    if (is_face) mesh.faces.reserve(e.count);
    for (std::uint64_t i = 0; i < e.count; ++i) {
      Vec3 position = Vec3::Zero();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (!p.is_list) {
          if (role[k] == 4) {
            result.face_property.push_back(
                static_cast<int>(reader.integer(p.type, INT_MIN, INT_MAX, "face property value")));
          } else {
            double v = reader.value(p.type);
            if (role[k] >= 0) position[role[k]] = v;
          }
          continue;
        }
        auto n = reader.integer(p.count_type, 0, static_cast<long long>(reader.remaining()), "list length");
        if (role[k] != 3) {
          for (long long j = 0; j < n; ++j) reader.value(p.type);
          continue;
        }
        if (n < 3) fail(path, "PLY face " + std::to_string(i) + " has fewer than 3 vertices");
        poly.clear();
        for (long long j = 0; j < n; ++j) {
          long long idx = reader.integer(p.type, LLONG_MIN / 2, LLONG_MAX / 2, "vertex index");
          if (idx < 0 || static_cast<std::uint64_t>(idx) >= num_vertices)
            fail(path, "PLY face " + std::to_string(i) + " has vertex index " + std::to_string(idx) +
                           " out of range (" + std::to_string(num_vertices) + " vertices)");
          poly.push_back(static_cast<int>(idx));
        }
        add_fan(mesh, poly);
      }
      if (is_vertex) mesh.vertices.push_back(position);
    }
  }
  return result;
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

enum class Format { binary_stl, ascii_stl, ply, off, obj };

// Some Windows tools start text files with a UTF-8 byte order mark; it is not part of the data.
std::string_view strip_bom(std::string_view data) {
  if (data.starts_with("\xEF\xBB\xBF")) data.remove_prefix(3);
  return data;
}

bool has_nul(std::string_view data) { return data.substr(0, 4096).find('\0') != std::string_view::npos; }

Format detect_format(std::string_view data, const fs::path& path, const std::string& name) {
  // Content first: the exact binary STL size is checked before "solid", because many binary STL
  // exporters start their 80-byte header with "solid" too.
  if (data.size() >= 84 &&
      data.size() == 84 + 50 * std::uint64_t{load<std::uint32_t>(data.data() + 80, false)})
    return Format::binary_stl;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  const std::string_view text = strip_bom(data);
  TextCursor c(text, name);
  c.skip_space(true);
  std::string_view first = c.token();
  if (iequals(first, "solid")) return has_nul(data) ? Format::binary_stl : Format::ascii_stl;
  if (text.starts_with("ply\n") || text.starts_with("ply\r\n")) return Format::ply;
  if (is_off_magic(first)) return Format::off;
  if (ext == ".stl") return Format::binary_stl;  // reports the size mismatch precisely
  if (ext == ".ply") fail(name, "not a PLY file (missing 'ply' magic)");
  if (ext == ".off") fail(name, "not an OFF file (missing 'OFF' header)");
  if (ext == ".obj") {
    if (has_nul(data)) fail(name, "binary data in an OBJ file");
    return Format::obj;
  }
  fail(name, "unrecognised mesh format (expected OBJ, STL, PLY or OFF)");
}

}  // namespace

Mesh read_mesh(const fs::path& path) {
  const std::string name = path.string();
  const std::string data = read_whole_file(path);
  if (data.empty()) fail(name, "empty file");
  const std::string_view text = strip_bom(data);
  switch (detect_format(data, path, name)) {
    case Format::binary_stl: return finish(parse_binary_stl(data, name), name);
    case Format::ascii_stl: return finish(parse_ascii_stl(text, name), name);
    case Format::ply: return finish(parse_ply(text, name, {}).mesh, name);
    case Format::off: return finish(parse_off(text, name), name);
    case Format::obj: return finish(parse_obj(text, name), name);
  }
  fail(name, "unrecognised mesh format");
}

std::vector<int> read_ply_face_int_property(const fs::path& path, const std::string& name) {
  const std::string file = path.string();
  const std::string data = read_whole_file(path);
  if (data.empty()) fail(file, "empty file");
  if (name.empty()) fail(file, "empty PLY face property name requested");
  return parse_ply(strip_bom(data), file, name).face_property;
}

}  // namespace rotomill
