// Private helpers of the mesh readers (src/io only): file loading, a text cursor with line
// numbers for messages, and byte-order-aware binary loads.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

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

namespace rotomill::io_detail {

namespace fs = std::filesystem;

// Every parse error is an InputError whose message starts with the file (and line when known).
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// Quotes a token from the file for a message: short, one line, printable even for binary data.
inline std::string printable(std::string_view s) {
  std::string out(s.substr(0, 24));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return "'" + out + (s.size() > 24 ? "...'" : "'");
}

// The whole file in memory: one read is much faster than line-by-line streams, and every
// parser can then check declared counts against the bytes that really exist.
inline std::string read_whole_file(const fs::path& path) {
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

inline bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

template <typename T>
T load(const char* p, bool big_endian) {
  std::array<char, sizeof(T)> bytes{};
  std::memcpy(bytes.data(), p, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(bytes.begin(), bytes.end());
  return std::bit_cast<T>(bytes);
}

// Appends polygon `poly` (vertex ids) as a triangle fan.
inline void add_fan(Mesh& mesh, const std::vector<int>& poly) {
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
}

// A parsed PLY file: the mesh and, if requested, one scalar face property (read_ply.cpp).
struct PlyResult {
  Mesh mesh;
  std::vector<int> face_property;      // the values of `wanted_face_property`, if requested
  std::vector<double> vertex_property;  // the values of `wanted_vertex_property`, if requested
};

// Parses any PLY mesh. `wanted_face_property` and `wanted_vertex_property` (either may be empty)
// name a scalar face (int) or vertex (any numeric type) property to return.
PlyResult parse_ply(std::string_view data, const std::string& path, const std::string& wanted_face_property,
                    const std::string& wanted_vertex_property = {});
// The build of a 3MF package (read_3mf.cpp): every build item's meshes through their transforms.
Mesh parse_3mf(std::string_view data, const std::string& name);

}  // namespace rotomill::io_detail
