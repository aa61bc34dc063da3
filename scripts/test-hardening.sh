#!/usr/bin/env bash
# The hardening stage (docs/reliability.md): every fuzz harness for a bounded time, the C++ unit tests
# and the Python tests under AddressSanitizer + UndefinedBehaviorSanitizer, the threaded pipeline,
# server and capture tests under ThreadSanitizer, and (given a Release nirtrack) the soak.
# scripts/test.sh runs it after the main build when NIR_HARDENING=1 (.ci/run sets it); alone:
# `bash scripts/test-hardening.sh`.
#
#   NIR_FUZZ_SECONDS   seconds per harness (default 30), two harnesses at a time
#   NIR_FUZZ_SEED      libFuzzer's -seed (default 1: every run tries the same inputs first, so a
#                      finding in CI is reproduced by running the stage again; 0 picks one at random)
#   NIR_HARDENING_DIR  build folders and results (default build/hardening)
#   NIR_HARDENING_SKIP_PYTEST  CTest regex of Python tests not run under ASan (scripts/test.sh runs
#                      them in its optimised build: the benchmark and the two calibration runs)
#   NIR_SOAK_NIRTRACK  a Release nirtrack: soak it (scripts/soak.sh) for NIR_SOAK_MINUTES (default 3)
#                      while the ThreadSanitizer build and tests run at the lowest CPU priority
# Builds are clang -O2 with assertions on, unity builds (16 sources per compiler run: a third of the
# compile time on 2 cores), no ccache (nothing is cached outside the build folder).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${NIR_HARDENING_DIR:-$here/build/hardening}"
fuzz_seconds="${NIR_FUZZ_SECONDS:-30}"
fuzz_seed="${NIR_FUZZ_SEED:-1}"
jobs="$(nproc)"
asan="$out/asan"
tsan="$out/tsan"
results="$out/results"
supp="$here/Testing/Sanitizers"
mkdir -p "$results"
stage_start=$(date +%s)
step() { echo "== hardening: $* ($(( $(date +%s) - stage_start )) s)"; }

common=(-G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release
        "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -gline-tables-only" "-DCMAKE_C_FLAGS_RELEASE=-O2"
        -DNIR_BUILD_BENCHMARKS=OFF -UCMAKE_CXX_COMPILER_LAUNCHER
        -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16)

# ---- 1. ASan + UBSan build, with libFuzzer coverage: harnesses, unit tests, nirtrack ----------------
step "ASan+UBSan build"
cmake -S "$here" -B "$asan" "${common[@]}" -DNIR_SANITIZE=address,undefined -DNIR_FUZZ=ON >"$results/asan-configure.log"
cmake --build "$asan" -j "$jobs" >"$results/asan-build.log" || { tail -50 "$results/asan-build.log"; exit 1; }

# ---- 2. Fuzz each harness for a bounded time, two at a time ----------------------------------------
step "fuzzing, ${fuzz_seconds} s per harness"
fuzz_dir="$out/fuzz"
rm -rf "$fuzz_dir"
mkdir -p "$fuzz_dir"
harnesses=$(cd "$asan/Testing/Fuzz" && ls fuzz_* | grep -v '\.' || true)
fuzz_one() {
  local name="$1" work="$fuzz_dir/$1"
  mkdir -p "$work/corpus" "$work/artifacts" "$work/tmp"
  local dict=()
  [ -f "$here/Testing/Fuzz/dict/$name.dict" ] && dict=(-dict="$here/Testing/Fuzz/dict/$name.dict")
  local inputs=("$here/Testing/Fuzz/corpus/$name")
  [ -d "$here/Testing/Fuzz/regressions/$name" ] && inputs+=("$here/Testing/Fuzz/regressions/$name")
  # New inputs go to the work corpus (first folder); the shipped seeds are only read.
  # -rss_limit_mb: a file that makes a parser allocate gigabytes is a finding, not a slow input.
  (cd "$work" && NIR_FUZZ_TMP="$work/tmp" ASAN_OPTIONS=detect_leaks=1 \
    "$asan/Testing/Fuzz/$name" -max_total_time="$fuzz_seconds" -seed="$fuzz_seed" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$work/artifacts/" "${dict[@]}" \
      "$work/corpus" "${inputs[@]}" >"$work/log" 2>&1)
  echo $? >"$work/rc"
}
export -f fuzz_one
export here asan fuzz_dir fuzz_seconds fuzz_seed
printf '%s\n' $harnesses | xargs -P "$jobs" -I{} bash -c 'fuzz_one {}'
fuzz_failed=0
# The table is written to a file first: a pipe would run this block in a subshell and lose fuzz_failed.
{
  printf '%-22s %10s %8s %8s %8s  %s\n' harness executions exec/s cov ft result
  for name in $harnesses; do
    log="$fuzz_dir/$name/log"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
    ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
    rc=$(cat "$fuzz_dir/$name/rc")
    verdict=clean
    if [ "$rc" != 0 ] || ls "$fuzz_dir/$name/artifacts/"* >/dev/null 2>&1; then verdict="FINDING (rc $rc)"; fuzz_failed=1; fi
    printf '%-22s %10s %8s %8s %8s  %s\n' "$name" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$verdict"
  done
} >"$results/fuzz-summary.txt"
cat "$results/fuzz-summary.txt"
if [ "$fuzz_failed" != 0 ]; then
  for name in $harnesses; do
    if ls "$fuzz_dir/$name/artifacts/"* >/dev/null 2>&1 || [ "$(cat "$fuzz_dir/$name/rc")" != 0 ]; then
      echo "---- $name"; grep -v '^#' "$fuzz_dir/$name/log" | tail -40; ls -l "$fuzz_dir/$name/artifacts/"
    fi
  done
  exit 1
fi

# ---- 3. Unit, fuzz-replay, Python tests under ASan + UBSan ------------------------------------------
step "tests under ASan+UBSan"
logs="$results/asan-logs"
rm -rf "$logs"
mkdir -p "$logs"
skip_pytests="${NIR_HARDENING_SKIP_PYTEST:-^python_(bench|calibration|charuco)$}"
# Mesa's software GL driver (VTK's, under xvfb) leaks its context at exit and is unloaded before
# LeakSanitizer reports, so its frames have no module name to suppress by: the snapshot test runs
# with leak detection off (every other ASan and UBSan check on).
leaky_gl='^python_view_snapshot$'

# Reports go to files (log_path) so that a test expecting a non-zero exit cannot hide one; any file
# there fails the stage.
# OpenCV's chessboard detector would dlopen the OpenCL loader, whose dynamic TLS block LeakSanitizer's
# thread tracer cannot read (it crashes at exit: "Tracer caught signal 11"). The tracker uses no OpenCL.
export OPENCV_OPENCL_RUNTIME=disabled
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=0:log_path=$logs/asan:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$logs/ubsan:suppressions=$supp/ubsan.supp"
(cd "$asan" && ctest --output-on-failure -j "$jobs" --timeout 900 -L 'unit|fuzz' >"$results/asan-unit.log" 2>&1) \
  || { tail -60 "$results/asan-unit.log"; cat "$logs"/* 2>/dev/null | head -80; exit 1; }
tail -3 "$results/asan-unit.log"
(cd "$asan" && ctest --output-on-failure -j "$jobs" --timeout 900 -L integration -E "$skip_pytests|$leaky_gl" \
   >"$results/asan-python.log" 2>&1) || { tail -60 "$results/asan-python.log"; cat "$logs"/* 2>/dev/null | head -80; exit 1; }
tail -3 "$results/asan-python.log"
(cd "$asan" && ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" ctest --output-on-failure --timeout 900 -R "$leaky_gl" \
   >"$results/asan-python-gl.log" 2>&1) || { tail -60 "$results/asan-python-gl.log"; cat "$logs"/* 2>/dev/null | head -80; exit 1; }
tail -1 "$results/asan-python-gl.log"
if ls "$logs"/* >/dev/null 2>&1; then
  echo "hardening: sanitizer reports:"; head -80 "$logs"/*; exit 1
fi
unset ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS OPENCV_OPENCL_RUNTIME

# ---- 4. ThreadSanitizer: pipeline, server, capture; beside it, the soak ----------------------------
soak_pid=""
if [ -n "${NIR_SOAK_NIRTRACK:-}" ]; then
  # The soak needs about one core; the TSan build and tests below run at nice 19 on what is left. The
  # compiler still delays a few of the tracker's frames (end-to-end p99 4.4 ms beside it, 1.9 ms on the
  # idle machine), so the soak's p99 bound here is 10 ms (NIR_SOAK_P99_BOUND_MS) instead of soak.sh's
  # 5 ms: it still fails a tracker whose queues grow.
  step "soak, ${NIR_SOAK_MINUTES:-3} min, beside the TSan stage"
  NIRTRACK="$NIR_SOAK_NIRTRACK" bash "$here/scripts/soak.sh" --minutes "${NIR_SOAK_MINUTES:-3}" \
    --p99-bound-ms "${NIR_SOAK_P99_BOUND_MS:-10}" --out "$out/soak" >"$results/soak.log" 2>&1 &
  soak_pid=$!
  # A failure below must not leave the soak (and the server it started) running.
  trap 'pkill -TERM -P "$soak_pid" 2>/dev/null; kill "$soak_pid" 2>/dev/null' EXIT
fi
step "TSan build"
tsan_targets=(nir_tracking_tests nir_streaming_tests nir_capture_tests)
cmake -S "$here" -B "$tsan" "${common[@]}" -DNIR_SANITIZE=thread -DNIR_BUILD_WIDGETS=OFF >"$results/tsan-configure.log"
nice -n 19 cmake --build "$tsan" -j "$jobs" --target "${tsan_targets[@]}" >"$results/tsan-build.log" \
  || { tail -50 "$results/tsan-build.log"; exit 1; }
step "tests under TSan"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
: >"$results/tsan.log"
for t in "${tsan_targets[@]}"; do
  exe=$(find "$tsan/Logic" -name "$t" -type f -perm -u+x | head -1)
  filter=()
  # The Aravis fake-camera tests are left out here: every buffer they touch is handed over by GLib,
  # whose synchronisation TSan cannot see, and under TSan they run for more than 10 minutes. They
  # run under ASan+UBSan above.
  [ "$t" = nir_capture_tests ] && filter=(--gtest_filter=-Aravis*)
  (cd "$tsan" && nice -n 19 timeout 900 "$exe" --gtest_brief=1 "${filter[@]}" >"$results/tsan-$t.log" 2>&1) \
    || { tail -80 "$results/tsan-$t.log"; exit 1; }
  echo "$t under TSan: $(grep -o 'PASSED  \] [0-9]* tests' "$results/tsan-$t.log")"
done
unset TSAN_OPTIONS
if [ -n "$soak_pid" ]; then
  step "waiting for the soak"
  soak_status=0
  wait "$soak_pid" || soak_status=$?
  trap - EXIT
  if [ "$soak_status" != 0 ]; then tail -40 "$results/soak.log"; echo "hardening: the soak failed"; exit 1; fi
  sed -n '/^{$/,/^}$/p' "$results/soak.log" | tr -d '\n' | sed 's/  */ /g'; echo
fi
step "done"
