#!/usr/bin/env bash
# The whole test suite on a fresh Debian machine: installs what it needs, builds, runs every test
# (C++ unit tests, Python protocol-peer and end-to-end tests) through CTest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install-deps.sh"
build="${NIR_BUILD_DIR:-$here/build/test}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$(nproc)"
cd "$build"
ctest --output-on-failure -j "$(nproc)" --timeout 600
# The Slicer module against real Slicer 5.2.2 MRML libraries and headers (skipped, with a message,
# where the slicer-sdk folder is absent).
bash "$here/scripts/test-slicer.sh"
# NIR_HARDENING=1: then the hardening stage (fuzzing, ASan+UBSan, TSan) and a
# 3-minute soak of the program just built (docs/reliability.md).
if [ "${NIR_HARDENING:-0}" = 1 ]; then
  bash "$here/scripts/test-hardening.sh"
  NIRTRACK="$build/Apps/nirtrack/nirtrack" bash "$here/scripts/soak.sh" --minutes "${NIR_SOAK_MINUTES:-3}"
fi
