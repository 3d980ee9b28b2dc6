#!/usr/bin/env bash
# Installs the Debian 12 packages RotoMill needs to build and test. Idempotent: quiet and quick
# when everything is present; uses sudo only when not root.
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libeigen3-dev libembree-dev libtbb-dev libmaxflow-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev
  linuxcnc-uspace  # /usr/bin/rs274, LinuxCNC's standalone G-code interpreter: post_test reads the programs with it
  libjs-three libmeshoptimizer-dev zlib1g-dev  # the report: three.js bundled into report.html, display meshes, PNG
  lib3mf-dev  # 3MF input
  libgoogle-perftools-dev  # tcmalloc_minimal, the programs' allocator (CMakeLists.txt)
  libopenvdb-dev  # --repair: the outer envelope of self-intersecting or overlapping inputs
  chromium  # report_test opens report.html in headless Chromium
  clang libclang-rt-14-dev  # scripts/sanitize.sh and scripts/fuzz.sh: ASan, UBSan, libFuzzer
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
