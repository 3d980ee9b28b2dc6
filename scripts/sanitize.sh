#!/usr/bin/env bash
# Builds the library and the modules' unit tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (clang, the same tree as the fuzzers: build-san/) and runs them
# (ctest label "sanitize"). Any report fails the run: UBSan stops at the first finding, ASan at
# the first bad access or leak.
# Usage: scripts/sanitize.sh [ctest arguments...]
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SAN_BUILD:-build-san}
JOBS=${JOBS:-2}
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DROTOMILL_FUZZ=ON -DROTOMILL_BUILD_BENCH=OFF \
  > "$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log"; exit 1; }
# the modules' test programs (label "sanitize") and the fuzzers; not the CLI's, report's or
# regression's
targets=(io_test mesh_test prefilter_test visibility_test axis_test placement_test saliency_test
  segmentation_test charts_test boundary_smoothing_test details_test fabrication_test simulation_test
  machine_test toolpath_test post_test fuzz_replay_test
  fuzz_mesh fuzz_ply_properties fuzz_gcode fuzz_machine_files fuzz_plan_json)
cmake --build "$BUILD" -j "$JOBS" --target "${targets[@]}"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The segmentation of the shared models (minutes each under ASan) stays in the default suite;
# the small shapes made in code take the same paths here.
cd "$BUILD" && ctest -L sanitize -E 'RealModels|BundledKitten' --output-on-failure -j "$JOBS" --timeout 1500 "$@"
