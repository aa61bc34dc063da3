#!/usr/bin/env python3
"""Plots a soak's samples.csv (Testing/Soak/soak.py): resident memory and end-to-end latency p99 over
time, for docs/reliability.md. Needs matplotlib (not a test dependency):

    python Testing/Soak/plot_soak.py build/soak/samples.csv docs/images/soak_memory_latency.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(samples, out):
    rows = list(csv.DictReader(open(samples)))
    t = [float(r["t_s"]) / 60 for r in rows]
    rss = [int(r["rss_kb"]) / 1024 for r in rows]
    p99 = [float(r["e2e_p99_ms"]) if r["e2e_p99_ms"] else float("nan") for r in rows]
    p50 = [float(r["e2e_p50_ms"]) if r["e2e_p50_ms"] else float("nan") for r in rows]
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    a.plot(t, rss, color="tab:blue")
    a.set_ylabel("resident memory (MiB)")
    a.grid(alpha=0.3)
    b.plot(t, p99, color="tab:red", label="p99")
    b.plot(t, p50, color="tab:green", label="p50")
    b.set_ylabel("end-to-end latency (ms)\nper metrics interval")
    b.set_xlabel("minutes")
    b.legend()
    b.grid(alpha=0.3)
    fig.suptitle("nirtrack serve soak: 210 Hz replay, clients joining and leaving")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
