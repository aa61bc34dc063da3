#!/usr/bin/env python3
"""The real Slicer application with the NIRTracker module: start it headless, with a throw-away HOME and
the module's folder as an additional module path, and check what it prints.

  run_app_test.py --slicer <Slicer launcher> --module-path DIR [--test-module-path DIR]
                  [--screenshot PNG] [--libraries-from DIR --not-from DIR]

--test-module-path: also load the application test module (qSlicerNIRTrackerAppTestModule), which
  selects NIRTracker, starts the simulator, checks the scene and stops (its lines start with
  "nir-app-test:"). Without it the application exits after startup (--exit-after-startup).
--screenshot: run with the main window under Xvfb (xvfb-run) and let the test module save it.
--libraries-from / --not-from: the libraries the dynamic loader maps (LD_DEBUG=libs) that belong to
  NIRTracker must come from under the first folder, and no library from under the second (the
  package test: an unpacked extension, and the build tree).

Passes when the application exits 0, NIRTracker was registered, instantiated and loaded, the test
module (if any) printed PASSED, and the application printed no warning or error.
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

# What Slicer prints for a module it discovers and loads (--verbose-module-discovery).
LOADED = [re.compile(r'Attempt to register "NIRTracker".*\[OK\]'),
          re.compile(r'Attempt to instantiate "NIRTracker".*\[OK\]'),
          re.compile(r'Loading module "NIRTracker"')]
# Any line with one of these words is a failure: the application must start, run and exit cleanly.
COMPLAINT = re.compile(r'warning|error|critical|fatal|exception|failed|cannot|could not|unable', re.I)


def nir_library(path):
    name = os.path.basename(path)
    return "NIRTracker" in name


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--slicer", required=True)
    parser.add_argument("--module-path", required=True)
    parser.add_argument("--test-module-path")
    parser.add_argument("--screenshot")
    parser.add_argument("--libraries-from")
    parser.add_argument("--not-from")
    args = parser.parse_args()

    home = tempfile.mkdtemp(prefix="nir-slicer-home-")
    env = dict(os.environ, HOME=home, NIRTRACKER_APP_TEST="track")
    env.pop("DISPLAY", None)
    # Absolute: Slicer's module factory loads a library it found on a relative path by its name only.
    module_paths = [os.path.abspath(p) for p in [args.module_path, args.test_module_path] if p]
    command = [args.slicer, "--no-splash", "--verbose-module-discovery",
               "--additional-module-paths", *module_paths]
    if args.screenshot:
        env["NIRTRACKER_APP_TEST_SCREENSHOT"] = os.path.abspath(args.screenshot)
        command = ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24"] + command
    else:
        env["QT_QPA_PLATFORM"] = "offscreen"
        command.append("--no-main-window")
    if not args.test_module_path:
        command.append("--exit-after-startup")
    ld_debug = None
    if args.libraries_from:
        ld_debug = os.path.join(home, "ld-debug")
        env.update(LD_DEBUG="libs", LD_DEBUG_OUTPUT=ld_debug)

    print("run_app_test: " + " ".join(command), flush=True)
    try:
        run = subprocess.run(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, timeout=150)
    except subprocess.TimeoutExpired as timeout:
        output = timeout.output or b""
        print(output.decode(errors="replace") if isinstance(output, bytes) else output)
        print("run_app_test: FAILED: the application did not exit within 150 s")
        return 1
    lines = run.stdout.splitlines()
    for line in lines:
        print("  slicer| " + line)
    problems = []
    if run.returncode != 0:
        problems.append("the application exited with %d" % run.returncode)
    for pattern in LOADED:
        if not any(pattern.search(line) for line in lines):
            problems.append("no line matching /%s/" % pattern.pattern)
    if args.test_module_path and "nir-app-test: PASSED" not in lines:
        problems.append("the application test did not print PASSED")
    complaints = [line for line in lines if COMPLAINT.search(line) and not line.startswith("nir-app-test: ")]
    problems += ["the application printed: " + line for line in complaints]
    if ld_debug:
        problems += check_libraries(ld_debug, args.libraries_from, args.not_from)
    shutil.rmtree(home, ignore_errors=True)
    if problems:
        for problem in problems:
            print("run_app_test: FAILED: " + problem)
        return 1
    print("run_app_test: PASSED (%d lines from the application)" % len(lines))
    return 0


def check_libraries(ld_debug, wanted_root, forbidden_root):
    """The loader's 'calling init: <path>' lines name every library it mapped, once each."""
    mapped = set()
    for name in glob.glob(ld_debug + ".*"):
        with open(name, errors="replace") as f:
            for line in f:
                m = re.search(r"calling init: (\S+)", line)
                if m:
                    mapped.add(os.path.realpath(m.group(1)))
    wanted_root = os.path.realpath(wanted_root)
    problems = []
    ours = sorted(p for p in mapped if nir_library(p))
    if not ours:
        problems.append("no NIRTracker library was loaded")
    for path in ours:
        where = "from the package" if path.startswith(wanted_root + os.sep) else "NOT from the package"
        print("run_app_test: loaded %s (%s)" % (path, where))
        if not path.startswith(wanted_root + os.sep):
            problems.append("%s is not under %s" % (path, wanted_root))
    packaged = sorted(p for p in mapped if p.startswith(wanted_root + os.sep) and not nir_library(p))
    for path in packaged:
        print("run_app_test: loaded %s (shipped in the package)" % path)
    if forbidden_root:
        forbidden_root = os.path.realpath(forbidden_root)
        for path in sorted(mapped):
            if path.startswith(forbidden_root + os.sep):
                problems.append("%s was loaded from the build tree" % path)
    print("run_app_test: %d libraries mapped, %d of NIRTracker, %d more shipped in the package"
          % (len(mapped), len(ours), len(packaged)))
    return problems


if __name__ == "__main__":
    sys.exit(main())
