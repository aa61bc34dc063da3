"""Injected faults (docs/reliability.md, "Faults"): each test breaks one thing a tracker meets in an
operating room and checks the documented behaviour: the process survives where it can, reports the
problem in one line, loses nothing already recorded, and never sends an invalid pose as valid (every
valid TRANSFORM is compared with the simulator's truth). Real peers: pyigtl's parser, raw sockets on
127.0.0.1, real files, a real tmpfs for the full disk."""
import json
import os
import random
import shutil
import signal
import socket
import struct
import subprocess
import time

import numpy as np
import pyigtl
import pytest

from conftest import run, sanitized
from serve_helpers import (HEADER_SIZE, Server, StreamReader, command_message, is_type, next_matching,
                           parse_rts_command, slicer_hello, transforms, v2_hello)

FRAMES = 8


@pytest.fixture(scope="module")
def sequence(nirtrack, tmp_path_factory):
    """A simulated sequence, its truth by timestamp, and its clean `nirtrack track` output."""
    folder = tmp_path_factory.mktemp("faults")
    seq = folder / "seq"
    run(nirtrack, "simulate", "--out", seq, "--frames", FRAMES, check=True, timeout=600)
    clean = folder / "clean.jsonl"
    run(nirtrack, "track", "--input", seq, "--out", clean, check=True, timeout=600)
    truth = [json.loads(line) for line in (seq / "truth.jsonl").read_text().splitlines()]
    tracked = [json.loads(line) for line in clean.read_text().splitlines()]
    assert len(truth) == len(tracked) == FRAMES
    return seq, truth, tracked


def copy_sequence(seq, where):
    shutil.copytree(seq, where)
    return where


def pose_error(matrix, expected):
    expected = np.asarray(expected)
    error_mm = float(np.linalg.norm(matrix[:3, 3] - expected[:3, 3]))
    cos = (np.trace(expected[:3, :3].T @ matrix[:3, :3]) - 1) / 2
    return error_mm, float(np.degrees(np.arccos(np.clip(cos, -1, 1))))


def assert_valid_poses_match_truth(messages, order, exact, tol_mm=2.0, tol_deg=1.0):
    """Every TRANSFORM sent as valid (v1: sent at all; v2: TransformValid 1) is the true pose; with
    --send-invalid, every other one is the identity. The wire's timestamps are the host's capture times,
    so a message is matched to its truth frame by its header-v2 MESSAGE_ID (the n-th published frame,
    `order` being the frames in the order the source gives them) when the pipeline dropped no frame
    (`exact`); otherwise it must be the true pose of some frame in which the tool was visible."""
    checked = 0
    for m in transforms(messages):
        if not m.device_name.endswith("ToTracker") or "Tip" in m.device_name:
            continue
        if m.header_version >= 2 and m.metadata.get("TransformValid") != "1":
            np.testing.assert_allclose(m.matrix, np.eye(4), atol=0)  # invalid: identity, never stale
            continue
        candidates = [order[(m.message_id - 1) % len(order)]] if exact else order
        errors = [pose_error(m.matrix, tool["matrix"]) for frame in candidates for tool in frame["tools"]
                  if tool["name"] + "ToTracker" == m.device_name and tool["visible"]]
        assert errors, f"valid {m.device_name} (message {m.message_id}) for a frame where the tool is not visible"
        error_mm, error_deg = min(errors)
        assert error_mm < tol_mm and error_deg < tol_deg, (
            f"valid {m.device_name} (message {m.message_id}): {error_mm:.2f} mm, {error_deg:.2f} deg from truth")
        checked += 1
    return checked


def summary_of(server):
    return json.loads(server.stdout.strip().splitlines()[-1])


def read_for(reader, seconds):
    messages, end = [], time.time() + seconds
    while time.time() < end:
        m = reader.next(0.1)
        if m is not None:
            messages.append(m)
    return messages


def tool_a_arrives(reader, timeout=30.0):
    """True once a ToolAToTracker TRANSFORM arrives. serve checks the rig against the tools in view before
    any pose is valid (about 20 frames), which a loaded machine under a sanitizer can stretch to seconds."""
    return next_matching(reader, is_type("TRANSFORM", "ToolAToTracker"), timeout) is not None


# ---- sequences with bad images ----------------------------------------------------------------------
def test_track_leaves_out_truncated_and_unreadable_images_and_keeps_the_rest(nirtrack, sequence, scratch):
    seq, truth, tracked = sequence
    bad = copy_sequence(seq, scratch / "seq")
    png = bad / "left" / "000002.png"
    png.write_bytes(png.read_bytes()[: png.stat().st_size // 2])           # truncated
    (bad / "right" / "000005.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")  # unreadable
    out = scratch / "out.jsonl"
    result = run(nirtrack, "track", "--input", bad, "--out", out, timeout=600)
    assert result.returncode == 1
    assert "000002.png" in result.stderr and "000005.png" in result.stderr
    assert "2 of 8 frames could not be read" in result.stderr
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert [f["frame"] for f in lines] == ["000000", "000001", "000003", "000004", "000006", "000007"]
    clean = {f["frame"]: f for f in tracked}
    for frame in lines:
        assert frame == clean[frame["frame"]]
    # Without --out the frames go to stdout and the errors to stderr: stdout stays JSON Lines.
    to_stdout = run(nirtrack, "track", "--input", bad, timeout=600)
    assert to_stdout.returncode == 1 and "000002.png" in to_stdout.stderr
    assert [json.loads(line) for line in to_stdout.stdout.splitlines()] == lines


def test_a_missing_partner_image_is_a_one_line_error_at_start(nirtrack, sequence, scratch):
    seq, _, _ = sequence
    bad = copy_sequence(seq, scratch / "seq")
    (bad / "right" / "000003.png").unlink()
    result = run(nirtrack, "track", "--input", bad, "--out", scratch / "out.jsonl", timeout=120)
    assert result.returncode == 1
    assert "000003" in result.stderr and "no partner" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_serve_replay_skips_bad_images_keeps_serving_and_sends_only_true_poses(nirtrack, sequence, scratch):
    seq, truth, _ = sequence
    bad = copy_sequence(seq, scratch / "seq")
    png = bad / "left" / "000004.png"
    png.write_bytes(png.read_bytes()[:100])
    with Server(nirtrack, "--input", bad, "--loop", "--rate", 30, "--json", "--send-invalid") as server:
        client = StreamReader(server.port)
        client.send(v2_hello())
        messages = read_for(client, 2.5)
        assert server.proc.poll() is None, server.stderr
        client.close()
        assert server.stop() == 0, server.stderr
    assert "000004.png" in server.stderr and "frame skipped" in server.stderr
    # The unreadable frame is never published: the n-th frame sent is the n-th of the other seven
    # (a frame 000004 sent in its place would shift every later one, and the tools move between frames).
    order = [f for f in truth if f["frame"] != "000004"]
    exact = summary_of(server)["frames_dropped"] == 0
    assert assert_valid_poses_match_truth(messages, order, exact) > 0


def test_rig_and_tool_files_changed_and_deleted_while_serving(nirtrack, sequence, scratch):
    seq, truth, _ = sequence
    rig = scratch / "rig.yml"
    shutil.copy(seq / "rig.yml", rig)
    tools = scratch / "tools"
    shutil.copytree(seq / "tools", tools)
    with Server(nirtrack, "--input", seq, "--loop", "--rate", 30, "--json", "--rig", rig, "--tools", tools) as server:
        client = StreamReader(server.port)
        client.send(v2_hello())
        assert tool_a_arrives(client), server.stderr
        before = read_for(client, 1.0)
        rig.write_text("image_width: [garbage\n")           # changed under the server
        for f in tools.glob("*.json"):
            f.unlink()                                     # deleted under the server
        after = read_for(client, 1.5)
        client.close()
        assert server.stop() == 0, server.stderr
    # The files were read at start; the run goes on unchanged and correct.
    exact = summary_of(server)["frames_dropped"] == 0
    assert assert_valid_poses_match_truth(before, truth, exact) > 0
    assert assert_valid_poses_match_truth(after, truth, exact) > 0


# ---- clients --------------------------------------------------------------------------------------
def proc_counts(pid):
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    threads = int(next(line for line in open(f"/proc/{pid}/status") if line.startswith("Threads:")).split()[1])
    return fds, threads


def test_hundreds_of_clients_connect_and_vanish(nirtrack):
    with Server(nirtrack, "--rate", 60, "--json") as server:
        reader = StreamReader(server.port)
        assert tool_a_arrives(reader), server.stderr
        read_for(reader, 0.5)
        base_fds, base_threads = proc_counts(server.proc.pid)
        rng = random.Random(5)
        for i in range(300):
            s = socket.socket()
            s.connect(("127.0.0.1", server.port))
            how = i % 3
            if how == 1:
                s.sendall(v2_hello().pack()[: rng.randrange(1, HEADER_SIZE + 10)])  # half a message
            if how == 2:  # vanish with a reset, not a close
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            s.close()
        assert tool_a_arrives(reader, 10.0), "the reading client was starved"
        deadline = time.time() + 10
        while proc_counts(server.proc.pid) != (base_fds, base_threads) and time.time() < deadline:
            time.sleep(0.1)
        assert proc_counts(server.proc.pid) == (base_fds, base_threads), "sockets or threads left behind"
        reader.close()
        assert server.stop() == 0, server.stderr
    summary = summary_of(server)
    assert summary["server"]["clients_accepted"] >= 250  # a few may be refused at the connection limit


def test_stalled_clients_do_not_delay_others_and_memory_stays_bounded(nirtrack):
    with Server(nirtrack, "--rate", 210, "--json") as server:
        stalled = []
        for _ in range(20):
            s = socket.socket()
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            s.connect(("127.0.0.1", server.port))
            s.sendall(v2_hello().pack())
            stalled.append(s)
        reader = StreamReader(server.port)
        assert tool_a_arrives(reader), server.stderr
        read_for(reader, 1.0)
        rss0 = int(next(l for l in open(f"/proc/{server.proc.pid}/status") if l.startswith("VmRSS:")).split()[1])
        got = read_for(reader, 3.0)
        rss1 = int(next(l for l in open(f"/proc/{server.proc.pid}/status") if l.startswith("VmRSS:")).split()[1])
        stamps = [m.timestamp for m in transforms(got) if m.device_name == "ToolAToTracker"]
        reader.close()
        for s in stalled:
            s.close()
        assert server.stop() == 0, server.stderr
    summary = summary_of(server)
    # The reader got the frames the tracker produced in those 3 s, in order (ToolA is visible in most).
    assert len(stamps) > 0.5 * summary["processed_fps"] * 3, (len(stamps), summary["processed_fps"])
    assert stamps == sorted(stamps)
    # (Whether the stalled clients' frames were dropped yet depends on the kernel's socket buffers, which
    # absorb a few seconds at this rate; the count is checked by the soak and openigtlink_server_test.)
    if not sanitized():  # ASan's quarantine keeps freed memory resident
        assert rss1 - rss0 < 20 * 1024, f"RSS grew {rss1 - rss0} kB with 20 stalled clients (queues are bounded)"


def igtl_header(type_name=b"GET_STATUS", version=1, body_size=0, crc=0, device=b"Client"):
    return struct.pack(">H12s20sQQQ", version, type_name, device, 0, body_size, crc)


@pytest.mark.parametrize("case", ["huge_body", "just_over_1MiB", "v2_sizes_lie", "version_7", "bad_crc",
                                  "binary_type"])
def test_oversized_and_lying_headers_are_disconnected_and_others_go_on(nirtrack, case):
    crc64 = pyigtl.messages.CRC64
    if case == "huge_body":
        data = igtl_header(body_size=2 ** 63)
    elif case == "just_over_1MiB":
        data = igtl_header(type_name=b"STRING", body_size=(1 << 20) + 1)
    elif case == "v2_sizes_lie":  # extended header claims 4 GB of metadata in a 12-byte body
        body = struct.pack(">HHII", 12, 0xFFFF, 0xFFFFFFFF, 1)
        data = igtl_header(version=2, body_size=len(body), crc=crc64(body)) + body
    elif case == "version_7":
        data = igtl_header(version=7)
    elif case == "bad_crc":
        body = b"\x00\x03\x00\x02hi"
        data = igtl_header(type_name=b"STRING", body_size=len(body), crc=crc64(body) ^ 1) + body
    else:
        data = igtl_header(type_name=b"\xff\xfe\x00GET")
    with Server(nirtrack, "--rate", 60, "--json") as server:
        good = StreamReader(server.port)
        assert tool_a_arrives(good), server.stderr
        bad = socket.create_connection(("127.0.0.1", server.port), timeout=5)
        bad.sendall(data)
        t0 = time.time()
        closed = False
        while time.time() - t0 < 5 and not closed:
            try:
                chunk = bad.recv(65536)
            except ConnectionResetError:
                chunk = b""
            closed = chunk == b""
        assert closed, "the server kept a client that sent " + case
        assert tool_a_arrives(good, 10.0)
        good.close()
        assert server.stop() == 0, server.stderr
    assert summary_of(server)["server"]["clients_rejected_garbage"] == 1


def test_a_header_promising_more_than_it_sends_does_not_block_anyone(nirtrack):
    with Server(nirtrack, "--rate", 60) as server:
        liar = socket.create_connection(("127.0.0.1", server.port))
        liar.sendall(igtl_header(type_name=b"STRING", body_size=1000) + b"0123456789")  # then silence
        good = StreamReader(server.port)
        assert tool_a_arrives(good), server.stderr
        liar.close()
        good.close()
        assert server.stop() == 0, server.stderr


def test_more_connections_than_allowed_are_refused_and_the_rest_served(nirtrack):
    with Server(nirtrack, "--rate", 60, "--json", "--max-clients", 20) as server:
        socks = [socket.create_connection(("127.0.0.1", server.port)) for _ in range(100)]
        time.sleep(1.5)
        alive = []
        for s in socks:
            s.setblocking(False)
            closed = False
            try:
                while True:
                    data = s.recv(1 << 20)
                    if not data:
                        closed = True  # refused: told why (STATUS), then closed
                        break
            except BlockingIOError:
                pass
            except ConnectionResetError:
                closed = True
            if not closed:
                alive.append(s)
        assert len(alive) == 20, len(alive)
        for s in socks:
            s.close()
        time.sleep(0.5)
        late = StreamReader(server.port)  # room again once the others left
        assert tool_a_arrives(late), server.stderr
        late.close()
        assert server.stop() == 0, server.stderr


def test_port_taken_by_another_server_is_a_one_line_error(nirtrack):
    with Server(nirtrack, "--rate", 30) as first:
        result = run(nirtrack, "serve", "--port", first.port, timeout=60)
        assert result.returncode == 1
        assert f"port {first.port}" in result.stderr and "already in use" in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert first.stop() == 0


# ---- signals ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signals_mid_frame_stop_serve_cleanly(nirtrack, sig):
    rng = random.Random(int(sig))
    for _ in range(4):
        with Server(nirtrack, "--rate", 210, "--json") as server:
            client = StreamReader(server.port)
            client.send(v2_hello())
            time.sleep(rng.uniform(0.05, 0.6))
            assert server.stop(sig) == 0, server.stderr
            summary = summary_of(server)
            assert summary["frames_processed"] >= 0 and "server" in summary
            client.close()


def test_sigint_mid_track_keeps_whole_lines(nirtrack, sequence, scratch):
    seq, _, tracked = sequence
    out = scratch / "out.jsonl"
    proc = subprocess.Popen([nirtrack, "track", "--input", seq, "--out", out], stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while proc.poll() is None and time.time() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)  # after the first line, mid-run
    proc.wait(60)
    clean = {f["frame"]: f for f in tracked}
    for line in out.read_text().splitlines():
        frame = json.loads(line)  # every line whole
        assert frame == clean[frame["frame"]]


# ---- clock step ----------------------------------------------------------------------------------------
def test_source_clock_step_is_passed_over_and_poses_stay_true(nirtrack, sequence, scratch):
    """The tracker times everything with the steady clock (no wall clock in Logic/ but a calibration date
    and the one steady-to-UTC offset taken at start), so a wall-clock step changes nothing. The clock it
    takes from outside is the source's: here `timestamps.csv` steps back by 1000 s half way and forward
    by an hour later. Every frame is still sent once, in order, with the host's capture time (increasing),
    and every valid pose is the true one."""
    seq, truth, _ = sequence
    stepped = copy_sequence(seq, scratch / "seq")
    lines = (stepped / "timestamps.csv").read_text().splitlines()
    header, rows = lines[0], [l.split(",") for l in lines[1:]]
    offsets = [1000.0 if i < 3 else (0.0 if i < 6 else 3600.0) for i in range(len(rows))]
    for row, off in zip(rows, offsets):
        row[1] = f"{float(row[1]) + off:.9f}"
        row[2] = f"{float(row[2]) + off:.9f}"
    (stepped / "timestamps.csv").write_text(header + "\n" + "".join(",".join(r) + "\n" for r in rows))
    with Server(nirtrack, "--input", stepped, "--rate", 20, "--wait-clients", 2, "--exit-at-end", "--json",
                "--send-invalid", "--rig-check", "off") as server:  # a short sequence: no frames spent on the check
        client = StreamReader(server.port)
        client.send(v2_hello())
        time.sleep(0.5)  # the server has read the v2 hello before the second client starts the source
        starter = StreamReader(server.port)
        messages = client.all_until_closed(60)
        starter.close()
        assert server.wait(60) == 0, server.stderr
    tool_a = [m for m in transforms(messages) if m.device_name == "ToolAToTracker"
              and m.metadata.get("TransformStatus") != "MISSING"]
    assert [m.message_id for m in tool_a] == list(range(1, FRAMES + 1)), "a frame was lost or duplicated"
    stamps = [m.timestamp for m in tool_a]
    assert stamps == sorted(stamps) and abs(stamps[-1] - time.time()) < 60
    exact = summary_of(server)["frames_dropped"] == 0
    assert assert_valid_poses_match_truth(messages, truth, exact) > 0


# ---- disk full ------------------------------------------------------------------------------------------
@pytest.fixture()
def small_disk(scratch):
    """A 2 MiB tmpfs of our own (root only; skipped elsewhere)."""
    mount = scratch / "small_disk"
    mount.mkdir()
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mount)], capture_output=True)
    if result.returncode != 0:
        pytest.skip("cannot mount a tmpfs here: " + result.stderr.decode().strip())
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_disk_full_while_simulate_records_keeps_a_readable_sequence(nirtrack, small_disk, scratch):
    out = small_disk / "seq"
    result = run(nirtrack, "simulate", "--out", out, "--frames", 400, timeout=600)
    assert result.returncode == 1
    ours = [l for l in result.stderr.splitlines() if l.startswith("nirtrack")]
    assert len(ours) == 1 and "cannot write" in ours[0] and ("No space left on device" in ours[0] or "disk full" in ours[0]), result.stderr
    # Besides ours, only libpng's own report of the failed write (it prints to stderr itself).
    assert all(l.startswith(("nirtrack", "libpng")) for l in result.stderr.strip().splitlines()), result.stderr
    # What was recorded is a readable sequence: every image has its partner, every timestamps line is
    # whole, truth lines are whole, and `nirtrack track` reads it to the end.
    copy = scratch / "copy"
    shutil.copytree(out, copy)
    names = sorted(p.stem for p in (copy / "left").iterdir())
    assert names and names == sorted(p.stem for p in (copy / "right").iterdir())
    assert len(names) < 400
    truth = [json.loads(line) for line in (copy / "truth.jsonl").read_text().splitlines()]
    assert len(names) - 1 <= len(truth) <= len(names)
    tracked = scratch / "tracked.jsonl"
    run(nirtrack, "track", "--input", copy, "--out", tracked, check=True, timeout=600)
    assert len(tracked.read_text().splitlines()) == len(names)


def test_disk_full_while_track_writes_keeps_whole_lines(nirtrack, sequence, small_disk, scratch):
    seq, _, tracked = sequence
    filler = small_disk / "filler"
    with open(filler, "wb") as f:  # leave one page: room for a few tracking lines, not all
        try:
            f.write(b"\0" * (2 * 1024 * 1024 - 4096))
        except OSError:
            pass
    free = os.statvfs(small_disk).f_bavail * os.statvfs(small_disk).f_frsize
    out = small_disk / "out.jsonl"
    result = run(nirtrack, "track", "--input", seq, "--out", out, timeout=600)
    if sum(len(json.dumps(f, separators=(",", ":"))) + 1 for f in tracked) <= free:
        pytest.skip(f"{free} bytes free hold the whole output: the disk did not fill")
    assert result.returncode == 1
    assert "error writing" in result.stderr and "kept" in result.stderr
    clean = {f["frame"]: f for f in tracked}
    lines = out.read_text().splitlines()
    for line in lines:
        frame = json.loads(line)
        assert frame == clean[frame["frame"]]
    assert f"the {len(lines)} frames before it are kept" in result.stderr


def test_disk_full_while_serve_records_reports_the_loss_and_keeps_a_readable_recording(nirtrack, small_disk, scratch):
    """PlusServer's StopRecording, disk full half way: the reply is FAIL naming the error, the stream goes
    on, and what was written is a sequence `nirtrack track` reads to the end, one frame per whole line of
    tracking.jsonl."""
    with Server(nirtrack, "--rate", 30, "--recordings", small_disk, "--json") as server:
        client = StreamReader(server.port)
        client.send_raw(slicer_hello())
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 30) is not None, server.stderr
        client.send_raw(command_message(1, "StartRecording", '<Command Name="StartRecording" OutputFilename="Full" />'))
        deadline = time.time() + 20
        while time.time() < deadline and "recording stopped writing" not in server.stderr:
            client.next(0.2)
        assert "recording stopped writing" in server.stderr, "the 2 MiB disk did not fill in 20 s"
        client.send_raw(command_message(2, "StopRecording", '<Command Name="StopRecording" />'))
        reply = next_matching(client, lambda m: isinstance(m, tuple) and m[0] == "RTS_COMMAND"
                              and parse_rts_command(m)["id"] == 2, 30)
        assert reply is not None
        stop = parse_rts_command(reply)
        assert stop["metadata"]["Status"] == "FAIL", stop
        error = stop["metadata"]["Error"]
        assert "Failed to finalize file" in error and "disk full" in error, stop
        written, lost = (int(error.split("; ")[-1].split(" frames written, ")[0]),
                         int(error.split(" frames written, ")[1].split(" lost")[0]))
        assert written > 0 and lost > 0, error
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 10) is not None  # the stream goes on
        client.close()
        assert server.stop() == 0, server.stderr
    copy = scratch / "Full"
    shutil.copytree(small_disk / "Full", copy)
    lines = (copy / "tracking.jsonl").read_text().splitlines()
    whole = [json.loads(line) for line in lines]  # every line whole
    assert whole, "nothing was recorded before the disk filled"
    tracked = scratch / "tracked.jsonl"
    run(nirtrack, "track", "--input", copy, "--out", tracked, check=True, timeout=600)
    assert len(whole) == written
    assert len(tracked.read_text().splitlines()) == len(whole)
