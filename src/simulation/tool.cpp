// SPDX-License-Identifier: GPL-3.0-or-later
// Tool model: cutter shapes, option parsing, and the height-map grid shared by the envelope code.
#include "rotomill/errors.h"
#include "rotomill/simulation.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rotomill {
namespace {

// Parses a positive finite number, or throws UsageError mentioning `what`.
double positive_number(const std::string& text, const std::string& what) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value) || value <= 0.0)
    throw UsageError(what + ": '" + text + "' is not a positive number");
  return value;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!text.empty() && text.back() == sep) parts.emplace_back();
  return parts;
}

}  // namespace

Tool parse_tool(const std::string& spec, Tool tool) {
  const std::vector<std::string> parts = split(spec, ':');
  if (parts.size() < 2 || parts.size() > 3)
    throw UsageError("--tool: '" + spec + "' is not KIND:DIAMETER[:FLUTE_LENGTH] (e.g. ball:1, flat:3, ball:1:25)");
  if (parts[0] == "ball") tool.shape = CutterShape::ball;
  else if (parts[0] == "flat") tool.shape = CutterShape::flat;
  else throw UsageError("--tool: unknown cutter kind '" + parts[0] + "' (ball or flat)");
  tool.diameter = positive_number(parts[1], "--tool diameter");
  if (parts.size() == 3) tool.flute_length = positive_number(parts[2], "--tool flute length");
  return tool;
}

Tool parse_holder(const std::string& spec, Tool tool) {
  if (spec == "none" || spec == "0") {
    tool.holder_diameter = 0.0;
    tool.holder_length = 0.0;
    return tool;
  }
  const std::vector<std::string> parts = split(spec, 'x');
  if (parts.size() != 2) throw UsageError("--holder: '" + spec + "' is not DIAMETERxLENGTH (e.g. 20x40) or none");
  tool.holder_diameter = positive_number(parts[0], "--holder diameter");
  tool.holder_length = positive_number(parts[1], "--holder length");
  return tool;
}

double cutter_profile(const Tool& tool, double rho) {
  if (tool.shape == CutterShape::flat) return 0.0;
  const double r = tool.radius();
  return r - std::sqrt(std::max(0.0, r * r - rho * rho));
}

std::string describe(const Tool& tool) {
  char text[160];
  if (tool.holder_diameter > 0.0)
    std::snprintf(text, sizeof text, "%s:%g:%g holder %gx%g", tool.shape == CutterShape::ball ? "ball" : "flat",
                  tool.diameter, tool.flute_length, tool.holder_diameter, tool.holder_length);
  else
    std::snprintf(text, sizeof text, "%s:%g:%g no holder", tool.shape == CutterShape::ball ? "ball" : "flat",
                  tool.diameter, tool.flute_length);
  return text;
}

HeightMap make_height_map(double xmin, double xmax, double ymin, double ymax, double spacing) {
  HeightMap map;
  map.spacing = spacing;
  const long i0 = static_cast<long>(std::floor(xmin / spacing)), i1 = static_cast<long>(std::ceil(xmax / spacing));
  const long j0 = static_cast<long>(std::floor(ymin / spacing)), j1 = static_cast<long>(std::ceil(ymax / spacing));
  map.x0 = static_cast<double>(i0) * spacing;
  map.y0 = static_cast<double>(j0) * spacing;
  map.nx = static_cast<int>(std::max(2L, i1 - i0 + 1));
  map.ny = static_cast<int>(std::max(2L, j1 - j0 + 1));
  map.z.assign(static_cast<std::size_t>(map.nx) * map.ny, HeightMap::empty);
  return map;
}

}  // namespace rotomill
