// RotoMill stage "saliency": user saliency files (per-vertex or per-face values in a PLY
// `saliency` property or a text file), their checks against the mesh, and their combination with
// the automatic field by maximum.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/saliency.h"

#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace rotomill {
namespace {

// ---- User saliency files ---------------------------------------------------------------------

[[noreturn]] void bad_file(const std::filesystem::path& path, const std::string& what) {
  throw InputError("saliency file '" + path.string() + "': " + what);
}

std::string count_message(std::size_t count, const char* what, int num_vertices, int num_faces) {
  return std::to_string(count) + " " + what + ", but the mesh has " + std::to_string(num_faces) +
         " faces and " + std::to_string(num_vertices) + " vertices";
}

void check_value(const std::filesystem::path& path, double value, const std::string& where) {
  if (!std::isfinite(value)) bad_file(path, "non-finite value at " + where);
  if (value < 0.0 || value > 1.0) {
    std::ostringstream out;
    out << "value " << value << " at " << where << " is outside [0,1]";
    bad_file(path, out.str());
  }
}

std::string_view trim(std::string_view s) {
  const char* ws = " \t\r\n\f\v";
  const std::size_t b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  const std::size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::optional<double> parse_double(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

UserSaliency read_text_saliency(const std::filesystem::path& path, std::string_view content,
                                int num_vertices, int num_faces) {
  if (content.substr(0, 3) == "\xEF\xBB\xBF") content.remove_prefix(3);  // UTF-8 byte-order mark
  enum class Hint { none, per_face, per_vertex } hint = Hint::none;
  std::vector<double> values;
  std::vector<int> line_of;  // line number of each value, for messages
  std::istringstream in{std::string(content)};
  std::string raw;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string_view line = trim(raw);
    if (line.empty()) continue;
    if (line.front() == '#') {
      if (values.empty()) {
        const std::string comment = lowercase(line);
        if (comment.find("per-vertex") != std::string::npos) hint = Hint::per_vertex;
        if (comment.find("per-face") != std::string::npos) hint = Hint::per_face;
      }
      continue;
    }
    const std::optional<double> value = parse_double(line);
    if (!value) {
      std::string shown(line.substr(0, 40));
      for (char& ch : shown)
        if (!std::isprint(static_cast<unsigned char>(ch))) ch = '?';
      bad_file(path, "line " + std::to_string(line_number) + ": expected one number, got '" +
                         shown + "'");
    }
    check_value(path, *value, "line " + std::to_string(line_number));
    values.push_back(*value);
    line_of.push_back(line_number);
  }
  const auto n = values.size();
  UserSaliency result;
  if (hint == Hint::per_vertex) {
    if (n != static_cast<std::size_t>(num_vertices))
      bad_file(path, "declared per-vertex with " + count_message(n, "values", num_vertices,
                                                                  num_faces));
    result.per_face = false;
  } else if (hint == Hint::per_face) {
    if (n != static_cast<std::size_t>(num_faces))
      bad_file(path, "declared per-face with " + count_message(n, "values", num_vertices,
                                                                num_faces));
    result.per_face = true;
  } else if (n == static_cast<std::size_t>(num_faces)) {
    result.per_face = true;  // equal counts are taken per face (documented in saliency.h)
  } else if (n == static_cast<std::size_t>(num_vertices)) {
    result.per_face = false;
  } else {
    bad_file(path, count_message(n, "values", num_vertices, num_faces));
  }
  result.values = std::move(values);
  return result;
}

// -- PLY (ASCII, binary little / big endian) ----------------------------------------------------

enum class PlyFormat { ascii, binary_le, binary_be };

struct PlyProperty {
  std::string name;
  int size = 0;           // bytes of the value type (of the items, for a list)
  char kind = 'i';        // 'i' signed int, 'u' unsigned int, 'f' floating point
  bool is_list = false;
  int count_size = 0;     // bytes of the list count type
  char count_kind = 'u';
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

bool ply_type(std::string_view name, int& size, char& kind) {
  static const std::map<std::string_view, std::pair<int, char>> types = {
      {"char", {1, 'i'}},   {"int8", {1, 'i'}},    {"uchar", {1, 'u'}},  {"uint8", {1, 'u'}},
      {"short", {2, 'i'}},  {"int16", {2, 'i'}},   {"ushort", {2, 'u'}}, {"uint16", {2, 'u'}},
      {"int", {4, 'i'}},    {"int32", {4, 'i'}},   {"uint", {4, 'u'}},   {"uint32", {4, 'u'}},
      {"float", {4, 'f'}},  {"float32", {4, 'f'}}, {"double", {8, 'f'}}, {"float64", {8, 'f'}}};
  const auto it = types.find(name);
  if (it == types.end()) return false;
  size = it->second.first;
  kind = it->second.second;
  return true;
}

// Sequential reader of a PLY body.
class PlyBody {
 public:
  PlyBody(const std::filesystem::path& path, const std::string& content, std::size_t offset,
          PlyFormat format)
      : path_(path), content_(content), pos_(offset), format_(format) {}

  // Reads one scalar of the given type and returns it as a double.
  double read(int size, char kind, const std::string& where) {
    return format_ == PlyFormat::ascii ? read_ascii(where) : read_binary(size, kind, where);
  }

 private:
  double read_ascii(const std::string& where) {
    while (pos_ < content_.size() && std::isspace(static_cast<unsigned char>(content_[pos_])))
      ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < content_.size() && !std::isspace(static_cast<unsigned char>(content_[pos_])))
      ++pos_;
    if (begin == pos_) bad_file(path_, "truncated PLY data at " + where);
    const std::optional<double> v =
        parse_double(std::string_view(content_).substr(begin, pos_ - begin));
    if (!v) bad_file(path_, "unparsable PLY value at " + where);
    return *v;
  }

  double read_binary(int size, char kind, const std::string& where) {
    if (pos_ + static_cast<std::size_t>(size) > content_.size())
      bad_file(path_, "truncated PLY data at " + where);
    unsigned char bytes[8];
    std::memcpy(bytes, content_.data() + pos_, static_cast<std::size_t>(size));
    pos_ += static_cast<std::size_t>(size);
    const bool file_little = format_ == PlyFormat::binary_le;
    if (file_little != (std::endian::native == std::endian::little))
      std::reverse(bytes, bytes + size);
    switch (kind) {
      case 'f':
        if (size == 4) {
          float f;
          std::memcpy(&f, bytes, 4);
          return f;
        } else {
          double d;
          std::memcpy(&d, bytes, 8);
          return d;
        }
      case 'i':
        switch (size) {
          case 1: { std::int8_t x; std::memcpy(&x, bytes, 1); return x; }
          case 2: { std::int16_t x; std::memcpy(&x, bytes, 2); return x; }
          default: { std::int32_t x; std::memcpy(&x, bytes, 4); return x; }
        }
      default:
        switch (size) {
          case 1: { std::uint8_t x; std::memcpy(&x, bytes, 1); return x; }
          case 2: { std::uint16_t x; std::memcpy(&x, bytes, 2); return x; }
          default: { std::uint32_t x; std::memcpy(&x, bytes, 4); return x; }
        }
    }
  }

  const std::filesystem::path& path_;
  const std::string& content_;
  std::size_t pos_;
  PlyFormat format_;
};

UserSaliency read_ply_saliency(const std::filesystem::path& path, const std::string& content,
                               int num_vertices, int num_faces) {
  // Header: lines up to "end_header".
  std::size_t pos = 0;
  auto next_line = [&]() -> std::optional<std::string_view> {
    if (pos >= content.size()) return std::nullopt;
    std::size_t end = content.find('\n', pos);
    if (end == std::string::npos) end = content.size();
    std::string_view line = std::string_view(content).substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  next_line();  // "ply"
  std::optional<PlyFormat> format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (const auto raw = next_line()) {
    std::istringstream words{std::string(*raw)};
    std::string keyword;
    words >> keyword;
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      ended = true;
      break;
    }
    if (keyword == "format") {
      std::string f;
      words >> f;
      if (f == "ascii") format = PlyFormat::ascii;
      else if (f == "binary_little_endian") format = PlyFormat::binary_le;
      else if (f == "binary_big_endian") format = PlyFormat::binary_be;
      else bad_file(path, "unknown PLY format '" + f + "'");
    } else if (keyword == "element") {
      PlyElement e;
      long long count = -1;
      words >> e.name >> count;
      if (!words || count < 0) bad_file(path, "bad PLY element line '" + std::string(*raw) + "'");
      e.count = static_cast<std::uint64_t>(count);
      elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (elements.empty()) bad_file(path, "PLY property before any element");
      PlyProperty p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        p.is_list = true;
        if (!ply_type(count_type, p.count_size, p.count_kind) || p.count_kind == 'f' ||
            !ply_type(item_type, p.size, p.kind))
          bad_file(path, "bad PLY list property '" + std::string(*raw) + "'");
      } else {
        words >> p.name;
        if (!ply_type(type, p.size, p.kind))
          bad_file(path, "unknown PLY property type '" + type + "'");
      }
      if (p.name.empty()) bad_file(path, "PLY property without a name");
      elements.back().properties.push_back(std::move(p));
    } else {
      bad_file(path, "unexpected PLY header line '" + std::string(*raw) + "'");
    }
  }
  if (!ended) bad_file(path, "PLY header has no end_header");
  if (!format) bad_file(path, "PLY header has no format line");

  // The element carrying the values: face preferred, then vertex.
  auto find_target = [&](const char* element_name) -> std::pair<int, int> {
    for (std::size_t e = 0; e < elements.size(); ++e) {
      if (elements[e].name != element_name) continue;
      for (std::size_t p = 0; p < elements[e].properties.size(); ++p)
        if (elements[e].properties[p].name == "saliency")
          return {static_cast<int>(e), static_cast<int>(p)};
    }
    return {-1, -1};
  };
  auto [target, property] = find_target("face");
  bool per_face = true;
  if (target < 0) {
    std::tie(target, property) = find_target("vertex");
    per_face = false;
  }
  if (target < 0) bad_file(path, "no 'saliency' property on the PLY face or vertex element");
  const PlyElement& carrier = elements[target];
  if (carrier.properties[property].is_list)
    bad_file(path, "the PLY 'saliency' property is a list, expected one number per element");
  const int expected = per_face ? num_faces : num_vertices;
  if (carrier.count != static_cast<std::uint64_t>(expected))
    bad_file(path, std::to_string(carrier.count) + " " + carrier.name + " saliency values, but " +
                       "the mesh has " + std::to_string(expected) +
                       (per_face ? " faces" : " vertices"));

  PlyBody body(path, content, pos, *format);
  UserSaliency result;
  result.per_face = per_face;
  result.values.reserve(carrier.count);
  for (int e = 0; e <= target; ++e) {
    const PlyElement& element = elements[e];
    for (std::uint64_t item = 0; item < element.count; ++item) {
      const std::string where = element.name + " " + std::to_string(item);
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& prop = element.properties[p];
        if (prop.is_list) {
          const double n = body.read(prop.count_size, prop.count_kind, where);
          if (!(n >= 0.0) || n > 1e9) bad_file(path, "bad PLY list length at " + where);
          for (long long k = 0; k < static_cast<long long>(n); ++k)
            body.read(prop.size, prop.kind, where);
        } else {
          const double value = body.read(prop.size, prop.kind, where);
          if (e == target && static_cast<int>(p) == property) {
            check_value(path, value, where);
            result.values.push_back(value);
          }
        }
      }
    }
  }
  return result;
}

}  // namespace

UserSaliency read_user_saliency(const std::filesystem::path& path, int num_vertices,
                                int num_faces) {
  assert(num_vertices >= 0 && num_faces >= 0);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open saliency file '" + path.string() + "'");
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("cannot read saliency file '" + path.string() + "'");
  const bool is_ply = content.size() >= 4 && content.compare(0, 3, "ply") == 0 &&
                      (content[3] == '\n' || content[3] == '\r');
  return is_ply ? read_ply_saliency(path, content, num_vertices, num_faces)
                : read_text_saliency(path, content, num_vertices, num_faces);
}

std::vector<double> user_saliency_per_face(const Mesh& mesh, const UserSaliency& user) {
  if (user.per_face) {
    assert(user.values.size() == mesh.faces.size());
    return user.values;
  }
  return face_saliency(mesh, user.values);
}

std::vector<double> combine_saliency(const std::vector<double>& automatic_face,
                                     const std::vector<double>& user_face) {
  assert(automatic_face.size() == user_face.size());
  std::vector<double> out(automatic_face.size());
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = std::max(automatic_face[f], user_face[f]);
  return out;
}

}  // namespace rotomill
