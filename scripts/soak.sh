#!/usr/bin/env bash
# Soak `nirtrack serve` (Testing/Soak/soak.py, docs/reliability.md): 210 Hz replay of a simulated
# sequence, clients joining and leaving, every valid pose checked against the truth, memory, latency
# and frame accounting sampled over time.
#   scripts/soak.sh --minutes N [--out DIR] [--p99-bound-ms MS]
# NIRTRACK names the program (default: build/test's, as scripts/test.sh builds it). Samples go to
# DIR/samples.csv, the verdict to DIR/summary.json (default DIR: build/soak).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
nirtrack="${NIRTRACK:-${NIR_BUILD_DIR:-$here/build/test}/Apps/nirtrack/nirtrack}"
[ -x "$nirtrack" ] || { echo "soak: no nirtrack at $nirtrack (build it, or set NIRTRACK)" >&2; exit 1; }
exec "$here/.venv/bin/python" "$here/Testing/Soak/soak.py" --nirtrack "$nirtrack" --out "$here/build/soak" "$@"
