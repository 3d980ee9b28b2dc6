#!/usr/bin/env bash
# Builds the library and the tests of the parallel stages with ThreadSanitizer (clang, build-tsan/)
# and runs them; any data race reported fails the run. Not part of `make test` (a third build).
# Needs a oneTBB built with -fsanitize=thread to be clean: with Debian's, the scheduler's
# synchronisation inside libtbb.so is invisible, so every hand-off of a task (a parallel_for
# body reading what its caller wrote before it) is reported (tests/tsan_debian_tbb.supp takes
# away only the reports inside TBB's own code). TSAN_TBB=PREFIX uses a oneTBB installed there instead, e.g. one
# built from Debian's own source package:
#   apt-get source onetbb   (a deb-src line for bookworm)
#   cmake -S oneTBB-2021.8.0 -B b -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#     -DTBB_SANITIZE=thread -DTBB_TEST=OFF -DTBBMALLOC_BUILD=OFF -DCMAKE_INSTALL_PREFIX=PREFIX
#   cmake --build b && cmake --install b
# Usage: scripts/tsan.sh [gtest filter]
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${TSAN_BUILD:-build-tsan}
JOBS=${JOBS:-2}
tests=(toolpath_test simulation_test fabrication_test segmentation_test saliency_test visibility_test details_test)
extra=()
if [ -n "${TSAN_TBB:-}" ]; then
  extra=(-DCMAKE_PREFIX_PATH="$TSAN_TBB" -DTBB_DIR="$TSAN_TBB/lib/cmake/TBB")
  export LD_LIBRARY_PATH="$TSAN_TBB/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
fi
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DROTOMILL_TSAN=ON -DROTOMILL_BUILD_BENCH=OFF "${extra[@]}" \
  > "$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log"; exit 1; }
cmake --build "$BUILD" -j "$JOBS" --target "${tests[@]}"
supp=$PWD/tests/tsan_debian_tbb.supp
[ -n "${TSAN_TBB:-}" ] && supp=$PWD/tests/tsan.supp
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$supp}
status=0
for t in "${tests[@]}"; do
  echo "tsan: $t" >&2
  "$BUILD/tests/$t" --gtest_filter="${1:-*}" > "$BUILD/$t.log" 2>&1 || { echo "tsan: $t FAILED" >&2; grep -A30 "WARNING: ThreadSanitizer" "$BUILD/$t.log" | head -60 >&2; status=1; }
done
exit $status
