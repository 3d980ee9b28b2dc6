// RotoMill stage "io": the PLY reader (ASCII and binary, either byte order).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/text_parsing.h"

namespace rotomill::io_detail {
namespace {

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



}  // namespace

PlyResult parse_ply(std::string_view data, const std::string& path, const std::string& wanted_face_property,
                    const std::string& wanted_vertex_property) {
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
  bool have_vertex_wanted = wanted_vertex_property.empty();
  for (const PlyElement& e : elements)
    if (e.name == "vertex")
      for (const PlyProperty& p : e.properties)
        if (p.name == wanted_vertex_property) {
          if (p.is_list) fail(path, "PLY vertex property '" + wanted_vertex_property + "' is a list, not a number");
          have_vertex_wanted = true;
        }
  if (!have_vertex_wanted) fail(path, "PLY file has no vertex property '" + wanted_vertex_property + "'");

  PlyReader reader(data.substr(data.size() - body_size), c.line(), *format, path);
  PlyResult result;
  Mesh& mesh = result.mesh;
  std::vector<int> poly;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face", is_strips = e.name == "tristrips";
    // Role of each property: 0..2 = x,y,z; 3 = face indices; 4 = wanted face property; -1 = skip.
    std::vector<int> role(e.properties.size(), -1);
    bool has_indices = false;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& p = e.properties[k];
      if (is_vertex && !p.is_list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z')
        role[k] = p.name[0] - 'x';
      if (is_vertex && !p.is_list && !wanted_vertex_property.empty() && p.name == wanted_vertex_property) role[k] = 6;
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index") && !has_indices) {
        role[k] = 3;
        has_indices = true;
      }
      if (is_face && !p.is_list && !wanted_face_property.empty() && p.name == wanted_face_property)
        role[k] = 4;
      // triangle strips: one list of indices per element, -1 ending a strip
      if (is_strips && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index") && !has_indices) {
        role[k] = 5;
        has_indices = true;
      }
    }
    if (is_strips && !has_indices && e.count > 0) fail(path, "PLY tristrips element has no 'vertex_indices' list");
    if (is_strips && !wanted_face_property.empty())
      fail(path, "PLY faces come as triangle strips: no per-face property '" + wanted_face_property + "'");
    if (is_vertex && std::count_if(role.begin(), role.end(), [](int r) { return r >= 0 && r <= 2; }) != 3)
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
            if (role[k] == 6) result.vertex_property.push_back(v);
            else if (role[k] >= 0) position[role[k]] = v;
          }
          continue;
        }
        auto n = reader.integer(p.count_type, 0, static_cast<long long>(reader.remaining()), "list length");
        if (role[k] == 5) {
          // v0 v1 v2 v3 ...: triangles (v0 v1 v2), (v2 v1 v3), (v2 v3 v4), ... each turned like the
          // first; a repeated index (the strips' stitches) makes no triangle
          poly.clear();
          const auto strip_end = [&] {
            for (std::size_t t = 2; t < poly.size(); ++t) {
              const int a = poly[t - 2], b = poly[t - 1], c = poly[t];
              if (a == b || b == c || a == c) continue;
              mesh.faces.push_back(t % 2 == 0 ? Face{a, b, c} : Face{b, a, c});
            }
            poly.clear();
          };
          for (long long j = 0; j < n; ++j) {
            const long long idx = reader.integer(p.type, LLONG_MIN / 2, LLONG_MAX / 2, "vertex index");
            if (idx == -1) {
              strip_end();
              continue;
            }
            if (idx < 0 || static_cast<std::uint64_t>(idx) >= num_vertices)
              fail(path, "PLY strip " + std::to_string(i) + " has vertex index " + std::to_string(idx) + " out of range (" +
                             std::to_string(num_vertices) + " vertices)");
            poly.push_back(static_cast<int>(idx));
          }
          strip_end();
          continue;
        }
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


}  // namespace rotomill::io_detail
