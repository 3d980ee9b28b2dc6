// Access to the real test models in ../shared/models (skipped with a visible message if absent).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rotomill::test {

// Directory of the shared models, or empty if it does not exist.
std::filesystem::path shared_models_dir();
// Names (without .obj) of the shared models that exist: kitten, moai, 3holes, david, BU.
std::vector<std::string> shared_model_names();
// The bundled demo model data/kitten.obj.
std::filesystem::path bundled_kitten();
// A fresh empty temporary directory for one test, removed when the test process ends (unless
// ROTOMILL_KEEP_TEST_DIRS is set).
std::filesystem::path fresh_temp_dir(const std::string& name);

}  // namespace rotomill::test

// Skips the current gtest with a visible message when the shared models are missing.
#define ROTOMILL_REQUIRE_SHARED_MODELS()                                                      \
  do {                                                                                        \
    if (::rotomill::test::shared_models_dir().empty())                                        \
      GTEST_SKIP() << "../shared/models not found: real-model test skipped";                  \
  } while (0)
