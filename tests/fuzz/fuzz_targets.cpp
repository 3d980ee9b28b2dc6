// SPDX-License-Identifier: GPL-3.0-or-later
#include "fuzz_targets.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/machine.h"
#include "rotomill/post.h"
#include "rotomill/simulation.h"

#include <filesystem>
#include <fstream>
#include <string_view>
#include <unistd.h>

namespace rotomill::fuzz {
namespace {

namespace fs = std::filesystem;

// A directory of this process's own for the readers that take a path, removed at exit.
struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("rotomill-fuzz-" + std::to_string(::getpid()));
  Scratch() { fs::create_directories(dir); }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const fs::path& scratch() {
  static const Scratch scratch;
  return scratch.dir;
}

fs::path put(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const fs::path path = scratch() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

std::string_view bytes(const std::uint8_t* data, std::size_t size) { return {reinterpret_cast<const char*>(data), size}; }

void mesh(const std::uint8_t* data, std::size_t size) {
  static const char* const names[] = {"in.obj", "in.stl", "in.ply", "in.off", "in.3mf", "in"};
  if (size == 0) return;
  std::vector<std::string> warnings;
  (void)parse_mesh(bytes(data + 1, size - 1), names[data[0] % 6], &warnings);
}

void ply_properties(const std::uint8_t* data, std::size_t size) {
  const fs::path path = put("in.ply", data, size);
  try {
    (void)read_ply_vertex_property(path, "deviation");
  } catch (const InputError&) {
  }
  (void)read_ply_face_int_property(path, "chart");
}

void gcode(const std::uint8_t* data, std::size_t size) {
  (void)parse_gcode(std::string(bytes(data, size)), "in.ngc", 'A');
}

void machine_files(const std::uint8_t* data, std::size_t size) {
  const fs::path path = put("in.json", data, size);
  try {
    (void)read_tools(path);
  } catch (const Error& e) {
    if (e.exit_code() == ExitCode::internal) throw;
  }
  (void)read_machine(path);
}

void plan_json(const std::uint8_t* data, std::size_t size) {
  const fs::path dir = scratch() / "plan";
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "plan.json", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  (void)read_plan_for_verify(dir);
}

}  // namespace

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"mesh", mesh}, {"ply_properties", ply_properties}, {"gcode", gcode},
      {"machine_files", machine_files}, {"plan_json", plan_json}};
  return all;
}

bool run_guarded(const Target& target, const std::uint8_t* data, std::size_t size, std::string& what) {
  try {
    target.run(data, size);
  } catch (const Error& e) {
    if (e.exit_code() != ExitCode::internal) return true;
    what = std::string("internal error: ") + e.what();
    return false;
  } catch (const std::exception& e) {
    what = std::string("foreign exception: ") + e.what();
    return false;
  }
  return true;
}

}  // namespace rotomill::fuzz
