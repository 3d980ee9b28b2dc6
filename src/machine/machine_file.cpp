// RotoMill module "machine": reading the machine and tools files (JSON, schema in docs/machine.md).
// Every field is optional and the defaults fill in; a field the schema does not know is refused,
// so that a misspelt name is reported instead of silently leaving the default in place.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "machine/machine_detail.h"
#include "rotomill/errors.h"
#include "rotomill/machine.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <type_traits>
#include <variant>
#include <vector>

namespace rotomill {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Where a value sits: the file for every message, and the dotted path of its object.
struct Place {
  std::string file;
  std::string path;  // "" for the top level, else e.g. "tools.roughing"
  [[nodiscard]] std::string at(const std::string& key) const { return path.empty() ? key : path + "." + key; }
  [[nodiscard]] Place inside(const std::string& key) const { return {file, at(key)}; }
};

[[noreturn]] void refuse(const Place& place, const std::string& key, const std::string& problem) {
  throw UsageError(place.file + ": " + place.at(key) + ": " + problem);
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

json parse_file(const fs::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw IoError(name + ": cannot read: it is a directory");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError(name + ": cannot read: " + std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(name + ": cannot read: " + std::strerror(errno));
  try {
    return json::parse(text);
  } catch (const json::exception& error) {  // parse_error, and out_of_range for numbers like 1e400
    // nlohmann prefixes "[json.exception.parse_error.101] "; the rest is the useful part.
    std::string message = first_line(error.what());
    if (const auto end = message.find("] "); message.rfind("[json.exception", 0) == 0 && end != std::string::npos)
      message.erase(0, end + 2);
    throw UsageError(name + ": not a valid JSON file: " + message);
  }
}

void require_object(const json& value, const Place& place) {
  if (value.is_object()) return;
  const std::string where = place.path.empty() ? "the top level" : "'" + place.path + "'";
  throw UsageError(place.file + ": expected a JSON object at " + where + ", got " + value.type_name());
}

// Levenshtein distance, small enough for field names: powers the "did you mean" hint.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Refuses every member of `object` that is not in `known`, suggesting the closest known name.
void reject_unknown(const json& object, const Place& place, const std::vector<std::string>& known) {
  for (const auto& item : object.items()) {
    const std::string& key = item.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string message = place.file + ": unknown field '" + place.at(key) + "'";
    const auto closest = std::min_element(known.begin(), known.end(), [&](const std::string& a, const std::string& b) {
      return edit_distance(key, a) < edit_distance(key, b);
    });
    if (closest != known.end() && edit_distance(key, *closest) <= 3) message += " (did you mean '" + *closest + "'?)";
    throw UsageError(message);
  }
}

double get_number(const json& value, const Place& place, const std::string& key) {
  if (!value.is_number()) refuse(place, key, std::string("expected a number, got ") + value.type_name());
  return value.get<double>();
}

int get_int(const json& value, const Place& place, const std::string& key) {
  const double number = value.is_number() ? value.get<double>() : std::nan("");
  if (!value.is_number() || number != std::floor(number) || std::abs(number) > std::numeric_limits<int>::max())
    refuse(place, key, "expected a whole number, got " +
                           (value.is_number() ? machine_detail::number(number) : std::string(value.type_name())));
  return static_cast<int>(number);
}

std::string get_string(const json& value, const Place& place, const std::string& key) {
  if (!value.is_string()) refuse(place, key, std::string("expected a string, got ") + value.type_name());
  return value.get<std::string>();
}

// The plain fields of a struct, by their C++ names. Fields with their own encoding (a letter, an
// enum, nested objects) are read by hand next to the tables.
template <class T>
struct Field {
  const char* name;
  std::variant<double T::*, int T::*, std::string T::*> member;
};

template <class T>
void read_field(const json& value, const Field<T>& field, T& target, const Place& place) {
  std::visit(
      [&](auto member) {
        using Value = std::remove_reference_t<decltype(target.*member)>;
        if constexpr (std::is_same_v<Value, double>)
          target.*member = get_number(value, place, field.name);
        else if constexpr (std::is_same_v<Value, int>)
          target.*member = get_int(value, place, field.name);
        else
          target.*member = get_string(value, place, field.name);
      },
      field.member);
}

// Reads every member of `object` that is a field of the table; others are left to the caller.
template <class T, std::size_t N>
void read_fields(const json& object, const std::array<Field<T>, N>& fields, T& target, const Place& place) {
  for (const Field<T>& field : fields)
    if (const auto it = object.find(field.name); it != object.end()) read_field(*it, field, target, place);
}

template <class T, std::size_t N>
std::vector<std::string> names(const std::array<Field<T>, N>& fields, std::initializer_list<const char*> extra) {
  std::vector<std::string> all;
  for (const Field<T>& field : fields) all.emplace_back(field.name);
  all.insert(all.end(), extra.begin(), extra.end());
  return all;
}

const std::array<Field<Machine>, 14> machine_fields = {{
    {"name", &Machine::name},
    {"rotary_direction", &Machine::rotary_direction},
    {"travel_x", &Machine::travel_x},
    {"travel_y", &Machine::travel_y},
    {"travel_z", &Machine::travel_z},
    {"rapid_feed", &Machine::rapid_feed},
    {"max_feed", &Machine::max_feed},
    {"rotary_rapid", &Machine::rotary_rapid},
    {"safe_clearance", &Machine::safe_clearance},
    {"chuck_diameter", &Machine::chuck_diameter},
    {"chuck_length", &Machine::chuck_length},
    {"tailstock_diameter", &Machine::tailstock_diameter},
    {"tailstock_length", &Machine::tailstock_length},
    {"tool_change_z", &Machine::tool_change_z},
}};

const std::array<Field<ToolAssembly>, 12> tool_fields = {{
    {"number", &ToolAssembly::number},
    {"name", &ToolAssembly::name},
    {"diameter", &ToolAssembly::diameter},
    {"flutes", &ToolAssembly::flutes},
    {"flute_length", &ToolAssembly::flute_length},
    {"neck_diameter", &ToolAssembly::neck_diameter},
    {"neck_length", &ToolAssembly::neck_length},
    {"taper_length", &ToolAssembly::taper_length},
    {"shank_diameter", &ToolAssembly::shank_diameter},
    {"stick_out", &ToolAssembly::stick_out},
    {"holder_diameter", &ToolAssembly::holder_diameter},
    {"holder_length", &ToolAssembly::holder_length},
}};

const std::array<Field<CuttingData>, 6> cutting_fields = {{
    {"spindle_rpm", &CuttingData::spindle_rpm},
    {"feed", &CuttingData::feed},
    {"plunge_feed", &CuttingData::plunge_feed},
    {"step_down", &CuttingData::step_down},
    {"step_over", &CuttingData::step_over},
    {"ramp_angle_deg", &CuttingData::ramp_angle_deg},
}};

bool is_known_material(const std::string& material) {
  const std::vector<std::string> known = default_materials();
  return std::find(known.begin(), known.end(), material) != known.end();
}

std::string known_list() {
  std::string list;
  for (const std::string& m : default_materials()) list += (list.empty() ? "" : ", ") + m;
  return list;
}

enum class Role { roughing, finishing };

const ToolAssembly& role_of(const ToolSet& tools, Role role) {
  return role == Role::roughing ? tools.roughing : tools.finishing;
}

// One "materials" entry. A material the defaults know starts from its defaults; for another one
// there is nothing to start from, so every field must be given.
CuttingData read_cutting(const json& entry, const std::string& material, Role role, const Place& place) {
  require_object(entry, place);
  reject_unknown(entry, place, names(cutting_fields, {}));
  CuttingData data;
  if (is_known_material(material)) {
    data = role_of(default_tools(material), role).cutting;
  } else {
    for (const Field<CuttingData>& field : cutting_fields)
      if (!entry.contains(field.name))
        throw UsageError(place.file + ": " + place.path + ": missing '" + field.name + "' (the defaults know no '" +
                         material + "', so every field must be given)");
  }
  read_fields(entry, cutting_fields, data, place);
  return data;
}

// Reads one tool over `tool` (which holds the defaults). Returns whether the file gave cutting
// data for `material`.
bool read_tool(const json& object, ToolAssembly& tool, const std::string& material, Role role, const Place& place) {
  require_object(object, place);
  reject_unknown(object, place, names(tool_fields, {"kind", "materials"}));
  read_fields(object, tool_fields, tool, place);
  if (const auto it = object.find("kind"); it != object.end()) {
    const std::string kind = get_string(*it, place, "kind");
    if (kind == "flat")
      tool.kind = CutterKind::flat;
    else if (kind == "ball")
      tool.kind = CutterKind::ball;
    else
      refuse(place, "kind", "'" + kind + "' (flat or ball)");
  }
  bool found = false;
  if (const auto it = object.find("materials"); it != object.end()) {
    const Place materials = place.inside("materials");
    require_object(*it, materials);
    // Every entry is read, not only the one in use, so a mistake shows before that material is.
    for (const auto& [name, entry] : it->items()) {
      const CuttingData data = read_cutting(entry, name, role, materials.inside(name));
      if (name == material) {
        tool.cutting = data;
        found = true;
      }
    }
  }
  return found;
}

// The machine-independent checks of validate(): the Z travel and the maximum feed are the
// machine's, which is read from another file, so those two are checked where both are known.
Machine unlimited_machine() {
  Machine machine;
  machine.travel_z = std::numeric_limits<double>::infinity();
  machine.max_feed = std::numeric_limits<double>::infinity();
  return machine;
}

}  // namespace

Machine read_machine(const fs::path& file) {
  const json doc = parse_file(file);
  const Place top{file.string(), ""};
  require_object(doc, top);
  reject_unknown(doc, top, names(machine_fields, {"rotary_letter", "comment"}));
  Machine machine = default_machine();
  read_fields(doc, machine_fields, machine, top);
  if (const auto it = doc.find("rotary_letter"); it != doc.end()) {
    const std::string letter = get_string(*it, top, "rotary_letter");
    if (letter.size() != 1) refuse(top, "rotary_letter", "'" + letter + "' (one letter: A or B)");
    machine.rotary_letter = letter[0];
  }
  if (const auto it = doc.find("comment"); it != doc.end()) (void)get_string(*it, top, "comment");
  try {
    validate(machine);
  } catch (const UsageError& error) {
    throw UsageError(top.file + ": " + error.what());
  }
  return machine;
}

ToolSet read_tools(const fs::path& file, const std::string& material) {
  const json doc = parse_file(file);
  const Place top{file.string(), ""};
  require_object(doc, top);
  reject_unknown(doc, top, {"material", "tools", "comment"});
  if (const auto it = doc.find("comment"); it != doc.end()) (void)get_string(*it, top, "comment");
  // The caller's material wins; an empty one means "the file's, else wood" (docs/machine.md).
  std::string chosen = material;
  if (const auto it = doc.find("material"); it != doc.end()) {
    const std::string from_file = get_string(*it, top, "material");
    if (chosen.empty()) chosen = from_file;
  }
  if (chosen.empty()) chosen = "wood";

  const bool known = is_known_material(chosen);
  ToolSet tools = default_tools(known ? chosen : "wood");  // an unknown material still has the default geometry
  tools.material = chosen;
  bool has_cutting[2] = {known, known};
  if (const auto it = doc.find("tools"); it != doc.end()) {
    const Place place = top.inside("tools");
    require_object(*it, place);
    reject_unknown(*it, place, {"roughing", "finishing"});
    if (const auto rough = it->find("roughing"); rough != it->end())
      has_cutting[0] |= read_tool(*rough, tools.roughing, chosen, Role::roughing, place.inside("roughing"));
    if (const auto finish = it->find("finishing"); finish != it->end())
      has_cutting[1] |= read_tool(*finish, tools.finishing, chosen, Role::finishing, place.inside("finishing"));
  }
  for (const Role role : {Role::roughing, Role::finishing}) {
    if (has_cutting[role == Role::roughing ? 0 : 1]) continue;
    const std::string path = role == Role::roughing ? "tools.roughing" : "tools.finishing";
    throw UsageError(top.file + ": " + path + ": no cutting data for material '" + chosen + "' (give " + path +
                     ".materials." + chosen + "; the defaults know " + known_list() + ")");
  }
  try {
    validate(tools, unlimited_machine());
  } catch (const UsageError& error) {
    throw UsageError(top.file + ": " + error.what());
  }
  return tools;
}

}  // namespace rotomill
