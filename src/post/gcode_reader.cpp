// SPDX-License-Identifier: GPL-3.0-or-later
// Reads back the G-code subset the writers emit, for the G-code simulation: straight moves in
// absolute millimetres, A indexes on lines of their own, tools and spindle as modal state.
// Anything outside the subset is an error naming the file and line, never a guess.
#include "rotomill/errors.h"
#include "rotomill/post.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>

namespace rotomill {
namespace {

constexpr double unknown = std::numeric_limits<double>::quiet_NaN();

// One line's words, letters upper-cased. G and M may repeat; the others may not.
struct Block {
  std::vector<double> g;
  std::vector<double> m;
  std::array<std::optional<double>, 3> xyz;
  std::optional<double> a, f, s, t, p, h;
  std::optional<char> unsupported;  // first letter outside the subset (reported after the G codes: "arcs" says more than "word I")
};

struct LineError {
  std::string what;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
char upper(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }
bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

// The line without its comments: "( ... )" anywhere, and everything after ';'. A line with
// neither is its own code (no copy); else the code is put together in `buffer`.
std::string_view strip_comments(std::string_view line, std::string& buffer) {
  if (line.find_first_of("(;") == std::string_view::npos) return line;
  buffer.clear();
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == ';') break;
    if (line[i] == '(') {
      const auto close = line.find(')', i);
      if (close == std::string_view::npos) throw LineError{"comment not closed"};
      i = close;
      buffer += ' ';  // a comment separates words
      continue;
    }
    buffer += line[i];
  }
  return buffer;
}

double parse_number(std::string_view code, std::size_t& i, char letter) {
  while (i < code.size() && is_space(code[i])) ++i;
  std::size_t start = i;
  if (i < code.size() && (code[i] == '+' || code[i] == '-')) ++i;
  bool digits = false;
  while (i < code.size() && (is_digit(code[i]) || code[i] == '.')) {
    digits = digits || code[i] != '.';
    ++i;
  }
  if (!digits) throw LineError{std::string("no number after ") + letter};
  if (code[start] == '+') ++start;  // from_chars takes no plus sign
  double value = 0.0;
  const char* first = code.data() + start;
  const char* last = code.data() + i;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || end != last) {
    throw LineError{std::string("bad number '") + std::string(first, last) + "' after " + letter};
  }
  return value;
}

void set_once(std::optional<double>& slot, double value, char letter) {
  if (slot) throw LineError{std::string(1, letter) + " given twice"};
  slot = value;
}

// Parses one line's code into `b` (reused from line to line: its lists keep their storage).
void parse_block(std::string_view code, char rotary, Block& b) {
  b.g.clear();
  b.m.clear();
  b.xyz = {};
  b.a = b.f = b.s = b.t = b.p = b.h = std::nullopt;
  b.unsupported.reset();
  std::size_t i = 0;
  while (i < code.size()) {
    const char c = upper(code[i]);
    if (is_space(c)) {
      ++i;
      continue;
    }
    if (!is_letter(c)) throw LineError{std::string("unexpected '") + code[i] + "'"};
    ++i;
    const double v = parse_number(code, i, c);
    if (c == rotary) {
      set_once(b.a, v, c);
      continue;
    }
    switch (c) {
      case 'G': b.g.push_back(v); break;
      case 'M': b.m.push_back(v); break;
      case 'X': set_once(b.xyz[0], v, c); break;
      case 'Y': set_once(b.xyz[1], v, c); break;
      case 'Z': set_once(b.xyz[2], v, c); break;
      case 'F': set_once(b.f, v, c); break;
      case 'S': set_once(b.s, v, c); break;
      case 'T': set_once(b.t, v, c); break;
      case 'P': set_once(b.p, v, c); break;
      case 'H': set_once(b.h, v, c); break;
      default:
        if (!b.unsupported) b.unsupported = c;
        break;
    }
  }
}

// A G or M number in tenths (G91.1 -> 911); -1 when it is not a whole number of tenths (or far
// beyond any code: no int holds it).
int tenths(double code) {
  if (!(std::abs(code) < 1e6)) return -1;
  const double t = std::round(code * 10.0);
  return std::abs(code * 10.0 - t) < 1e-6 ? static_cast<int>(t) : -1;
}

std::string code_name(char letter, double code) {
  std::ostringstream s;
  s << letter << code;
  return s.str();
}

// The reader's modal state between lines.
struct ReaderState {
  int motion = -1;  // 0: G0, 1: G1, -1: none (start, G80)
  Vec3 position = Vec3::Constant(unknown);
  double a = unknown;
  double feed = 0.0;
  int tool = 0, pending_tool = 0;
  bool spindle = false;
  bool metric_seen = false, absolute_seen = false, moved = false;
};

// Executes one line in the order RS274/NGC gives: feed, speed, tool select, change, spindle,
// coolant, modes, dwell, motion, stop. Returns false once the program ends.
bool execute(const Block& b, int line, ReaderState& st, GcodeProgramRead& read) {
  bool dwell = false, length_offset = false, modes_with_p = false;
  int motion = -1;
  for (const double g : b.g) {
    const int code = tenths(g);
    int new_motion = -1;
    switch (code) {
      case 0: new_motion = 0; break;
      case 10: new_motion = 1; break;
      case 20: case 30: throw LineError{"arcs (" + code_name('G', g) + ") are not supported"};
      case 40: dwell = true; break;
      case 170: case 400: case 490: case 540: case 940: case 911: break;
      case 200: throw LineError{"inch units (G20) are not supported: programs are in millimetres (G21)"};
      case 210: st.metric_seen = true; break;
      case 430: length_offset = true; break;
      case 640: modes_with_p = true; break;
      case 800: new_motion = -2; break;
      case 900: st.absolute_seen = true; break;
      case 910: throw LineError{"relative moves (G91) are not supported: programs are absolute (G90)"};
      default: throw LineError{code_name('G', g) + " is not supported"};
    }
    if (new_motion != -1) {
      if (motion != -1) throw LineError{"two motion codes on one line"};
      motion = new_motion;
    }
  }
  if (b.unsupported) throw LineError{std::string("word ") + *b.unsupported + " is not supported"};
  if (b.p && !dwell && !modes_with_p) throw LineError{"P without G4 or G64"};
  if (b.h && !length_offset) throw LineError{"H without G43"};
  if (dwell && (!b.p || *b.p < 0.0)) throw LineError{"G4 needs a dwell time P >= 0"};
  const bool axes = b.xyz[0] || b.xyz[1] || b.xyz[2] || b.a;
  if (dwell && axes) throw LineError{"G4 with axis words"};

  bool change = false, stop = false, spindle_on = false, spindle_off = false;
  for (const double m : b.m) {
    switch (tenths(m)) {
      case 0: break;  // pause for the operator
      case 20: case 300: stop = true; break;
      case 30: spindle_on = true; break;
      case 50: spindle_off = true; break;
      case 60: change = true; break;
      case 80: case 90: break;  // coolant does not change the moves
      default: throw LineError{code_name('M', m) + " is not supported"};
    }
  }
  if (spindle_on && spindle_off) throw LineError{"M3 and M5 on one line"};

  if (b.f) {
    if (*b.f <= 0.0) throw LineError{"feed F must be positive"};
    st.feed = *b.f;
  }
  if (b.s && *b.s < 0.0) throw LineError{"spindle speed S must not be negative"};
  if (b.t) {
    if (*b.t < 0.0 || *b.t != std::floor(*b.t) || *b.t > 99999.0)
      throw LineError{"tool number T must be a whole number from 0 to 99999"};
    st.pending_tool = static_cast<int>(*b.t);
  }
  if (change) {
    if (st.pending_tool == 0) throw LineError{"M6 without a tool (T)"};
    st.tool = st.pending_tool;
    st.spindle = false;  // every controller stops the spindle for a change
    read.tools.push_back(st.tool);
  }
  if (spindle_on) st.spindle = true;
  if (spindle_off) st.spindle = false;
  if (motion == -2) st.motion = -1;
  else if (motion != -1) st.motion = motion;

  if (axes) {
    if (st.motion < 0) throw LineError{"axis words without G0 or G1"};
    const bool linear = b.xyz[0] || b.xyz[1] || b.xyz[2];
    if (b.a && linear) throw LineError{"a move that turns the rotary axis and moves X, Y or Z at once"};
    if (st.motion == 1 && !(st.feed > 0.0)) throw LineError{"G1 without a feed (F)"};
    if (!st.moved) {
      st.moved = true;
      read.metric = st.metric_seen;
      read.absolute = st.absolute_seen;
    }
    if (b.a) {
      GcodeRotation r;
      r.from = st.a;
      r.to = *b.a;
      r.tip = st.position;
      r.tool = st.tool;
      r.line = line;
      r.before_move = read.moves.size();
      read.rotations.push_back(r);
      st.a = *b.a;
    } else {
      GcodeMove mv;
      mv.rapid = st.motion == 0;
      mv.from = st.position;
      for (int k = 0; k < 3; ++k) {
        if (b.xyz[k]) st.position[k] = *b.xyz[k];
      }
      mv.to = st.position;
      mv.a = st.a;
      mv.feed = mv.rapid ? 0.0 : st.feed;
      mv.tool = st.tool;
      mv.spindle = st.spindle;
      mv.line = line;
      read.moves.push_back(mv);
    }
  }
  if (stop) {
    read.ended = true;
    return false;
  }
  return true;
}

// Axes the program had not yet given a value take their first value: the tool is taken to start
// in line with its first position (an axis never programmed stays 0).
void fill_unknown(GcodeProgramRead& read) {
  Vec3 first = Vec3::Constant(unknown);
  double first_a = unknown;
  for (const GcodeMove& m : read.moves) {
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(first[k]) && !std::isnan(m.to[k])) first[k] = m.to[k];
    }
  }
  for (const GcodeRotation& r : read.rotations) {
    if (std::isnan(first_a)) first_a = r.to;
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(first[k]) && !std::isnan(r.tip[k])) first[k] = r.tip[k];
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (std::isnan(first[k])) first[k] = 0.0;
  }
  if (std::isnan(first_a)) first_a = 0.0;
  const auto fill = [&](Vec3& p) {
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(p[k])) p[k] = first[k];
    }
  };
  for (GcodeMove& m : read.moves) {
    fill(m.from);
    fill(m.to);
    if (std::isnan(m.a)) m.a = first_a;
  }
  for (GcodeRotation& r : read.rotations) {
    fill(r.tip);
    if (std::isnan(r.from)) r.from = first_a;
  }
}

}  // namespace

GcodeProgramRead parse_gcode(const std::string& text, const std::string& name, char rotary_letter) {
  const char rotary = upper(rotary_letter);
  GcodeProgramRead read;
  // nearly every line of a program is a move
  read.moves.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1);
  ReaderState st;
  Block block;
  std::string buffer;
  int number = 0;
  const std::string_view all(text);
  std::size_t at = 0;
  while (at < all.size()) {
    std::size_t end = all.find('\n', at);
    if (end == std::string_view::npos) end = all.size();
    std::string_view line = all.substr(at, end - at);
    at = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    try {
      const std::string_view code = strip_comments(line, buffer);
      const auto first = code.find_first_not_of(" \t");
      if (first == std::string_view::npos) continue;
      if (code[first] == '%' && code.find_first_not_of(" \t", first + 1) == std::string_view::npos) continue;
      parse_block(code, rotary, block);
      if (!execute(block, number, st, read)) break;
    } catch (const LineError& e) {
      throw InputError(name + ":" + std::to_string(number) + ": " + e.what);
    }
  }
  if (!st.moved) {
    read.metric = st.metric_seen;
    read.absolute = st.absolute_seen;
  }
  fill_unknown(read);
  return read;
}

GcodeProgramRead read_gcode(const std::filesystem::path& file, char rotary_letter) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError("cannot read " + file.string());
  std::string text;
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec) {
    text.resize(static_cast<std::size_t>(size));
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad() || ec) throw IoError("cannot read " + file.string());
  return parse_gcode(text, file.string(), rotary_letter);
}

}  // namespace rotomill
