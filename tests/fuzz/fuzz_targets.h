// The fuzzed entry points: each takes arbitrary bytes and must either succeed or throw one of
// RotoMill's input errors (exit codes 2 and 3); a crash, a hang or any other exception is a
// finding. libFuzzer calls them from tests/fuzz/fuzz_main.cpp; the unit suite replays the kept
// corpus through them (fuzz_replay_test.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rotomill::fuzz {

struct Target {
  const char* name;                              // also the corpus directory tests/fuzz/corpus/<name>
  void (*run)(const std::uint8_t*, std::size_t);  // throws only what the target allows through
};

// mesh: the mesh readers (every format, the name's extension chosen by the first byte);
// ply_properties: the per-vertex and per-face PLY property readers of verify and the report;
// gcode: the G-code reader of verify --gcode and the report;
// machine_files: --tools and --machine files;
// plan_json: the plan reader of verify.
[[nodiscard]] const std::vector<Target>& targets();

// Runs `target` on the bytes; returns false when it threw something no input may cause (an
// internal error or a foreign exception), with its message in `what`.
bool run_guarded(const Target& target, const std::uint8_t* data, std::size_t size, std::string& what);

}  // namespace rotomill::fuzz
