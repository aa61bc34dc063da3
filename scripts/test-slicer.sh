#!/usr/bin/env bash
# The Slicer layer on real Slicer 5.2.2 code (slicer-sdk, docs/slicer.md), in two parts:
#   1. MRML: the module logic and its Testing/Cxx tests against the kit's MRML libraries
#      (build-mrml.sh), with SlicerOpenIGTLink's and SlicerIGT's real logic (igt/build-igt.sh, and
#      -p 2024 for the newer Pivot Calibration): the connector serving the module's nodes to a pyigtl
#      client, Pivot Calibration and Watchdog on them; the logic loads no OpenIGTLink library.
#   2. Application: the extension built against a whole Slicer 5.2.2 application (app/build-slicer.sh)
#      with Slicer's generic module tests, the module driven inside the running application
#      (TrackerModule/Testing/App), and the extension package, unpacked and loaded on its own. Without
#      the application in the SDK, the Qt classes are type-checked (check.sh) instead.
# The kit's libraries and the application are built once per machine into the kit's cache (about
# 10 + 7 + 26 minutes on an idle 2-core machine: docs/slicer.md, "CI time"), then found in seconds.
# Without the SDK folder it says so and exits 0 (the Slicer layer is then not tested).
#   NIR_SLICER_SDK        the slicer-sdk folder (default: ../shared/slicer-sdk beside the project)
#   NIR_SLICER_BUILD_DIR  build folder of part 1 (default: build/slicer-mrml); part 2 builds in
#                         <it>-app
#   NIR_SLICER_REUSE_BUILD=1  NIR_SLICER_BUILD_DIR is an existing build of the project (scripts/test.sh
#                         passes its own): add the MRML libraries to it instead of configuring afresh
#   NIR_SLICER_KITS_ONLY=1  only build (or find) the kit's libraries and the application, then stop
#                         (scripts/test.sh starts this early in the background; NICE sets the kit's
#                         niceness)
#   NIR_SLICER_PARTS      "mrml app" (default), or one of them
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
start=$(date +%s)
say() { echo "test-slicer: $*"; }
fail() { echo "test-slicer: FAILED: $*" >&2; exit 1; }

sdk="${NIR_SLICER_SDK:-}"
if [[ -z "$sdk" ]]; then
  sdk="$here/../shared/slicer-sdk"
  if [[ ! -d "$sdk" ]] && common=$(git -C "$here" rev-parse --path-format=absolute --git-common-dir 2>/dev/null); then
    sdk="$(dirname "$(dirname "$common")")/shared/slicer-sdk"   # a git worktree: beside the main checkout
  fi
fi
if [[ ! -x "$sdk/build-mrml.sh" || ! -x "$sdk/check.sh" ]]; then
  say "skipped: no Slicer SDK (build-mrml.sh, check.sh) at $sdk; set NIR_SLICER_SDK to test the Slicer module"
  exit 0
fi
sdk="$(cd "$sdk" && pwd)"
build="${NIR_SLICER_BUILD_DIR:-$here/build/slicer-mrml}"
app_build="$build-app"
parts="${NIR_SLICER_PARTS:-mrml app}"
kit_args="$build/slicer-kit-args"
mkdir -p "$build" "$kit_args"
python="$here/.venv/bin/python"   # pyigtl (scripts/install-deps.sh)

# kit NAME LAST_LINE_PREFIX COMMAND...: runs one of the kit's build scripts (cached after its first
# run), keeps its log, and writes the CMake argument(s) of its last stdout line to $kit_args/NAME.
kit() {
  local name="$1" prefix="$2"; shift 2
  local log="$kit_args/$name.log" t0 last
  t0=$(date +%s)
  if ! last=$(cd "$here" && "$@" 2>"$log" | tail -n 1); then
    tail -n 20 "$log" >&2
    fail "$name: $* (log $log)"
  fi
  [[ "$last" == "$prefix"* ]] || { tail -n 20 "$log" >&2; fail "$name printed '$last', not $prefix..."; }
  echo "$last" >"$kit_args/$name"
  say "$name ready in $(( $(date +%s) - t0 )) s"
}

build_kits() {
  if [[ "$parts" == *mrml* ]]; then
    kit mrml -DSlicerMRML_DIR= "$sdk/build-mrml.sh"
    local mrml; mrml=$(cat "$kit_args/mrml")
    kit igt -DSlicerIGT_DIR= "$sdk/igt/build-igt.sh" "${mrml#-DSlicerMRML_DIR=}"
    kit igt2024 -DSlicerIGT_DIR= "$sdk/igt/build-igt.sh" -p 2024 "${mrml#-DSlicerMRML_DIR=}"
  fi
  if [[ "$parts" == *app* ]]; then
    if [[ -x "$sdk/app/build-slicer.sh" ]]; then
      kit app -DSlicer_DIR= "$sdk/app/build-slicer.sh"
    else
      say "no app/build-slicer.sh in the SDK: the application part is skipped"
    fi
  fi
}

if [[ "${NIR_SLICER_KITS_ONLY:-0}" = 1 ]]; then
  build_kits
  say "kits ready in $(( $(date +%s) - start )) s"
  exit 0
fi
# scripts/test.sh has built them in the background; alone, build (or find) them now.
for part in $parts; do
  case $part in
    mrml) [[ -s "$kit_args/mrml" && -s "$kit_args/igt" && -s "$kit_args/igt2024" ]] || build_kits ;;
    app) [[ -s "$kit_args/app" || ! -x "$sdk/app/build-slicer.sh" ]] || build_kits ;;
  esac
done

# ---- 1. MRML: the module logic and its tests, with SlicerOpenIGTLink's and SlicerIGT's logic -------
mrml_part() {
  local mrml igt igt2024
  mrml=$(cat "$kit_args/mrml"); igt=$(cat "$kit_args/igt"); igt2024=$(cat "$kit_args/igt2024")
  local settings=("$mrml" "$igt" "-DNIR_SLICERIGT_2024_DIR=${igt2024#-DSlicerIGT_DIR=}" "-DNIR_PYIGTL_PYTHON=$python")
  local configure
  if [[ "${NIR_SLICER_REUSE_BUILD:-0}" = 1 ]]; then
    # The main suite's build folder (scripts/test.sh): only the kit's folders are added to its
    # settings, so its libraries are reused as built and only the module's logic and tests are
    # compiled here.
    configure=(cmake -S "$here" -B "$build" "${settings[@]}")
  else
    local launcher=()
    if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
    configure=(cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "${settings[@]}"
               -DNIR_BUILD_TESTS=OFF -DNIR_BUILD_BENCHMARKS=OFF -DNIR_BUILD_WIDGETS=OFF)
  fi
  "${configure[@]}" >"$build/configure.log" 2>&1 || { tail -n 30 "$build/configure.log" >&2; fail "configure (MRML)"; }
  cmake --build "$build" -j "$(nproc)" --target vtkSlicerNIRTrackerModuleLogic qSlicerNIRTrackerModuleCxxTests \
    qSlicerNIRTrackerModuleSlicerIGT2024CxxTests >"$build/build.log" 2>&1 \
    || { grep -E -A5 "error|FAILED" "$build/build.log" | head -n 60 >&2; fail "build (MRML)"; }

  # One OpenIGTLink in Slicer's process: SlicerOpenIGTLink's. The logic must not load another.
  local logic_lib
  logic_lib=$(find "$build/lib" -name 'libvtkSlicerNIRTrackerModuleLogic.so' 2>/dev/null | head -n 1)
  [[ -n "$logic_lib" ]] || fail "libvtkSlicerNIRTrackerModuleLogic.so not found under $build/lib"
  if readelf -d "$logic_lib" | grep -i 'NEEDED.*igtl\|NEEDED.*OpenIGTLink'; then
    fail "$logic_lib needs an OpenIGTLink library"
  fi
  say "$(basename "$logic_lib") needs no OpenIGTLink library ($(readelf -d "$logic_lib" | grep -c NEEDED) NEEDED entries)"
  # The tests beside SlicerOpenIGTLink must load its OpenIGTLink and no other (Debian's is 1.11).
  local driver
  for driver in "$build"/bin/qSlicerNIRTrackerModule*CxxTests; do
    if readelf -d "$driver" | grep 'NEEDED.*libOpenIGTLink\.so\.1\.'; then
      fail "$(basename "$driver") needs Debian's OpenIGTLink beside SlicerOpenIGTLink's"
    fi
  done

  (cd "$build" && ctest --output-on-failure --timeout 300 -R 'vtkSlicerNIRTracker')
}

# ---- 2. The application: the extension, its generic tests, the module running, the package --------
app_part() {
  if [[ ! -s "$kit_args/app" ]]; then
    # Without the application, the Qt module, its widget and the application test module are only
    # type-checked against Slicer's, CTK's and vtkAddon's headers.
    say "no app/build-slicer.sh in the SDK: the Qt classes are type-checked instead of built"
    local file
    for file in TrackerModule/qSlicerNIRTrackerModule.cxx TrackerModule/qSlicerNIRTrackerModuleWidget.cxx \
                TrackerModule/Testing/App/qSlicerNIRTrackerAppTestModule.cxx; do
      (cd "$here" && "$sdk/check.sh" -q -I Logic -I Widgets -I TrackerModule/Logic "$file")
    done
    return
  fi
  local app_args
  read -r -a app_args <"$kit_args/app"
  local launcher=()
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  # The package's metadata names the repository it is built from; here, this checkout.
  cmake -S "$here" -B "$app_build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "${app_args[@]}" \
    -DNIR_REPOSITORY_URL="file://$here" -DBUILD_TESTING=ON -DNIR_BUILD_TESTS=OFF -DNIR_BUILD_BENCHMARKS=OFF \
    >"$app_build.configure.log" 2>&1 || { tail -n 40 "$app_build.configure.log" >&2; fail "configure (extension against Slicer)"; }
  cmake --build "$app_build" -j "$(nproc)" >"$app_build.build.log" 2>&1 \
    || { grep -E -A5 "error|FAILED" "$app_build.build.log" | head -n 60 >&2; fail "build (extension)"; }
  say "the NIRTracker extension built against $(grep -o 'Slicer_DIR=[^ ]*' "$kit_args/app")"
  # Slicer's generic module tests and the module inside the running application.
  # A throw-away HOME: Slicer writes its settings there.
  (cd "$app_build" && HOME="$(mktemp -d)" ctest --output-on-failure --timeout 300)
  # The package a user installs: unpacked alone, loaded with only its own folder as module path.
  (cd "$app_build" && cpack -G TGZ >"$app_build.cpack.log" 2>&1) || { tail -n 30 "$app_build.cpack.log" >&2; fail "cpack"; }
  local package unpacked modules
  package=$(ls -t "$app_build"/*NIRTracker*.tar.gz | head -n 1)
  say "package $(basename "$package") ($(du -h "$package" | cut -f1))"
  unpacked=$(mktemp -d)
  tar -xzf "$package" -C "$unpacked"
  modules=$(dirname "$(find "$unpacked" -name 'libqSlicerNIRTrackerModule.so' | head -n 1)")
  [[ -d "$modules" && "$modules" != . ]] || fail "the package holds no libqSlicerNIRTrackerModule.so"
  "$python" "$here/TrackerModule/Testing/App/run_app_test.py" \
    --slicer "$(grep -o 'Slicer_DIR=[^ ]*' "$kit_args/app" | cut -d= -f2)/Slicer" \
    --module-path "$modules" --libraries-from "$unpacked" --not-from "$app_build"
  rm -rf "$unpacked"
}

for part in $parts; do
  case $part in
    mrml) mrml_part ;;
    app) app_part ;;
    *) fail "unknown part '$part' in NIR_SLICER_PARTS" ;;
  esac
done
say "passed in $(( $(date +%s) - start )) s"
