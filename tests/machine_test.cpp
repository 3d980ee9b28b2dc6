// Tests of the machine module: tool profiles, held zones, validation and the machine and tools files.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/machine.h"

#include <gtest/gtest.h>

#include <unistd.h>  // getpid: temp names that parallel test processes do not share

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

namespace rotomill {
namespace {

namespace fs = std::filesystem;

// --- helpers ---------------------------------------------------------------------------------

void expect_same(const CuttingData& a, const CuttingData& b) {
  EXPECT_EQ(a.spindle_rpm, b.spindle_rpm);
  EXPECT_EQ(a.feed, b.feed);
  EXPECT_EQ(a.plunge_feed, b.plunge_feed);
  EXPECT_EQ(a.step_down, b.step_down);
  EXPECT_EQ(a.step_over, b.step_over);
  EXPECT_EQ(a.ramp_angle_deg, b.ramp_angle_deg);
}

void expect_same(const ToolAssembly& a, const ToolAssembly& b) {
  EXPECT_EQ(a.number, b.number);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.diameter, b.diameter);
  EXPECT_EQ(a.flutes, b.flutes);
  EXPECT_EQ(a.flute_length, b.flute_length);
  EXPECT_EQ(a.neck_diameter, b.neck_diameter);
  EXPECT_EQ(a.neck_length, b.neck_length);
  EXPECT_EQ(a.taper_length, b.taper_length);
  EXPECT_EQ(a.shank_diameter, b.shank_diameter);
  EXPECT_EQ(a.stick_out, b.stick_out);
  EXPECT_EQ(a.holder_diameter, b.holder_diameter);
  EXPECT_EQ(a.holder_length, b.holder_length);
  expect_same(a.cutting, b.cutting);
}

void expect_same(const ToolSet& a, const ToolSet& b) {
  EXPECT_EQ(a.material, b.material);
  expect_same(a.roughing, b.roughing);
  expect_same(a.finishing, b.finishing);
}

void expect_same(const Machine& a, const Machine& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.rotary_letter, b.rotary_letter);
  EXPECT_EQ(a.rotary_direction, b.rotary_direction);
  EXPECT_EQ(a.travel_x, b.travel_x);
  EXPECT_EQ(a.travel_y, b.travel_y);
  EXPECT_EQ(a.travel_z, b.travel_z);
  EXPECT_EQ(a.rapid_feed, b.rapid_feed);
  EXPECT_EQ(a.max_feed, b.max_feed);
  EXPECT_EQ(a.rotary_rapid, b.rotary_rapid);
  EXPECT_EQ(a.safe_clearance, b.safe_clearance);
  EXPECT_EQ(a.chuck_diameter, b.chuck_diameter);
  EXPECT_EQ(a.chuck_length, b.chuck_length);
  EXPECT_EQ(a.tailstock_diameter, b.tailstock_diameter);
  EXPECT_EQ(a.tailstock_length, b.tailstock_length);
  EXPECT_EQ(a.tool_change_z, b.tool_change_z);
}

// The message of the UsageError `action` throws ("" and a test failure if it throws nothing).
std::string usage_message(const std::function<void()>& action) {
  try {
    action();
  } catch (const UsageError& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected a UsageError";
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A file under the test temp dir, named after the test and the process.
fs::path write_temp(const std::string& name, const std::string& text) {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path path = fs::path(testing::TempDir()) /
                        ("machine_test_" + std::to_string(getpid()) + "_" + info->name() + "_" + name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const fs::path data_dir = ROTOMILL_DATA_DIR;

// Invariants every profile has: starts at the tip, ends at the holder's top, no gaps or overlaps,
// the flutes first and only there, radii positive, the holder last.
void expect_valid_profile(const ToolAssembly& tool) {
  const std::vector<ProfileSection> sections = tool_profile(tool);
  ASSERT_GE(sections.size(), 2u);
  EXPECT_EQ(sections.front().z0, 0.0);
  EXPECT_EQ(sections.back().z1, tool.length());
  EXPECT_EQ(sections.front().part, "cutter");
  EXPECT_EQ(sections.back().part, "holder");
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const ProfileSection& s = sections[i];
    EXPECT_LT(s.z0, s.z1) << s.part;
    EXPECT_GT(s.r0, 0.0) << s.part;
    EXPECT_GT(s.r1, 0.0) << s.part;
    EXPECT_EQ(s.cutting, i == 0) << s.part;
    if (i > 0) {
      EXPECT_EQ(s.z0, sections[i - 1].z1) << s.part;
    }
  }
}

void expect_section(const ProfileSection& s, const std::string& part, double z0, double z1, double r0, double r1) {
  EXPECT_EQ(s.part, part);
  EXPECT_DOUBLE_EQ(s.z0, z0) << part;
  EXPECT_DOUBLE_EQ(s.z1, z1) << part;
  EXPECT_DOUBLE_EQ(s.r0, r0) << part;
  EXPECT_DOUBLE_EQ(s.r1, r1) << part;
}

// --- profiles --------------------------------------------------------------------------------

TEST(ToolProfile, DefaultsAreContiguousAndCoverTheLength) {
  for (const std::string& material : default_materials()) {
    const ToolSet tools = default_tools(material);
    expect_valid_profile(tools.roughing);
    expect_valid_profile(tools.finishing);
  }
  // Variants: a taper straight off the flutes, a neck without taper, a neck as long as the flutes.
  ToolAssembly taper_only = default_tools().roughing;
  taper_only.diameter = 2.0;
  taper_only.flute_length = 6.0;
  taper_only.taper_length = 4.0;
  expect_valid_profile(taper_only);
  ToolAssembly neck_only = default_tools().finishing;
  neck_only.taper_length = 0.0;
  expect_valid_profile(neck_only);
  ToolAssembly flush_neck = default_tools().finishing;
  flush_neck.neck_length = flush_neck.flute_length;
  expect_valid_profile(flush_neck);
}

TEST(ToolProfile, RoughingRadii) {
  const std::vector<ProfileSection> s = tool_profile(default_tools().roughing);
  ASSERT_EQ(s.size(), 3u);
  expect_section(s[0], "cutter", 0, 12, 1.5, 1.5);
  EXPECT_TRUE(s[0].cutting);
  expect_section(s[1], "shank", 12, 40, 1.5, 1.5);
  expect_section(s[2], "holder", 40, 80, 10, 10);
  EXPECT_EQ(s[2].max_radius(), 10.0);
}

TEST(ToolProfile, FinishingRadii) {
  const std::vector<ProfileSection> s = tool_profile(default_tools().finishing);
  ASSERT_EQ(s.size(), 5u);
  expect_section(s[0], "cutter", 0, 3, 0.5, 0.5);
  expect_section(s[1], "neck", 3, 8, 0.475, 0.475);
  expect_section(s[2], "taper", 8, 14, 0.475, 1.5);
  expect_section(s[3], "shank", 14, 40, 1.5, 1.5);
  expect_section(s[4], "holder", 40, 80, 10, 10);
  EXPECT_EQ(s[2].max_radius(), 1.5);
}

TEST(ToolProfile, WallAngleNeededIsTheSteepestSectionBeyondTheCutter) {
  // The default finisher: its holder (radius 10 at 40 mm) over the ball's 0.5; the taper's top
  // (1.5 at 14 mm) needs less; the neck is thinner than the ball and needs nothing.
  EXPECT_NEAR(wall_angle_needed_deg(default_tools().finishing), std::atan2(9.5, 40.0) * 180.0 / M_PI, 1e-9);
  EXPECT_NEAR(wall_angle_needed_deg(default_tools().roughing), std::atan2(8.5, 40.0) * 180.0 / M_PI, 1e-9);
  // A short stick-out and a fat shank: the shank's foot decides.
  ToolAssembly tool;
  tool.diameter = 2.0;
  tool.flute_length = 4.0;
  tool.shank_diameter = 6.0;
  tool.stick_out = 30.0;
  tool.holder_diameter = 12.0;
  EXPECT_NEAR(wall_angle_needed_deg(tool), std::atan2(2.0, 4.0) * 180.0 / M_PI, 1e-9);
  // No section wider than the cutter: any wall will do.
  tool.shank_diameter = 2.0;
  tool.holder_diameter = 2.0;
  EXPECT_EQ(wall_angle_needed_deg(tool), 0.0);
}

TEST(ToolProfile, TaperBeyondTheStickOutIsClippedAndRefused) {
  ToolAssembly tool = default_tools().finishing;
  tool.stick_out = 11.0;  // neck to 8, taper to 14: the taper is cut off at 11, half way
  expect_valid_profile(tool);
  const std::vector<ProfileSection> s = tool_profile(tool);
  ASSERT_EQ(s.size(), 4u);
  expect_section(s[2], "taper", 8, 11, 0.475, 0.475 + 0.5 * (1.5 - 0.475));
  expect_section(s[3], "holder", 11, 51, 10, 10);
  EXPECT_TRUE(contains(usage_message([&] { validate(tool, default_machine(), "tools T2"); }), "tools T2 stick_out"));
}

TEST(ToolDescription, ReadsLikeASetupSheet) {
  EXPECT_EQ(describe(default_tools().roughing),
            "T1 3 mm flat end mill, flute 12, shank 3, stick-out 40, holder 20 x 40");
  EXPECT_EQ(describe(default_tools().finishing),
            "T2 1 mm ball end mill, flute 3, neck 0.95 to 8, taper 6, shank 3, stick-out 40, holder 20 x 40");
}

// --- defaults --------------------------------------------------------------------------------

TEST(Defaults, AreValidAndWithinTheMachine) {
  const Machine machine = default_machine();
  validate(machine);
  for (const std::string& material : default_materials()) {
    const ToolSet tools = default_tools(material);
    EXPECT_EQ(tools.material, material);
    validate(tools, machine);
    for (const ToolAssembly* tool : {&tools.roughing, &tools.finishing}) {
      EXPECT_LE(tool->cutting.feed, machine.max_feed) << material;
      // The HF 500 W spindle turns 3,000-20,000 rpm.
      EXPECT_GE(tool->cutting.spindle_rpm, 3000.0) << material;
      EXPECT_LE(tool->cutting.spindle_rpm, 20000.0) << material;
      EXPECT_LT(tool->cutting.plunge_feed, tool->cutting.feed) << material;
    }
    EXPECT_NEAR(tools.roughing.cutting.step_over, 0.4 * tools.roughing.diameter, 0.05 * tools.roughing.diameter);
    EXPECT_GE(tools.roughing.cutting.step_down, tools.roughing.diameter / 3.0 - 1e-9);
  }
  EXPECT_NEAR(default_tools("wood").roughing.cutting.step_down, 1.0, 1e-12);
  EXPECT_GT(default_tools("foam").roughing.cutting.step_down, default_tools("wood").roughing.cutting.step_down);
  EXPECT_GT(default_tools("wax").roughing.cutting.step_down, default_tools("wood").roughing.cutting.step_down);
}

TEST(Defaults, UnknownMaterialNamesItAndTheKnownOnes) {
  const std::string message = usage_message([] { (void)default_tools("steel"); });
  EXPECT_TRUE(contains(message, "'steel'")) << message;
  for (const char* known : {"wood", "foam", "wax"}) EXPECT_TRUE(contains(message, known)) << message;
}

// --- held zones ------------------------------------------------------------------------------

TEST(HeldZones, For88mmStock) {
  const Machine machine = default_machine();  // chuck 80 x 40, tailstock 30 x 50
  const std::vector<HeldZone> zones = held_zones(machine, 88.0, 40.0, 6.0);
  ASSERT_EQ(zones.size(), 4u);
  auto expect_zone = [](const HeldZone& z, const std::string& name, double x_min, double x_max, double radius) {
    EXPECT_EQ(z.name, name);
    EXPECT_DOUBLE_EQ(z.x_min, x_min) << name;
    EXPECT_DOUBLE_EQ(z.x_max, x_max) << name;
    EXPECT_DOUBLE_EQ(z.radius, radius) << name;
  };
  expect_zone(zones[0], "chuck", -84, -44, 40);
  expect_zone(zones[1], "chuck", -44, -38, 20);
  expect_zone(zones[2], "tailstock", 44, 94, 15);
  expect_zone(zones[3], "tailstock", 38, 44, 20);
}

TEST(HeldZones, NoHeldStockWithoutAMargin) {
  const std::vector<HeldZone> zones = held_zones(default_machine(), 88.0, 40.0, 0.0);
  ASSERT_EQ(zones.size(), 2u);
  EXPECT_EQ(zones[0].name, "chuck");
  EXPECT_EQ(zones[1].name, "tailstock");
  EXPECT_FALSE(usage_message([] { (void)held_zones(default_machine(), 88.0, 40.0, 50.0); }).empty());
}

// --- validation ------------------------------------------------------------------------------

// Each mutation of a default tool must be refused with a message naming the tool and the field.
TEST(Validation, ToolErrorsNameTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* expected;  // part of the message
    std::function<void(ToolAssembly&)> change;
    bool finishing = false;
  };
  const std::vector<Case> cases = {
      {"tools T1 flute_length: -1 mm", [](ToolAssembly& t) { t.flute_length = -1.0; }},
      {"tools T1 holder_length: 0 mm", [](ToolAssembly& t) { t.holder_length = 0.0; }},
      {"tools T1 diameter: nan", [&](ToolAssembly& t) { t.diameter = nan; }},
      {"tools T1 holder_diameter: 2 mm is narrower than the shank (3 mm)",
       [](ToolAssembly& t) { t.holder_diameter = 2.0; }},
      {"tools T1 length (stick_out + holder_length): 180 mm is longer than machine travel_z (140 mm)",
       [](ToolAssembly& t) { t.holder_length = 140.0; }},
      {"tools T2 neck_length: 2 mm is shorter than the flutes (3 mm)", [](ToolAssembly& t) { t.neck_length = 2.0; },
       true},
      {"tools T2 neck_diameter: 1.2 mm is wider than the cutter (1 mm)",
       [](ToolAssembly& t) { t.neck_diameter = 1.2; }, true},
      {"tools T2 shank_diameter: 0.9 mm is narrower than the neck (0.95 mm)",
       [](ToolAssembly& t) { t.shank_diameter = 0.9; }, true},
      {"tools T1 neck_length: 8 mm without a neck_diameter", [](ToolAssembly& t) { t.neck_length = 8.0; }},
      {"tools T1 cutting.feed: 4000 mm/min is above machine max_feed (3000 mm/min)",
       [](ToolAssembly& t) { t.cutting.feed = 4000.0; }},
      {"tools T1 cutting.plunge_feed", [](ToolAssembly& t) { t.cutting.plunge_feed = 3500.0; }},
      {"tools T1 cutting.spindle_rpm: 0 rev/min", [](ToolAssembly& t) { t.cutting.spindle_rpm = 0.0; }},
      {"tools T1 cutting.step_over: 4 mm is wider than the cutter (3 mm)",
       [](ToolAssembly& t) { t.cutting.step_over = 4.0; }},
      {"tools T1 cutting.step_down: 13 mm is deeper than the flutes", [](ToolAssembly& t) { t.cutting.step_down = 13.0; }},
      {"tools T1 cutting.ramp_angle_deg: 90 degrees", [](ToolAssembly& t) { t.cutting.ramp_angle_deg = 90.0; }},
      {"tools T1 cutting.ramp_angle_deg: 0 degrees", [](ToolAssembly& t) { t.cutting.ramp_angle_deg = 0.0; }},
      {"tools T1 flutes: 0", [](ToolAssembly& t) { t.flutes = 0; }},
      {"tools T2 flute_length: 0.3 mm is shorter than the ball's radius", [](ToolAssembly& t) { t.flute_length = 0.3; },
       true},
  };
  for (const Case& c : cases) {
    ToolSet tools = default_tools();
    c.change(c.finishing ? tools.finishing : tools.roughing);
    const std::string message = usage_message([&] { validate(tools, default_machine()); });
    EXPECT_TRUE(contains(message, c.expected)) << "expected '" << c.expected << "' in '" << message << "'";
    EXPECT_FALSE(contains(message, "\n")) << message;
  }
}

TEST(Validation, SameNumberTwiceIsRefused) {
  ToolSet tools = default_tools();
  tools.finishing.number = 1;
  EXPECT_TRUE(contains(usage_message([&] { validate(tools, default_machine()); }), "tools T1 number"));
}

TEST(Validation, MachineErrorsNameTheField) {
  Machine machine = default_machine();
  machine.rotary_letter = 'C';
  EXPECT_EQ(usage_message([&] { validate(machine); }), "machine rotary_letter: 'C' (A or B)");
  machine = default_machine();
  machine.travel_z = -5.0;
  EXPECT_TRUE(contains(usage_message([&] { validate(machine); }), "machine travel_z: -5 mm"));
  machine = default_machine();
  machine.rotary_direction = 0;
  EXPECT_TRUE(contains(usage_message([&] { validate(machine); }), "machine rotary_direction"));
  machine = default_machine();
  machine.safe_clearance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(contains(usage_message([&] { validate(machine); }), "machine safe_clearance"));
  machine = default_machine();
  machine.rotary_letter = 'B';
  validate(machine);  // the other letter some controllers use
}

// --- files -----------------------------------------------------------------------------------

TEST(MachineFiles, DataExamplesEqualTheDefaults) {
  expect_same(read_machine(data_dir / "machine.json"), default_machine());
  for (const std::string& material : default_materials())
    expect_same(read_tools(data_dir / "tools.json", material), default_tools(material));
  // No material from the caller: the file's ("wood").
  expect_same(read_tools(data_dir / "tools.json", ""), default_tools("wood"));
}

TEST(MachineFiles, EmptyObjectsGiveTheDefaults) {
  expect_same(read_machine(write_temp("machine.json", "{}")), default_machine());
  expect_same(read_tools(write_temp("tools.json", "{}"), "foam"), default_tools("foam"));
  expect_same(read_tools(write_temp("tools_material.json", R"({"material": "wax"})"), ""), default_tools("wax"));
}

TEST(MachineFiles, PartialMachineKeepsTheOtherDefaults) {
  const Machine machine = read_machine(write_temp("machine.json", R"({"travel_z": 180, "rotary_letter": "B"})"));
  EXPECT_EQ(machine.travel_z, 180.0);
  EXPECT_EQ(machine.rotary_letter, 'B');
  EXPECT_EQ(machine.travel_x, default_machine().travel_x);
}

TEST(MachineFiles, TypoFieldIsRejected) {
  const fs::path file =
      write_temp("tools.json", R"({"tools": {"roughing": {"flute_lenght": 10}}})");
  const std::string message = usage_message([&] { (void)read_tools(file); });
  EXPECT_TRUE(contains(message, file.string() + ": unknown field 'tools.roughing.flute_lenght'")) << message;
  EXPECT_TRUE(contains(message, "did you mean 'flute_length'")) << message;
  const fs::path machine = write_temp("machine.json", R"({"travel_zz": 10})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_machine(machine); }), "unknown field 'travel_zz'"));
  const fs::path cutting =
      write_temp("cutting.json", R"({"tools": {"finishing": {"materials": {"wood": {"feedrate": 10}}}}})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_tools(cutting); }),
                       "unknown field 'tools.finishing.materials.wood.feedrate'"));
}

TEST(MachineFiles, BrokenJsonIsRejectedWithTheFileNamed) {
  const fs::path file = write_temp("broken.json", "{\"tools\": {\"roughing\": {\"diameter\": 3");
  const std::string message = usage_message([&] { (void)read_tools(file); });
  EXPECT_EQ(message.rfind(file.string() + ": not a valid JSON file: ", 0), 0u) << message;
  EXPECT_FALSE(contains(message, "\n")) << message;
  const fs::path machine = write_temp("machine.json", "travel_z = 140\n");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_machine(machine); }), machine.string() + ": not a valid JSON"));
  const fs::path array = write_temp("array.json", "[1, 2]");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_machine(array); }), "expected a JSON object"));
}

TEST(MachineFiles, WrongTypesNameTheFieldAndTheFile) {
  const fs::path file = write_temp("tools.json", R"({"tools": {"roughing": {"diameter": "3"}}})");
  const std::string message = usage_message([&] { (void)read_tools(file); });
  EXPECT_EQ(message, file.string() + ": tools.roughing.diameter: expected a number, got string");
  const fs::path flutes = write_temp("flutes.json", R"({"tools": {"roughing": {"flutes": 2.5}}})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_tools(flutes); }), "tools.roughing.flutes: expected a whole number"));
  const fs::path kind = write_temp("kind.json", R"({"tools": {"finishing": {"kind": "bull"}}})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_tools(kind); }), "tools.finishing.kind: 'bull' (flat or ball)"));
  const fs::path letter = write_temp("letter.json", R"({"rotary_letter": "AB"})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_machine(letter); }), "rotary_letter"));
}

TEST(MachineFiles, BadValuesAreValidatedWithTheFileNamed) {
  const fs::path machine = write_temp("machine.json", R"({"rotary_letter": "C"})");
  EXPECT_EQ(usage_message([&] { (void)read_machine(machine); }),
            machine.string() + ": machine rotary_letter: 'C' (A or B)");
  const fs::path tools = write_temp("tools.json", R"({"tools": {"finishing": {"holder_diameter": 2}}})");
  EXPECT_EQ(usage_message([&] { (void)read_tools(tools); }),
            tools.string() + ": tools T2 holder_diameter: 2 mm is narrower than the shank (3 mm)");
}

TEST(MachineFiles, MaterialOverride) {
  const fs::path file = write_temp("tools.json", R"({"tools": {"roughing": {"materials": {"wood": {"feed": 1000}}}}})");
  const ToolSet tools = read_tools(file, "wood");
  CuttingData expected = default_tools("wood").roughing.cutting;
  expected.feed = 1000.0;
  expect_same(tools.roughing.cutting, expected);
  expect_same(tools.finishing, default_tools("wood").finishing);
  // The wood entry does not touch the foam numbers.
  expect_same(read_tools(file, "foam"), default_tools("foam"));
}

TEST(MachineFiles, UnknownMaterial) {
  // Neither tool has data for it: refused, naming the material and where to put it.
  const fs::path none = write_temp("none.json", "{}");
  const std::string message = usage_message([&] { (void)read_tools(none, "acrylic"); });
  EXPECT_TRUE(contains(message, "no cutting data for material 'acrylic'")) << message;
  EXPECT_TRUE(contains(message, "tools.roughing.materials.acrylic")) << message;

  // A material the defaults do not know needs every field.
  const std::string full = R"({"spindle_rpm": 16000, "feed": 800, "plunge_feed": 200, "step_down": 0.5,
                               "step_over": 0.1, "ramp_angle_deg": 2})";
  const fs::path given = write_temp("given.json", R"({"tools": {"roughing": {"materials": {"acrylic": )" + full +
                                                      R"(}}, "finishing": {"materials": {"acrylic": )" + full + "}}}}");
  const ToolSet tools = read_tools(given, "acrylic");
  EXPECT_EQ(tools.material, "acrylic");
  EXPECT_EQ(tools.roughing.cutting.feed, 800.0);
  EXPECT_EQ(tools.finishing.cutting.ramp_angle_deg, 2.0);
  EXPECT_EQ(tools.roughing.diameter, default_tools().roughing.diameter);

  const fs::path partial =
      write_temp("partial.json", R"({"tools": {"roughing": {"materials": {"acrylic": {"feed": 800}}}}})");
  EXPECT_TRUE(contains(usage_message([&] { (void)read_tools(partial, "acrylic"); }),
                       "tools.roughing.materials.acrylic: missing 'spindle_rpm'"));
}

TEST(MachineFiles, UnreadableFileIsAnIoError) {
  const fs::path missing = fs::path(testing::TempDir()) / "machine_test_no_such_file.json";
  EXPECT_THROW((void)read_machine(missing), IoError);
  EXPECT_THROW((void)read_tools(fs::path(testing::TempDir())), IoError);
}

}  // namespace
}  // namespace rotomill
