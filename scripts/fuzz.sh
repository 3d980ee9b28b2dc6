#!/usr/bin/env bash
# Fuzzes every reader with libFuzzer (the build-san/ tree of scripts/sanitize.sh: clang, ASan,
# UBSan), SECONDS_PER_TARGET each (default 600), one target after the other on one core. The
# inputs that reach new code are merged into tests/fuzz/corpus/<target>/ (kept in git, replayed
# by the unit suite); a crash, leak or timeout is saved under tests/fuzz/crashers/<target>/ and
# the run fails.
# Usage: scripts/fuzz.sh [target...]   (targets: mesh ply_properties gcode machine_files plan_json)
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SAN_BUILD:-build-san}
SECONDS_PER_TARGET=${SECONDS_PER_TARGET:-600}
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(mesh ply_properties gcode machine_files plan_json)
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DROTOMILL_FUZZ=ON -DROTOMILL_BUILD_BENCH=OFF \
  > "$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log"; exit 1; }
cmake --build "$BUILD" -j "${JOBS:-2}" --target $(printf 'fuzz_%s ' "${targets[@]}")
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp}
status=0
for t in "${targets[@]}"; do
  work=$(mktemp -d)
  crashers=tests/fuzz/crashers/$t
  mkdir -p "$crashers"
  echo "fuzz: $t for ${SECONDS_PER_TARGET} s" >&2
  if ! "$BUILD/tests/fuzz_$t" "$work" "tests/fuzz/corpus/$t" -max_total_time="$SECONDS_PER_TARGET" \
      -timeout=10 -rss_limit_mb=2048 -max_len=65536 -artifact_prefix="$crashers/" -print_final_stats=1 \
      > "$BUILD/fuzz_$t.log" 2>&1; then
    echo "fuzz: $t FAILED, see $BUILD/fuzz_$t.log and $crashers/" >&2
    tail -30 "$BUILD/fuzz_$t.log" >&2
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|cov:" "$BUILD/fuzz_$t.log" | tail -3 >&2 || true
  # keep only the inputs that add coverage to what is kept
  "$BUILD/tests/fuzz_$t" -merge=1 "tests/fuzz/corpus/$t" "$work" > "$BUILD/fuzz_${t}_merge.log" 2>&1 || true
  rm -rf "$work"
  rmdir "$crashers" 2>/dev/null || true
done
exit $status
