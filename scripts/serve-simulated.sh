#!/usr/bin/env bash
# The main job on a fresh Debian machine: installs, builds, and runs the simulated tracker serving
# OpenIGTLink on 127.0.0.1:18944 until interrupted. Extra arguments go to `nirtrack serve`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install-deps.sh"
build="${NIR_BUILD_DIR:-$here/build/release}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DNIR_BUILD_TESTS=OFF
cmake --build "$build" -j "$(nproc)" --target nirtrack
exec "$build/Apps/nirtrack/nirtrack" serve "$@"
