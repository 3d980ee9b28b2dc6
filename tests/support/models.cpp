// SPDX-License-Identifier: GPL-3.0-or-later
#include "support/models.h"

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <vector>
#include <unistd.h>

namespace rotomill::test {

std::filesystem::path shared_models_dir() {
  const std::filesystem::path dir(ROTOMILL_SHARED_MODELS_DIR);
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::filesystem::path{};
}

std::vector<std::string> shared_model_names() {
  std::vector<std::string> names;
  const auto dir = shared_models_dir();
  if (dir.empty()) return names;
  for (const char* name : {"kitten", "moai", "3holes", "david", "BU"})
    if (std::filesystem::exists(dir / (std::string(name) + ".obj"))) names.emplace_back(name);
  return names;
}

std::filesystem::path bundled_kitten() { return std::filesystem::path(ROTOMILL_DATA_DIR) / "kitten.obj"; }

namespace {

// The directories this test process made, removed when it ends (a plan with programs is a few
// hundred MB: a machine that runs the suite again and again would fill its disk), unless
// ROTOMILL_KEEP_TEST_DIRS is set, to look at what a test wrote.
class TempDirs {
 public:
  ~TempDirs() {
    if (std::getenv("ROTOMILL_KEEP_TEST_DIRS")) return;
    for (const auto& dir : dirs_) {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  }
  void add(const std::filesystem::path& dir) {
    const std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};

TempDirs& temp_dirs() {
  static TempDirs dirs;
  return dirs;
}

}  // namespace

std::filesystem::path fresh_temp_dir(const std::string& name) {
  static std::atomic<int> counter{0};
  const auto dir = std::filesystem::temp_directory_path() /
                   ("rotomill-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  temp_dirs().add(dir);
  return dir;
}

}  // namespace rotomill::test
