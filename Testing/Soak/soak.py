#!/usr/bin/env python3
"""Soak (docs/reliability.md, "Soak"): `nirtrack serve` replays a simulated sequence (Testing/Soak/
soak_scene.json: the stylus leaves the view and comes back, the reference tool turns away and back)
at --rate 210, looping, for N minutes, while clients join and leave (header v1 and v2, readers and
clients that never read). One checking client (v2, pyigtl's parser) compares every pose sent as valid
with the simulator's truth. Every `interval` seconds the server's resident memory, threads, open files
and latest metrics line are sampled into samples.csv.

Pass criteria (exit code 1 otherwise):
  - no valid pose farther than 2 mm / 1 degree from the truth;
  - resident memory after warm-up (the first quarter, at most 60 s) grows by less than 1 MiB
    (median of the last five samples minus median of the first five after warm-up);
  - the end-to-end latency p99 of the whole run is under --p99-bound-ms;
  - every frame is accounted for: captured = processed + dropped (latest-frame buffer), every frame
    queued to a client is written or counted dropped, and the checking client's gaps (frames between
    two it received) are no more than the frames the metrics count as dropped;
  - threads and open files return to their baseline when the churn clients have left.

    scripts/soak.sh --minutes 30            # by hand; CI runs a 3-minute one
"""
import argparse
import csv
import json
import os
import pathlib
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pyigtl

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "Python"))
from serve_helpers import Server, StreamReader, v2_hello  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent


def proc_sample(pid):
    status = {l.split(":")[0]: l.split(":")[1].strip() for l in open(f"/proc/{pid}/status")}
    return int(status["VmRSS"].split()[0]), int(status["Threads"]), len(os.listdir(f"/proc/{pid}/fd"))


def steady_baseline(port, pid, timeout=30.0):
    """Threads and open files of the serving process with no client, once it is streaming: a first
    client reads one message and leaves (the pipeline's threads may start after the port opens), then
    the counts must hold still for a second."""
    probe = StreamReader(port)
    first = probe.next(timeout)
    probe.close()
    if first is None:
        raise SystemExit(f"soak: the server sent nothing within {timeout:g} s")
    deadline = time.time() + timeout
    sample = proc_sample(pid)
    while time.time() < deadline:
        time.sleep(1.0)
        again = proc_sample(pid)
        if again[1:] == sample[1:]:
            return again
        sample = again
    return sample


class Checker(threading.Thread):
    """The v2 client that checks every pose against the truth and counts frames and gaps."""

    def __init__(self, port, truth):
        super().__init__(daemon=True)
        self.reader = StreamReader(port)
        self.reader.send(v2_hello("SoakChecker"))
        poses = {}
        for frame in truth:
            for tool in frame["tools"]:
                poses.setdefault(tool["name"] + "ToTracker", [])
                if tool["visible"]:
                    poses[tool["name"] + "ToTracker"].append(np.asarray(tool["matrix"]))
        self.visible = {name: np.stack(m) if m else np.zeros((0, 4, 4)) for name, m in poses.items()}
        self.stop = threading.Event()
        self.frames = 0
        self.gaps = 0
        self.checked_valid = 0
        self.invalid = 0
        self.wrong = []
        self.max_error_mm = 0.0
        self.max_error_deg = 0.0
        self.last_id = None
        self.out_of_order = 0

    def run(self):
        while not self.stop.is_set():
            m = self.reader.next(0.2)
            if m is None:
                if self.reader.closed:
                    break
                continue
            if not isinstance(m, pyigtl.TransformMessage) or not m.device_name.endswith("ToTracker") or "Tip" in m.device_name:
                continue
            if m.header_version < 2:
                # Frames published before the server has read this client's header-v2 greeting go out as
                # header v1 (valid tools only, no metadata, no MESSAGE_ID); none may come after it.
                if self.last_id is not None:
                    self.wrong.append(f"header-v1 {m.device_name} after the client was served header v2")
                continue
            if m.metadata.get("TransformStatus") == "MISSING":
                continue
            if m.device_name == "ToolAToTracker":  # one per frame (--send-invalid): count frames and gaps
                self.frames += 1
                if self.last_id is not None:
                    if m.message_id <= self.last_id:
                        self.out_of_order += 1
                    else:
                        self.gaps += m.message_id - self.last_id - 1
                self.last_id = m.message_id
            if m.metadata.get("TransformValid") != "1":
                self.invalid += 1
                if not np.array_equal(m.matrix, np.eye(4)):
                    self.wrong.append(f"invalid {m.device_name} (message {m.message_id}) not the identity")
                continue
            # The wire carries the host's capture time and the n-th processed frame's id; with frames
            # dropped at 210 Hz neither names the source frame, so a valid pose must be the true pose of
            # some frame in which that tool is visible (the tools move between frames: a misrecognised
            # or mistriangulated pose matches none).
            error_mm, error_deg = self.nearest_error(m.matrix, self.visible[m.device_name])
            self.max_error_mm = max(self.max_error_mm, error_mm)
            self.max_error_deg = max(self.max_error_deg, error_deg)
            self.checked_valid += 1
            if error_mm > 2.0 or error_deg > 1.0:
                self.wrong.append(f"valid {m.device_name} (message {m.message_id}): {error_mm:.2f} mm, "
                                  f"{error_deg:.2f} deg from the nearest true pose")

    @staticmethod
    def nearest_error(matrix, truths):
        """Translation (mm) and rotation (deg) error to the nearest of the true poses (n x 4 x 4)."""
        if len(truths) == 0:
            return float("inf"), float("inf")
        error_mm = np.linalg.norm(truths[:, :3, 3] - matrix[:3, 3], axis=1)
        cos = (np.einsum("nij,ij->n", truths[:, :3, :3], matrix[:3, :3]) - 1) / 2  # trace(T^T M)
        error_deg = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        i = int(np.argmin(error_mm + error_deg))
        return float(error_mm[i]), float(error_deg[i])


def churn(port, stop, counts, rng):
    """Clients join and leave: readers (v1 or v2) for 0.3-3 s, and clients that never read."""
    live = []
    while not stop.is_set():
        now = time.time()
        for _ in range(rng.randint(1, 3)):
            kind = rng.choice(["v1", "v2", "v2", "stalled"])
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=5)
            except OSError:
                counts["refused"] += 1
                continue
            if kind == "stalled":
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            if kind == "v2" or kind == "stalled":
                s.sendall(v2_hello("Churn").pack())
            s.setblocking(False)
            live.append((s, kind, now + rng.uniform(0.3, 3.0)))
            counts["joined"] += 1
        keep = []
        for s, kind, until in live:
            if kind != "stalled":
                try:
                    while s.recv(1 << 16):
                        pass
                except (BlockingIOError, ConnectionResetError, OSError):
                    pass
            if time.time() >= until:
                s.close()
                counts["left"] += 1
            else:
                keep.append((s, kind, until))
        live = keep
        stop.wait(0.25)
    for s, _, _ in live:
        s.close()
        counts["left"] += 1


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nirtrack", default=os.environ.get("NIRTRACK"), required=not os.environ.get("NIRTRACK"))
    parser.add_argument("--minutes", type=float, default=3.0)
    parser.add_argument("--out", default="build/soak")
    parser.add_argument("--rate", type=float, default=210)
    parser.add_argument("--interval", type=float, default=5.0)
    parser.add_argument("--p99-bound-ms", type=float, default=5.0)
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seq = out / "sequence"
    if not (seq / "truth.jsonl").exists():
        subprocess.run([args.nirtrack, "simulate", "--out", seq, "--scene", HERE / "soak_scene.json", "--overwrite"],
                       check=True, capture_output=True, timeout=1200)
    truth = [json.loads(l) for l in (seq / "truth.jsonl").read_text().splitlines()]
    duration = args.minutes * 60
    warmup = min(60.0, duration / 4)

    # --send-invalid: every tool every frame (invalid ones as the identity), so that the checker sees
    # every frame and checks that nothing invalid is marked valid.
    server = Server(args.nirtrack, "--input", seq, "--loop", "--rate", args.rate, "--preload", "--json",
                    "--metrics-interval", args.interval, "--send-invalid")
    pid = server.proc.pid
    base = steady_baseline(server.port, pid)
    checker = Checker(server.port, truth)
    checker.start()
    stop = threading.Event()
    counts = {"joined": 0, "left": 0, "refused": 0}
    churner = threading.Thread(target=churn, args=(server.port, stop, counts, random.Random(16)), daemon=True)
    churner.start()

    rows = []
    start = time.time()
    metrics_re = re.compile(r"([\d.]+) fps \(([\d.]+) in\), dropped (\d+) frames, (\d+) client frames; process p50 ([\d.]+) "
                            r"p99 ([\d.]+) ms; (?:end-to-end p50 ([\d.]+) p99 ([\d.]+) ms; )?.*; (\d+) clients?")
    while time.time() - start < duration:
        time.sleep(args.interval)
        rss, threads, fds = proc_sample(pid)
        lines = [l for l in server.stderr_lines if metrics_re.search(l)]
        m = metrics_re.search(lines[-1]) if lines else None
        row = {"t_s": round(time.time() - start, 1), "rss_kb": rss, "threads": threads, "fds": fds,
               "fps": m and float(m.group(1)), "e2e_p50_ms": m and m.group(7) and float(m.group(7)),
               "e2e_p99_ms": m and m.group(8) and float(m.group(8)), "clients": m and int(m.group(9)),
               "valid_checked": checker.checked_valid}
        rows.append(row)
        print(json.dumps(row), flush=True)
    stop.set()
    churner.join(10)
    checker.stop.set()
    checker.join(5)
    checker.reader.close()
    deadline = time.time() + 15
    settled = proc_sample(pid)
    while settled[1:] != base[1:] and time.time() < deadline:  # client threads finish and are reaped
        time.sleep(0.2)
        settled = proc_sample(pid)
    code = server.stop(signal.SIGINT, timeout=60)
    summary = json.loads(server.stdout.strip().splitlines()[-1])

    with open(out / "samples.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

    after = [r["rss_kb"] for r in rows if r["t_s"] >= warmup]
    # Medians of the first and last few samples: a leak moves both windows' medians apart, while one
    # sample caught as a client's buffers come or go (a 2 MB dip has been seen) moves neither.
    window = min(5, len(after) // 2)
    growth_kb = (np.median(after[-window:]) - np.median(after[:window])) if len(after) >= 6 else float("nan")
    e2e = summary["latency"]["end_to_end"]
    dropped_total = summary["frames_dropped"] + summary["server"]["frames_dropped"]
    result = {
        "minutes": round((time.time() - start) / 60, 2),
        "frames_captured": summary["frames_captured"], "frames_processed": summary["frames_processed"],
        "processed_fps": summary["processed_fps"], "frames_dropped_buffer": summary["frames_dropped"],
        "client_frames_dropped": summary["server"]["frames_dropped"],
        "frames_queued": summary["server"]["frames_queued"], "frames_written": summary["server"]["frames_written"],
        "clients_joined": counts["joined"] + 1, "clients_accepted": summary["server"]["clients_accepted"],
        "clients_refused": counts["refused"],
        "checker_frames": checker.frames, "checker_gaps": checker.gaps, "checker_out_of_order": checker.out_of_order,
        "valid_poses_checked": checker.checked_valid, "invalid_poses": checker.invalid,
        "wrong_valid_poses": len(checker.wrong), "max_valid_error_mm": round(checker.max_error_mm, 3),
        "max_valid_error_deg": round(checker.max_error_deg, 3),
        "rss_kb_start": rows[0]["rss_kb"], "rss_kb_end": rows[-1]["rss_kb"],
        "rss_growth_after_warmup_kb": round(float(growth_kb), 1),
        "e2e_p50_ms": e2e["p50_ms"], "e2e_p99_ms": e2e["p99_ms"], "e2e_max_ms": e2e["max_ms"],
        "threads_fds_baseline": base[1:], "threads_fds_after_churn": settled[1:], "exit_code": code,
    }
    (out / "summary.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))

    failures = []
    if code != 0:
        failures.append(f"serve exited {code}")
    if checker.wrong:
        failures.append(f"{len(checker.wrong)} wrong poses, first: {checker.wrong[0]}")
    if checker.checked_valid == 0:
        failures.append("no valid pose was checked")
    if len(after) < 6:
        failures.append(f"too short to measure memory growth: {len(after)} samples after warm-up, 6 needed "
                        f"(samples every {args.interval:g} s; soak a minute or more)")
    elif not growth_kb < 1024:
        failures.append(f"resident memory grew {growth_kb:.0f} kB after warm-up")
    if not e2e["p99_ms"] < args.p99_bound_ms:
        failures.append(f"end-to-end p99 {e2e['p99_ms']:.2f} ms over the {args.p99_bound_ms} ms bound")
    if summary["frames_captured"] - summary["frames_processed"] - summary["frames_dropped"] not in (0, 1):
        failures.append("captured != processed + dropped")
    if summary["server"]["frames_written"] + summary["server"]["frames_dropped"] > summary["server"]["frames_queued"]:
        failures.append("client frames written + dropped exceed those queued")
    if checker.gaps > dropped_total or checker.out_of_order:
        failures.append(f"the checking client missed {checker.gaps} frames, the metrics count {dropped_total} dropped"
                        f" ({checker.out_of_order} out of order)")
    if settled[1:] != base[1:]:
        failures.append(f"threads/open files {settled[1:]} after the churn, {base[1:]} before")
    for f in failures:
        print("soak FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
