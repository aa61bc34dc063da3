#!/usr/bin/env bash
# Installs every Debian package and Python test dependency NIRTracker needs. Idempotent: packages
# already present are skipped, so both README commands can call it on every run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libopencv-contrib-dev
  libaravis-dev aravis-tools libusb-1.0-0-dev
  libopenigtlink-dev libvtk9-dev qtbase5-dev
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libceres-dev  # bundle adjustment of the rig (Calibration/rig_refinement.h)
  python3-venv xvfb
  iproute2  # `ip netns`: the camera tests put a second fake camera on 127.0.0.2 in a namespace of their own
  qtmultimedia5-dev  # the Slicer kit's application: CTK's Qt setup asks for Qt5Multimedia (scripts/test-slicer.sh)
  clang llvm libclang-rt-14-dev  # hardening stage: libFuzzer, ASan/UBSan/TSan runtimes (scripts/test-hardening.sh)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  echo "install-deps: installing ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Python venv for the protocol-peer tests (pyigtl is the real OpenIGTLink client of Slicer's world).
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import pyigtl, numpy, pytest, sksurgerycalibration, PIL" 2>/dev/null; then
  "$venv/bin/pip" install -q --disable-pip-version-check -r "$here/Testing/Python/requirements.txt"
fi
