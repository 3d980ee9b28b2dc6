# SPDX-License-Identifier: GPL-3.0-or-later
add_library(rotomill_test_support STATIC support/shapes.cpp support/hard_cases.cpp support/models.cpp support/rs274.cpp support/cli.cpp)
target_include_directories(rotomill_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotomill_test_support PUBLIC rotomill::rotomill GTest::gtest nlohmann_json::nlohmann_json)
target_compile_definitions(rotomill_test_support PUBLIC
  ROTOMILL_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models"
  ROTOMILL_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  ROTOMILL_CLI_PATH="$<TARGET_FILE:rotomill_cli>")

include(GoogleTest)
# One test program per module: tests/<stage>_test.cpp, ctest label "unit" (the default suite).
function(rotomill_add_test name)
  set(label unit)
  if(ARGC GREATER 1)
    set(label ${ARGV1})
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    add_executable(${name} ${name}.cpp)
  else()
    add_executable(${name} regression/${name}.cpp)
  endif()
  target_link_libraries(${name} PRIVATE rotomill_test_support GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  # In a sanitized build the modules' unit tests are labelled "sanitize" instead (the suite
  # scripts/sanitize.sh runs); the CLI's, which start the program many times over, are not.
  if(ROTOMILL_SANITIZE AND label STREQUAL "unit" AND NOT name STREQUAL "cli_test")
    set(label sanitize)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()

rotomill_add_test(io_test)
# 3MF test packages are made with lib3mf's own writer.
target_link_libraries(io_test PRIVATE lib3mf::lib3mf)
rotomill_add_test(mesh_test)
rotomill_add_test(prefilter_test)
rotomill_add_test(visibility_test)
rotomill_add_test(axis_test)
rotomill_add_test(placement_test)
rotomill_add_test(saliency_test)
target_link_libraries(saliency_test PRIVATE TBB::tbb)
rotomill_add_test(segmentation_test)
rotomill_add_test(charts_test)
# The rescue's stages are private to the stage (src/charts/cleanup_detail.h).
target_include_directories(charts_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
rotomill_add_test(boundary_smoothing_test)
rotomill_add_test(details_test)
# The nearest-point queries are private to the stage (src/details/nearest_distance.h); CGAL's AABB
# tree is the independent reference.
target_include_directories(details_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(details_test PRIVATE CGAL::CGAL TBB::tbb)
rotomill_add_test(cli_test)
add_dependencies(cli_test rotomill_cli)
# The long real-model regression (label "regression"), run by `make test` after the unit suite.
rotomill_add_test(real_models_test regression)
rotomill_add_test(fabrication_test)
# The stock chain's fallback is private to the stage (src/fabrication/stock_chain.h).
target_include_directories(fabrication_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
rotomill_add_test(booleans_test)
target_include_directories(booleans_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
rotomill_add_test(simulation_test)
target_link_libraries(simulation_test PRIVATE TBB::tbb)
add_dependencies(simulation_test rotomill_cli)
rotomill_add_test(machine_test)
rotomill_add_test(toolpath_test)
target_include_directories(toolpath_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
rotomill_add_test(post_test)
# The report's tests are named report_test.* so that `ctest -R report` selects them.
add_executable(report_test report_test.cpp)
target_link_libraries(report_test PRIVATE rotomill_test_support GTest::gtest_main)
target_compile_options(report_test PRIVATE -Wall -Wextra)
# The pictures are decoded with the module's own PNG reader (src/report/png.h).
target_include_directories(report_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
add_dependencies(report_test rotomill_cli)
gtest_discover_tests(report_test TEST_PREFIX report_test. DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# Fuzzing (tests/fuzz): the fuzzed entry points, the replay of the kept corpus in the unit suite,
# and with ROTOMILL_FUZZ one libFuzzer program per target (scripts/fuzz.sh runs them).
add_library(rotomill_fuzz_targets STATIC fuzz/fuzz_targets.cpp)
target_link_libraries(rotomill_fuzz_targets PUBLIC rotomill::rotomill)
add_executable(fuzz_replay_test fuzz/fuzz_replay_test.cpp)
target_link_libraries(fuzz_replay_test PRIVATE rotomill_fuzz_targets GTest::gtest_main)
target_compile_definitions(fuzz_replay_test PRIVATE ROTOMILL_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz")
target_compile_options(fuzz_replay_test PRIVATE -Wall -Wextra)
if(ROTOMILL_SANITIZE)
  gtest_discover_tests(fuzz_replay_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sanitize)
else()
  gtest_discover_tests(fuzz_replay_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endif()
if(ROTOMILL_FUZZ)
  foreach(target mesh ply_properties gcode machine_files plan_json)
    add_executable(fuzz_${target} fuzz/fuzz_main.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE ROTOMILL_FUZZ_TARGET="${target}")
    target_link_libraries(fuzz_${target} PRIVATE rotomill_fuzz_targets)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
