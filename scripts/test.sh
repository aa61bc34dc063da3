#!/usr/bin/env bash
# The whole test suite on a fresh Debian machine: installs what it needs, builds, runs every test
# (C++ unit tests, Python protocol-peer and end-to-end tests) through CTest, then the Slicer module
# against real Slicer 5.2.2 (scripts/test-slicer.sh: MRML with SlicerOpenIGTLink and SlicerIGT, and
# the application with the extension and its package).
#
# NIR_HARDENING=1 (what .ci/run sets) adds the hardening stage (scripts/test-hardening.sh,
# docs/reliability.md): libFuzzer on every parser, the same suite under AddressSanitizer +
# UndefinedBehaviorSanitizer, the threaded tests under ThreadSanitizer, and a 3-minute soak of this
# build's nirtrack. The unit and Python tests then run once, in the sanitizer build, which checks
# everything this build would and more; this build keeps what needs optimised code: nirtrack for the
# soak, the module's logic, and the three tests that time or calibrate (bench, calibration, charuco).
# On a machine that builds the Slicer kit for the first time (about 45 minutes of both cores, once per
# machine) the hardening stage would take the run past 90 minutes: it is left to the next run, and
# this build runs every test instead (NIR_HARDENING_ON_FRESH_MACHINE=1 runs it anyway).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
suite_start=$(date +%s)
step() { echo "== test: $* ($(( $(date +%s) - suite_start )) s)"; }
step "install-deps.sh"
bash "$here/scripts/install-deps.sh"
build="${NIR_BUILD_DIR:-$here/build/test}"
hardening="${NIR_HARDENING:-0}"
optimised_only='^python_(bench|calibration|charuco)$'
mkdir -p "$build"
# The Slicer kit's MRML libraries, SlicerOpenIGTLink's and SlicerIGT's logic and a whole Slicer
# application (built once per machine, about 45 minutes on an idle 2-core machine; found in seconds
# after that) build in the background at nice 19, on what the compilers and tests below leave idle;
# the Slicer step at the end waits for them.
NIR_SLICER_BUILD_DIR="$build" NICE=19 NIR_SLICER_KITS_ONLY=1 bash "$here/scripts/test-slicer.sh" \
  >"$build/slicer-kits.log" 2>&1 &
slicer_kits=$!
trap 'kill "$slicer_kits" 2>/dev/null || true' EXIT
# Unity builds (16 sources per compiler run) take about a third less time on 2 cores; sources that
# cannot share a compiler run are listed in the top-level CMakeLists.txt.
step "optimised build"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16
# A cached kit is found in seconds; one still building after a minute is being built from its sources.
for _ in $(seq 60); do kill -0 "$slicer_kits" 2>/dev/null || break; sleep 1; done
if [ "$hardening" = 1 ] && kill -0 "$slicer_kits" 2>/dev/null && [ "${NIR_HARDENING_ON_FRESH_MACHINE:-0}" != 1 ]; then
  echo "test: this machine is building the Slicer kit for the first time (about 45 min of both cores, then cached);"
  echo "test: the hardening stage is left to the next run, and the optimised build runs every test now"
  hardening=0
fi
if [ "$hardening" = 1 ]; then
  cmake --build "$build" -j "$(nproc)" --target nirtrack
  (cd "$build" && ctest --output-on-failure -j "$(nproc)" --timeout 600 -R "$optimised_only")
else
  cmake --build "$build" -j "$(nproc)"
  (cd "$build" && ctest --output-on-failure -j "$(nproc)" --timeout 600)
fi
if [ "$hardening" = 1 ]; then
  step "hardening stage"
  NIR_HARDENING_SKIP_PYTEST="$optimised_only" NIR_SOAK_NIRTRACK="$build/Apps/nirtrack/nirtrack" \
    bash "$here/scripts/test-hardening.sh"
fi
# The Slicer module against real Slicer 5.2.2: its MRML libraries with SlicerOpenIGTLink's and
# SlicerIGT's logic, and the whole application (skipped, with a message, where the slicer-sdk folder
# is absent).
step "Slicer module"
wait "$slicer_kits" || { cat "$build/slicer-kits.log" >&2; echo "test: the Slicer kit did not build" >&2; exit 1; }
cat "$build/slicer-kits.log"
NIR_SLICER_BUILD_DIR="$build" NIR_SLICER_REUSE_BUILD=1 bash "$here/scripts/test-slicer.sh"
step "done"
