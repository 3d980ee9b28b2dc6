// RotoMill module "machine": the revolved profile of a tool assembly, the built-in tools with their
// feeds and speeds per material, and the one-line description used in programs and setup sheets.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "machine/machine_detail.h"
#include "rotomill/errors.h"
#include "rotomill/machine.h"

#include <algorithm>
#include <cmath>

namespace rotomill {
namespace {

using machine_detail::number;

// Feeds and speeds from a chip load, so that the numbers in the table below read as a cutter
// maker's chart does: feed = rpm x flutes x chip load. Feeds are rounded to whole mm/min, which
// keeps the JSON examples exact. `plunge_share` is the fraction of the feed used going down:
// the end of a small cutter cuts poorly and packs chips, so it gets a third to a half.
CuttingData from_chip_load(double rpm, int flutes, double chip_load_mm, double plunge_share, double step_down,
                           double step_over, double ramp_angle_deg) {
  CuttingData data;
  data.spindle_rpm = rpm;
  data.feed = std::round(rpm * flutes * chip_load_mm);
  data.plunge_feed = std::round(data.feed * plunge_share);
  data.step_down = step_down;
  data.step_over = step_over;
  data.ramp_angle_deg = ramp_angle_deg;
  return data;
}

// Both default cutters have two flutes; the chip loads below assume it.
constexpr int default_flutes = 2;

struct MaterialDefaults {
  const char* name;
  CuttingData roughing;   // T1, 3 mm flat
  CuttingData finishing;  // T2, 1 mm ball
};

// The reasoning behind every number is in docs/machine.md ("Feeds and speeds"). Arguments: rpm,
// flutes, chip load (mm/tooth), plunge share, step-down, step-over, ramp angle. T2's step-over (40%
// of D, as T1's) does not set its finishing raster, which comes from the scallop (toolpath.h).
const std::vector<MaterialDefaults>& material_table() {
  static const std::vector<MaterialDefaults> table = {
      // Hardwood / MDF: modest chip loads, since a 3 mm and a 1 mm cutter on a light gantry
      // deflect and break long before the 500 W spindle runs out of power.
      {"wood", from_chip_load(18000, default_flutes, 0.035, 1.0 / 3.0, 1.0, 1.2, 5.0),
       from_chip_load(20000, default_flutes, 0.012, 1.0 / 3.0, 0.3, 0.4, 3.0)},
      // Polyurethane tooling board: soft and uniform, so thicker chips and deeper levels; a lower
      // speed keeps the feed under the machine's 3000 mm/min at that chip load.
      {"foam", from_chip_load(16000, default_flutes, 0.07, 0.5, 2.0, 1.2, 10.0),
       from_chip_load(18000, default_flutes, 0.025, 0.5, 0.5, 0.4, 5.0)},
      // Machinable wax: melts and re-welds onto the cutter when it is rubbed, so a low speed with
      // a real chip carries the heat away.
      {"wax", from_chip_load(12000, default_flutes, 0.06, 0.5, 1.5, 1.2, 8.0),
       from_chip_load(14000, default_flutes, 0.025, 0.5, 0.4, 0.4, 5.0)},
  };
  return table;
}

std::string known_materials_list() {
  std::string list;
  for (const MaterialDefaults& m : material_table()) list += (list.empty() ? "" : ", ") + std::string(m.name);
  return list;
}

}  // namespace

std::vector<ProfileSection> tool_profile(const ToolAssembly& tool) {
  std::vector<ProfileSection> sections;
  // Everything below the holder's face ends there: a neck and taper longer than the stick-out
  // (which validate() refuses) are cut off at it rather than pushed into the holder, so the
  // profile still covers [0, length()] without gaps or overlaps.
  const double face = tool.stick_out;
  double z = 0.0;
  auto add = [&](double z_end, double r0, double r1, bool cutting, const char* part) {
    const double z1 = std::min(z_end, face);
    if (!(z1 > z)) return;
    if (z_end > z1) r1 = r0 + (r1 - r0) * (z1 - z) / (z_end - z);  // the radius where the taper is cut off
    sections.push_back({z, z1, r0, r1, cutting, part});
    z = z1;
  };
  const double shank_radius = 0.5 * tool.shank_diameter;
  add(tool.flute_length, tool.radius(), tool.radius(), true, "cutter");
  double below_taper = tool.radius();
  if (tool.neck_diameter > 0.0) {
    below_taper = 0.5 * tool.neck_diameter;
    add(tool.neck_length, below_taper, below_taper, false, "neck");
  }
  if (tool.taper_length > 0.0) add(z + tool.taper_length, below_taper, shank_radius, false, "taper");
  add(face, shank_radius, shank_radius, false, "shank");
  const double holder_radius = 0.5 * tool.holder_diameter;
  if (tool.holder_length > 0.0)
    sections.push_back({face, tool.length(), holder_radius, holder_radius, false, "holder"});
  return sections;
}

std::vector<std::string> default_materials() {
  std::vector<std::string> names;
  for (const MaterialDefaults& m : material_table()) names.emplace_back(m.name);
  return names;
}

ToolSet default_tools(const std::string& material) {
  const auto& table = material_table();
  const auto found = std::find_if(table.begin(), table.end(),
                                  [&](const MaterialDefaults& m) { return material == m.name; });
  if (found == table.end())
    throw UsageError("material: unknown '" + material + "' (known: " + known_materials_list() + ")");

  ToolSet tools;
  tools.material = material;

  ToolAssembly& rough = tools.roughing;
  rough.number = 1;
  rough.name = "roughing 3 mm flat end mill";
  rough.kind = CutterKind::flat;
  rough.diameter = 3.0;
  rough.flutes = default_flutes;
  rough.flute_length = 12.0;
  rough.shank_diameter = 3.0;
  rough.stick_out = 40.0;  // long series (75 mm overall): 25 mm cannot reach the paper's side steps (docs/machine.md)
  rough.holder_diameter = 20.0;
  rough.holder_length = 40.0;
  rough.cutting = found->roughing;

  ToolAssembly& finish = tools.finishing;
  finish.number = 2;
  finish.name = "finishing 1 mm ball end mill";
  finish.kind = CutterKind::ball;
  finish.diameter = 1.0;
  finish.flutes = default_flutes;
  finish.flute_length = 3.0;
  finish.neck_diameter = 0.95;
  finish.neck_length = 8.0;
  finish.taper_length = 6.0;
  finish.shank_diameter = 3.0;
  finish.stick_out = 40.0;  // long-reach ball on a 3 mm shank: kitten's side steps need 37-38 mm
  finish.holder_diameter = 20.0;
  finish.holder_length = 40.0;
  finish.cutting = found->finishing;
  return tools;
}

std::string describe(const ToolAssembly& tool) {
  std::string line = "T";
  line += std::to_string(tool.number);
  line += " " + number(tool.diameter) + " mm ";
  line += tool.kind == CutterKind::ball ? "ball" : "flat";
  line += " end mill, flute " + number(tool.flute_length);
  if (tool.neck_diameter > 0.0) line += ", neck " + number(tool.neck_diameter) + " to " + number(tool.neck_length);
  if (tool.taper_length > 0.0) line += ", taper " + number(tool.taper_length);
  line += ", shank " + number(tool.shank_diameter) + ", stick-out " + number(tool.stick_out) + ", holder " +
          number(tool.holder_diameter) + " x " + number(tool.holder_length);
  return line;
}

double wall_angle_needed_deg(const ToolAssembly& tool) {
  const double cutter = tool.radius();
  double lean = 0.0;
  for (const ProfileSection& s : tool_profile(tool)) {
    if (s.cutting) continue;
    // (r(z) - cutter) / z is monotone along a straight section: its ends bound it
    for (const auto& [z, r] : {std::pair{s.z0, s.r0}, std::pair{s.z1, s.r1}}) {
      if (r <= cutter + 1e-12) continue;
      lean = std::max(lean, z > 0.0 ? std::atan2(r - cutter, z) * 180.0 / M_PI : 90.0);
    }
  }
  return lean;
}

}  // namespace rotomill
