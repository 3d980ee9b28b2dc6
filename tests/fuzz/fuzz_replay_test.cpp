// Replays the kept fuzzing corpus (tests/fuzz/corpus/<target>/) and every crasher ever found
// (tests/fuzz/crashers/<target>/) through the fuzzed readers: each input either reads or gives
// one of RotoMill's input errors. The corpus is what libFuzzer grew from the seeds
// (scripts/fuzz.sh); a crasher stays here after its fix.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "fuzz_targets.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace rotomill::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs_of(const std::string& kind, const std::string& target) {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(ROTOMILL_FUZZ_DIR) / kind / target;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

class FuzzReplay : public testing::TestWithParam<Target> {};

TEST_P(FuzzReplay, EveryKeptInputReadsOrIsAnInputError) {
  const Target& target = GetParam();
  std::vector<fs::path> files = inputs_of("corpus", target.name);
  ASSERT_FALSE(files.empty()) << "no corpus for " << target.name;
  for (const fs::path& crasher : inputs_of("crashers", target.name)) files.push_back(crasher);
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string what;
    EXPECT_TRUE(run_guarded(target, reinterpret_cast<const std::uint8_t*>(data.data()), data.size(), what))
        << file << ": " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay, testing::ValuesIn(targets()),
                         [](const testing::TestParamInfo<Target>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rotomill::fuzz
