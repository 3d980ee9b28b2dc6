// RotoMill module "machine": the machine, its held zones, and the tool assemblies the tool paths
// are planned for. Every tool is a revolved profile (cutter, neck, taper, shank, holder) whose
// sections the tool paths keep out of the material (toolpath.h) and the G-code simulation checks
// (simulation.h). Built-in defaults are the paper's set-up (a Stepcraft 2/840 with its rotary
// unit and an HF 500 W spindle); `--machine FILE` and `--tools FILE` replace them (JSON, schema in
// docs/machine.md, examples in data/machine.json and data/tools.json).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rotomill {

enum class CutterKind { flat, ball };

// Feeds and speeds of one tool in one material.
struct CuttingData {
  double spindle_rpm = 18000.0;  // rev/min (S word)
  double feed = 1200.0;          // mm/min, cutting moves
  double plunge_feed = 300.0;    // mm/min, moves that go down into material (ramps, plunges)
  double step_down = 1.0;        // mm, roughing: depth of each z level
  double step_over = 1.2;        // mm, roughing: distance between neighbouring passes (finishing takes it from the scallop)
  double ramp_angle_deg = 5.0;   // degrees from the horizontal: entries descend at most this steeply
};

// A cutter in its holder, as it sticks out of the spindle. Heights are measured from the tip up.
struct ToolAssembly {
  int number = 1;                  // T word and tool-table entry
  std::string name;                // comment in the programs and the setup sheet
  CutterKind kind = CutterKind::flat;
  double diameter = 3.0;           // mm, cutting diameter
  int flutes = 2;
  double flute_length = 12.0;      // mm from the tip: the only section that may touch material
  double neck_diameter = 0.0;      // mm; 0 = no neck (the taper or shank starts above the flutes)
  double neck_length = 0.0;        // mm from the tip to the end of the neck (>= flute_length when there is a neck)
  double taper_length = 0.0;       // mm over which the section below widens to the shank (0 = a step)
  double shank_diameter = 3.0;     // mm
  double stick_out = 25.0;         // mm from the tip to the holder's face
  double holder_diameter = 20.0;   // mm (collet nut)
  double holder_length = 40.0;     // mm above the stick-out (the spindle nose above is counted in it)
  CuttingData cutting;             // for the chosen material
  [[nodiscard]] double radius() const { return 0.5 * diameter; }
  [[nodiscard]] double length() const { return stick_out + holder_length; }  // tip to the top of the holder, mm
};

// One section of a tool's revolved profile: heights z0 < z1 above the tip, radius from r0 at z0
// to r1 at z1 (linear; the ball's rounding is the cutter's own profile, not a section's).
struct ProfileSection {
  double z0 = 0.0, z1 = 0.0;  // mm above the tip
  double r0 = 0.0, r1 = 0.0;  // mm
  bool cutting = false;       // the flutes: may touch material (not the target)
  std::string part;           // "cutter", "neck", "taper", "shank" or "holder"
  [[nodiscard]] double max_radius() const { return r0 > r1 ? r0 : r1; }
};
// The sections from the tip up, covering [0, tool.length()] without gaps. Requires a valid tool.
[[nodiscard]] std::vector<ProfileSection> tool_profile(const ToolAssembly& tool);

// The least lean (degrees from the milling direction) of a wall that the whole assembly clears
// with its tip at the wall's foot: every section wider than the cutter must stay inside the cone
// the wall leaves, (r - cutter radius) <= height x tan(lean) along it. 0 when no section is wider.
[[nodiscard]] double wall_angle_needed_deg(const ToolAssembly& tool);

// A zone no part of a tool may enter: a cylinder about the rotary axis (machine frame, X).
struct HeldZone {
  std::string name;            // "chuck" or "tailstock"
  double x_min = 0.0, x_max = 0.0;  // mm, machine frame
  double radius = 0.0;         // mm
};

struct Machine {
  std::string name = "Stepcraft 2/840 with rotary unit, HF 500 W spindle";
  char rotary_letter = 'A';          // the controller's letter of the rotation about X: A (or B)
  int rotary_direction = 1;          // +1: a positive angle turns the part right-handed about +X; -1: the other way
  double travel_x = 578.0;           // mm, travel limits of the linear axes
  double travel_y = 838.0;
  double travel_z = 140.0;
  double rapid_feed = 3000.0;        // mm/min, G0 speed used for time estimates
  double max_feed = 3000.0;          // mm/min, no feed is programmed above this
  double rotary_rapid = 3600.0;      // degrees/min, A moves
  double safe_clearance = 5.0;       // mm above the stock's radius (sides) or top face (ends): retracts and rotations happen there
  double chuck_diameter = 80.0;      // mm, the chuck (and its jaws) at the -X end of the stock
  double chuck_length = 40.0;        // mm beyond the stock's -X face
  double tailstock_diameter = 30.0;  // mm, the tailstock centre at the +X end
  double tailstock_length = 50.0;    // mm beyond the stock's +X face
  double tool_change_z = 0.0;        // mm above the safe height where tool changes happen (0: at the safe height)
};

// The chuck and tailstock zones for a stock of `stock_length` along X centred at the origin whose
// ends are held over `held_length` (the plan's stock margin): each zone is the fixture cylinder
// beyond the stock face joined with the held stock (|x| > stock_length / 2 - held_length, up to
// the stock radius). Returns, in order, chuck fixture, chuck-held stock, tailstock fixture,
// tailstock-held stock.
[[nodiscard]] std::vector<HeldZone> held_zones(const Machine& machine, double stock_length, double stock_diameter,
                                               double held_length);

// The tools a plan uses: T1 roughs, T2 finishes.
struct ToolSet {
  std::string material = "wood";  // the material whose feeds and speeds were taken
  ToolAssembly roughing;          // T1
  ToolAssembly finishing;         // T2
};

// Built-in defaults (the set-up; docs/machine.md gives the values and their sources).
[[nodiscard]] Machine default_machine();
// T1: 3 mm flat end mill, 2 flutes, flute 12 mm, 3 mm shank, stick-out 25 mm, 20 x 40 mm holder.
// T2: 1 mm ball end mill, 2 flutes, flute 3 mm, neck 0.95 mm to 8 mm, tapered to a 3 mm shank,
// stick-out 20 mm, same holder. Feeds and speeds for `material`: "wood", "foam" or "wax".
[[nodiscard]] ToolSet default_tools(const std::string& material = "wood");
// Names of the materials the defaults know.
[[nodiscard]] std::vector<std::string> default_materials();

// Reads a machine file (JSON): every field optional, the defaults fill in. Throws UsageError
// (exit 2) naming the file and the field for a bad value or an unknown field, IoError if unreadable.
[[nodiscard]] Machine read_machine(const std::filesystem::path& file);
// Reads a tools file (JSON) for `material` (empty: the file's "material", else wood): fields not
// given keep the defaults. Throws as read_machine.
[[nodiscard]] ToolSet read_tools(const std::filesystem::path& file, const std::string& material = "");

// Throws UsageError naming the field ("tools T2 holder_diameter: ...") when a value cannot be:
// negative or zero lengths and diameters, a neck shorter than the flutes, a holder narrower than
// the shank, a shank narrower than the neck, a tool longer than the Z travel, feeds above the
// machine's maximum, a rotary letter other than A or B.
void validate(const Machine& machine);
void validate(const ToolAssembly& tool, const Machine& machine, const std::string& what);
void validate(const ToolSet& tools, const Machine& machine);

// "T2 1 mm ball end mill, flute 3, neck 0.95 to 8, shank 3, stick-out 20, holder 20 x 40" style line.
[[nodiscard]] std::string describe(const ToolAssembly& tool);

}  // namespace rotomill
