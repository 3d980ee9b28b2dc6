// One libFuzzer program per target: compiled with ROTOMILL_FUZZ_TARGET set to the target's name.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "fuzz_targets.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

const rotomill::fuzz::Target& the_target() {
  static const rotomill::fuzz::Target* found = [] {
    for (const auto& t : rotomill::fuzz::targets())
      if (std::strcmp(t.name, ROTOMILL_FUZZ_TARGET) == 0) return &t;
    std::fprintf(stderr, "no fuzz target %s\n", ROTOMILL_FUZZ_TARGET);
    std::abort();
  }();
  return *found;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string what;
  if (!rotomill::fuzz::run_guarded(the_target(), data, size, what)) {
    std::fprintf(stderr, "%s\n", what.c_str());
    std::abort();
  }
  return 0;
}
