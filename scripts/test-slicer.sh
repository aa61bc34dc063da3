#!/usr/bin/env bash
# The Slicer layer on real Slicer 5.2.2 code (slicer-sdk, docs/slicer.md): builds the MRML libraries
# once per machine (or reuses them), configures this project against them, builds the module logic
# (TrackerModule/Logic, with Slicer's own macros) and its Testing/Cxx tests, runs them against a real
# vtkMRMLScene with ctest, checks that the logic library loads no OpenIGTLink library, and
# type-checks every TrackerModule .cxx against Slicer's, CTK's and vtkAddon's headers.
# Without the SDK folder it says so and exits 0 (the Slicer layer is then not tested).
#   NIR_SLICER_SDK        the slicer-sdk folder (default: ../shared/slicer-sdk beside the project)
#   NIR_SLICER_BUILD_DIR  build folder (default: build/slicer-mrml)
#   NIR_SLICER_REUSE_BUILD=1  NIR_SLICER_BUILD_DIR is an existing build of the project (scripts/test.sh
#                         passes its own): add the MRML libraries to it instead of configuring afresh
#   NIR_SLICER_LIBRARIES_ONLY=1  only build (or find) the MRML libraries, then stop (scripts/test.sh
#                         starts this early in the background; NICE sets build-mrml.sh's niceness)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
start=$(date +%s)

sdk="${NIR_SLICER_SDK:-}"
if [[ -z "$sdk" ]]; then
  sdk="$here/../shared/slicer-sdk"
  if [[ ! -d "$sdk" ]] && common=$(git -C "$here" rev-parse --path-format=absolute --git-common-dir 2>/dev/null); then
    sdk="$(dirname "$(dirname "$common")")/shared/slicer-sdk"   # a git worktree: beside the main checkout
  fi
fi
if [[ ! -x "$sdk/build-mrml.sh" || ! -x "$sdk/check.sh" ]]; then
  echo "test-slicer: skipped: no Slicer SDK (build-mrml.sh, check.sh) at $sdk; set NIR_SLICER_SDK to test the Slicer module"
  exit 0
fi
sdk="$(cd "$sdk" && pwd)"

build="${NIR_SLICER_BUILD_DIR:-$here/build/slicer-mrml}"
mkdir -p "$build"
log="$build/build-mrml.log"
echo "test-slicer: Slicer 5.2.2 MRML libraries (build-mrml.sh; first run about 10 min, then cached; log $log)"
if ! mrml_arg=$(cd "$here" && "$sdk/build-mrml.sh" 2>"$log" | tail -n 1); then
  tail -n 20 "$log" >&2
  echo "test-slicer: FAILED: build-mrml.sh" >&2
  exit 1
fi
if [[ "$mrml_arg" != -DSlicerMRML_DIR=* ]]; then
  tail -n 20 "$log" >&2
  echo "test-slicer: FAILED: build-mrml.sh printed '$mrml_arg', not -DSlicerMRML_DIR=..." >&2
  exit 1
fi

if [[ "${NIR_SLICER_LIBRARIES_ONLY:-0}" = 1 ]]; then
  echo "test-slicer: MRML libraries ready in $(( $(date +%s) - start )) s ($mrml_arg)"
  exit 0
fi

if [[ "${NIR_SLICER_REUSE_BUILD:-0}" = 1 ]]; then
  # The main suite's build folder (scripts/test.sh): only SlicerMRML_DIR is added to its settings, so
  # its libraries are reused as built and only the module's logic and tests are compiled here.
  configure=(cmake -S "$here" -B "$build" "$mrml_arg")
else
  launcher=()
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  configure=(cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$mrml_arg"
             -DNIR_BUILD_TESTS=OFF -DNIR_BUILD_BENCHMARKS=OFF -DNIR_BUILD_WIDGETS=OFF)
fi
"${configure[@]}" >"$build/configure.log" 2>&1 \
  || { tail -n 30 "$build/configure.log" >&2; echo "test-slicer: FAILED: configure" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)" --target vtkSlicerNIRTrackerModuleLogic qSlicerNIRTrackerModuleCxxTests \
  >"$build/build.log" 2>&1 \
  || { grep -E -A5 "error|FAILED" "$build/build.log" | head -n 60 >&2; echo "test-slicer: FAILED: build" >&2; exit 1; }

# One OpenIGTLink in Slicer's process: SlicerOpenIGTLink's. The logic must not load another.
logic_lib=$(find "$build/lib" -name 'libvtkSlicerNIRTrackerModuleLogic.so' 2>/dev/null | head -n 1)
if [[ -z "$logic_lib" ]]; then
  echo "test-slicer: FAILED: libvtkSlicerNIRTrackerModuleLogic.so not found under $build/lib" >&2
  exit 1
fi
if readelf -d "$logic_lib" | grep -i 'NEEDED.*igtl\|NEEDED.*OpenIGTLink'; then
  echo "test-slicer: FAILED: $logic_lib needs an OpenIGTLink library" >&2
  exit 1
fi
echo "test-slicer: $(basename "$logic_lib") needs no OpenIGTLink library ($(readelf -d "$logic_lib" | grep -c NEEDED) NEEDED entries)"

(cd "$build" && ctest --output-on-failure --timeout 300 -R 'vtkSlicerNIRTracker')

(cd "$here" && "$sdk/check.sh" -q -I Logic -I Widgets TrackerModule)

echo "test-slicer: passed in $(( $(date +%s) - start )) s"
