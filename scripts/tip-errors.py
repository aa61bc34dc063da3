#!/usr/bin/env python3
"""Tip errors of tracked poses against a simulated sequence's truth (docs/results/rig-health.md):
scripts/tip-errors.py TRACK.jsonl SEQ/truth.jsonl prints, per tool and over all, the valid poses with a
tip, their tip RMS and worst tip error (mm) against truth.jsonl's tips (docs/interfaces.md, `track`)."""
import json
import math
import sys


def read_lines(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def main(track_path, truth_path):
    track, truth = read_lines(track_path), read_lines(truth_path)
    if [f["frame"] for f in track] != [f["frame"] for f in truth]:
        sys.exit(f"{track_path} and {truth_path} do not list the same frames")
    errors, poses = {}, {}
    for got, want in zip(track, truth):
        for g, w in zip(got["tools"], want["tools"]):
            poses[g["name"]] = poses.get(g["name"], 0) + 1
            if g["visible"] and g.get("tip") is not None and w.get("tip") is not None:
                errors.setdefault(g["name"], []).append(math.dist(g["tip"], w["tip"]))
    every = [e for name in errors for e in errors[name]]
    for name, values in list(errors.items()) + [("all", every)]:
        count = poses.get(name, sum(poses.values()))
        rms = math.sqrt(sum(e * e for e in values) / len(values)) if values else 0.0
        print(f"{name}: {len(values)} of {count} valid, tip RMS {rms:.3f} mm, worst {max(values, default=0):.3f} mm")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
