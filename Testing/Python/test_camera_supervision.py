"""Live cameras that fail and come back, against real Aravis fake GigE cameras (arv-fake-gv-camera-0.8).

Each test makes its own network namespace holding two fake cameras, one on 127.0.0.1 and one on
127.0.0.2, and runs nirtrack inside it (`ip netns exec`); the test's OpenIGTLink client joins the
namespace from one thread (setns) to connect. Nothing touches the host's loopback, so these tests
run beside the other camera tests. The fakes draw a ramp, not markers: frames flowing means every
tool is reported OUT_OF_VIEW in each frame; no frames means the server reports them MISSING.

Independent truth: the fakes' own logs (`-d stream-thread:info` prints each GVSP packet the fake
drops on purpose, with its frame id) for losses; process kill/restart times for outages.
"""
import contextlib
import ctypes
import json
import math
import os
import pathlib
import re
import signal
import socket
import subprocess
import threading
import time

import pyigtl
import pytest

from conftest import run, sanitized
from serve_helpers import Server, StreamReader, v2_hello

LEFT, RIGHT = "NIRSUPL", "NIRSUPR"
CLONE_NEWNET = 0x40000000


def _sh(*args):
    subprocess.run(args, check=True, capture_output=True, timeout=10)


class Namespace:
    def __init__(self, name, nirtrack, scratch):
        self.name = name
        _sh("ip", "netns", "add", name)
        _sh("ip", "-n", name, "link", "set", "lo", "up")
        _sh("ip", "-n", name, "addr", "add", "127.0.0.2/8", "dev", "lo")
        self.fakes = {}
        self.nirtrack = nirtrack
        # nirtrack inside the namespace, for serve_helpers.Server (exec: signals reach nirtrack itself).
        self.wrapper = scratch / "nirtrack-in-netns.sh"
        self.wrapper.write_text(f'#!/bin/sh\nexec ip netns exec {name} {nirtrack} "$@"\n')
        self.wrapper.chmod(0o755)

    def start_fake(self, serial, address, *extra, log=None):
        out = open(log, "w") if log else subprocess.DEVNULL
        self.fakes[serial] = subprocess.Popen(
            ["ip", "netns", "exec", self.name, "arv-fake-gv-camera-0.8", "-i", address, "-s", serial, *extra],
            stdout=out, stderr=out)
        return self.fakes[serial]

    def kill_fake(self, serial):
        process = self.fakes.pop(serial)
        process.kill()
        process.wait()

    def run(self, *args, timeout=60):
        return subprocess.run([str(self.wrapper), *map(str, args)], capture_output=True, text=True, timeout=timeout)

    def wait_for(self, *serials, timeout=10):
        deadline = time.time() + timeout
        while True:
            listed = json.loads(self.run("cameras", "--json").stdout or '{"cameras": []}')["cameras"]
            if all(any(c["serial"] == s for c in listed) for s in serials):
                return
            for serial, process in self.fakes.items():
                assert process.poll() is None, f"fake camera {serial} exited"
            assert time.time() < deadline, f"fake cameras {serials} never showed up: {listed}"
            time.sleep(0.1)

    def connect(self, port):
        """A StreamReader whose socket lives in the namespace (created by a thread that joined it)."""
        made = {}

        def join_and_connect():
            libc = ctypes.CDLL(None, use_errno=True)
            fd = os.open(f"/run/netns/{self.name}", os.O_RDONLY)
            try:
                if libc.setns(fd, CLONE_NEWNET) != 0:
                    made["error"] = OSError(ctypes.get_errno(), "setns")
                    return
            finally:
                os.close(fd)
            made["sock"] = socket.create_connection(("127.0.0.1", port), timeout=10)

        thread = threading.Thread(target=join_and_connect)
        thread.start()
        thread.join(10)
        if "error" in made:
            raise made["error"]
        return StreamReader.from_socket(made["sock"])

    def close(self):
        for serial in list(self.fakes):
            self.kill_fake(serial)
        subprocess.run(["ip", "netns", "del", self.name], capture_output=True, timeout=10)


@pytest.fixture()
def netns(nirtrack, scratch, request):
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root")
    name = f"nir{os.getpid() % 100000}{request.node.name[-12:]}".replace("[", "").replace("]", "")[:15]
    subprocess.run(["ip", "netns", "del", name], capture_output=True)
    ns = Namespace(name, nirtrack, scratch)
    try:
        yield ns
    finally:
        ns.close()


@pytest.fixture()
def two_fakes(netns, scratch):
    netns.start_fake(LEFT, "127.0.0.1")
    netns.start_fake(RIGHT, "127.0.0.2")
    netns.wait_for(LEFT, RIGHT)
    return netns


def write_rig(resources, scratch, size=512, serials=(LEFT, RIGHT)):
    """The paper rig at the fakes' image size (intrinsics do not matter: nothing is detected)."""
    text = (resources / "Rigs" / "paper_rig.yml").read_text()
    text = re.sub(r"image_width: \d+", f"image_width: {size}", text)
    text = re.sub(r"image_height: \d+", f"image_height: {size}", text)
    text = re.sub(r"\ncamera_serials:.*", "", text)
    if serials:
        text += f'camera_serials: [ "{serials[0]}", "{serials[1]}" ]\n'
    path = scratch / f"rig-{size}-{'-'.join(serials or ['none'])}.yml"
    path.write_text(text)
    return path


def status_text(message):
    """The text of a STATUS message (serve_helpers returns unknown types as (type, header, body))."""
    if isinstance(message, tuple) and message[0] == "STATUS":
        body = message[2]
        start = body.find(b"cameras:")
        if start < 0:
            start = 30 if message[1].get("header_version", 1) < 2 else 42
        return body[start:].split(b"\0", 1)[0].decode(errors="replace")
    return None


def transform_status(message):
    if isinstance(message, pyigtl.TransformMessage) and message.device_name == "ToolAToTracker":
        return message.metadata.get("TransformStatus")
    return None


def test_a_camera_killed_mid_stream_is_reported_and_comes_back(two_fakes, resources, scratch):
    ns = two_fakes
    rig = write_rig(resources, scratch)
    # --send-invalid: every frame's tools arrive (identity + status), so the test sees OUT_OF_VIEW per
    # frame and MISSING when frames stop (by default invalid tools are not sent at all).
    with Server(str(ns.wrapper), "--cameras", f"{LEFT},{RIGHT}", "--rig", rig, "--metrics-interval", "0.5",
                "--send-invalid", "--json") as server:
        client = ns.connect(server.port)
        client.send(v2_hello())
        # Frames flow: every tool OUT_OF_VIEW per frame (no markers in the fake images).
        deadline = time.time() + 10
        while transform_status(client.next(1.0)) != "OUT_OF_VIEW":
            assert time.time() < deadline, server.stderr
        ns.kill_fake(RIGHT)
        killed = time.time()
        missing_at = lost_status = None
        # The tools go MISSING at once (asserted below); the camera is examined after 0.5 s of silence
        # and its reason reaches the next STATUS, which a loaded sanitized build can delay past 3 s.
        lost_within = 8.0 if sanitized() else 3.0
        while time.time() < killed + lost_within and not (missing_at and lost_status):
            m = client.next(0.5)
            if transform_status(m) == "MISSING" and missing_at is None:
                missing_at = time.time()
            text = status_text(m)
            if text and "LOST" in text and RIGHT in text:
                lost_status = text
        assert missing_at is not None, "tools were never reported MISSING: " + server.stderr
        assert missing_at - killed < 0.5
        assert lost_status and "right" in lost_status and "stopped answering" in lost_status, lost_status
        time.sleep(1.0)
        assert server.proc.poll() is None, "serve ended with a camera gone: " + server.stderr
        ns.start_fake(RIGHT, "127.0.0.2")
        restarted = time.time()
        back_at = None
        while time.time() < restarted + 6.0:
            if transform_status(client.next(0.5)) == "OUT_OF_VIEW":
                back_at = time.time()
                break
        assert back_at is not None, "tracking did not resume: " + server.stderr
        assert back_at - restarted < 3.0
        assert not client.closed
        client.close()
        assert server.stop() == 0, server.stderr
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["server"]["clients_accepted"] == 1  # the one client was never dropped
    # Once for the kill; a loaded machine (a sanitizer build) may see the camera's first frames after it
    # came back as a stall and reopen it once more.
    assert 1 <= summary["cameras"]["right"]["reconnects"] <= 2, summary["cameras"]["right"]
    assert summary["cameras"]["left"]["reconnects"] == 0
    print(f"outage: tools MISSING {1e3 * (missing_at - killed):.0f} ms after the kill; tracking back "
          f"{back_at - restarted:.2f} s after the restart")


def test_a_camera_paused_for_three_seconds_comes_back(two_fakes, resources, scratch):
    # SIGSTOP: the camera neither streams nor answers, then resumes where it was (a cable knocked out).
    ns = two_fakes
    rig = write_rig(resources, scratch)
    with Server(str(ns.wrapper), "--cameras", f"{LEFT},{RIGHT}", "--rig", rig, "--send-invalid", "--json") as server:
        client = ns.connect(server.port)
        client.send(v2_hello())
        deadline = time.time() + 10
        while transform_status(client.next(1.0)) != "OUT_OF_VIEW":
            assert time.time() < deadline, server.stderr
        ns.fakes[RIGHT].send_signal(signal.SIGSTOP)
        time.sleep(3.0)
        ns.fakes[RIGHT].send_signal(signal.SIGCONT)
        resumed = time.time()
        back_at = None
        while time.time() < resumed + 8.0:
            if transform_status(client.next(0.5)) == "OUT_OF_VIEW":
                back_at = time.time()
                break
        # A camera that was frozen answers again at once but may deliver only incomplete frames at
        # first, so the supervisor can reopen it a second time: 0.6 s on an idle machine, up to 4 s
        # with the machine's two cores busy.
        assert back_at is not None and back_at - resumed < 6.0, server.stderr
        assert not client.closed and server.proc.poll() is None
        client.close()
        assert server.stop() == 0, server.stderr
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["server"]["clients_accepted"] == 1
    print(f"pause: camera stopped 3 s; tracking back {back_at - resumed:.2f} s after it resumed")


def test_packet_loss_is_counted_per_camera(netns, scratch):
    # The left fake drops each GVSP packet with probability 5 per thousand (-r 5, arv-fake-gv-camera's
    # own option); it does not answer resend requests, so a frame that lost any of its packets
    # (leader, payload, trailer) arrives incomplete. Expected share of damaged frames:
    # 1 - (1 - p)^packets_per_frame, packets from the negotiated packet size.
    ratio = 5e-3
    netns.start_fake(LEFT, "127.0.0.1", "-r", "5")
    netns.start_fake(RIGHT, "127.0.0.2")
    netns.wait_for(LEFT, RIGHT)
    seq = scratch / "seq"
    result = netns.run("record", "--cameras", f"{LEFT},{RIGHT}", "--out", seq, "--duration", 6, "--json",
                       timeout=60)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    left, right = summary["cameras"]["left"], summary["cameras"]["right"]
    packet = int(re.search(r"left \S+:.*GevSCPSPacketSize (\d+) bytes", result.stderr).group(1))
    packets_per_frame = math.ceil(512 * 512 / (packet - 36)) + 2  # IP + UDP + GVSP headers: 36 bytes
    expected = 1 - (1 - ratio) ** packets_per_frame
    frames = left["images"] + left["incomplete"] + left["missing"]
    observed = (left["incomplete"] + left["missing"]) / frames
    sigma = math.sqrt(expected * (1 - expected) / frames)
    assert frames > 100
    assert abs(observed - expected) < 3 * sigma + 0.02, (observed, expected, left)
    # Counted per camera: the right fake drops nothing on purpose. A loaded machine may still lose the odd
    # packet on the loopback (a socket buffer that overflowed), never a share like the left's.
    right_damaged = right["incomplete"] + right["missing"]
    assert right_damaged <= max(2, 0.2 * (left["incomplete"] + left["missing"])), (right, left)
    # Left frames lost leave right frames without a partner, counted as such (free-running cameras
    # drift, so some right frames pair with the next left exposure instead: not one for one).
    assert right["unpaired"] >= 0.5 * left["incomplete"]
    # timestamps.csv carries both cameras' frame ids: the left ids skip the lost frames.
    rows = [line.split(",") for line in (seq / "timestamps.csv").read_text().splitlines()]
    assert rows[0] == ["name", "left_timestamp_s", "right_timestamp_s", "left_frame_id", "right_frame_id"]
    left_ids = []
    for r in rows[1:]:  # GigE Vision 1.x ids wrap from 65535 to 1
        i = int(r[3])
        while left_ids and i < left_ids[-1] - 32767:
            i += 65535
        left_ids.append(i)
    assert left_ids == sorted(set(left_ids)) and len(left_ids) == summary["frames"]
    skipped = (left_ids[-1] - left_ids[0] + 1) - len(left_ids)
    assert skipped >= 0.8 * (left["incomplete"] + left["missing"]) - 3
    print(f"packet loss -r 5 ({packets_per_frame} packets/frame): expected {100 * expected:.1f}% of "
          f"{frames} frames damaged, counted {100 * observed:.1f}% ({left['incomplete']} incomplete, "
          f"{left['missing']} missing)")


def test_free_running_cameras_at_different_rates_are_warned_about(two_fakes, resources, scratch):
    ns = two_fakes
    # Leave the right fake at 23 Hz (accepted settings stay in the camera), the left at its 25 Hz
    # (Fake_1, Aravis's in-process fake, is only the other half of that recording).
    result = ns.run("record", "--cameras", f"{RIGHT},Fake_1", "--out", scratch / "set-rate", "--frames", 1,
                    "--rate", 23)
    assert result.returncode == 0, result.stderr
    rig = write_rig(resources, scratch)
    with Server(str(ns.wrapper), "--cameras", f"{LEFT},{RIGHT}", "--rig", rig, "--metrics-interval", "1",
                "--json") as server:
        deadline = time.time() + 8
        while "not synchronised" not in server.stderr:
            assert time.time() < deadline, server.stderr
            time.sleep(0.1)
        assert server.stop() == 0
    warning = next(line for line in server.stderr_lines if "not synchronised" in line)
    assert "hardware trigger" in warning
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["cameras"]["skew_spread_ms"] > 4.0  # a tenth of the 40 ms period
    print("skew warning:", warning.strip())


def test_software_trigger_tracks_and_pairs_by_frame_id(two_fakes, resources, scratch):
    ns = two_fakes
    rig = write_rig(resources, scratch)
    with Server(str(ns.wrapper), "--cameras", f"{LEFT},{RIGHT}", "--rig", rig, "--trigger", "software",
                "--json", "--max-frames", 20, "--exit-at-end") as server:
        code = server.wait(30)
    assert code == 0, server.stderr
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["frames_processed"] == 20
    assert "by frame id" in server.stderr
    assert abs(summary["cameras"]["skew_abs_max_ms"]) < 50


def test_settings_are_refused_restored_and_read_back(two_fakes, resources, scratch):
    ns = two_fakes
    result = ns.run("record", "--cameras", f"{LEFT},{RIGHT}", "--out", scratch / "bayer", "--frames", 2,
                    "--pixel-format", "BayerRG8")
    assert result.returncode != 0
    assert "BayerRG8" in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    # The refused format was not left in the camera: serve with the camera's own format works.
    rig = write_rig(resources, scratch)
    with Server(str(ns.wrapper), "--cameras", f"{LEFT},{RIGHT}", "--rig", rig, "--json", "--max-frames", 5,
                "--exit-at-end") as server:
        assert server.wait(30) == 0, server.stderr
    assert "PixelFormat Mono8" in server.stderr
    # A clamp is read back and reported; impossible values are refused before any camera is touched.
    for bad in (["--rate", "-5"], ["--exposure", "-10"], ["--gain", "-1"]):
        result = ns.run("record", "--cameras", f"{LEFT},{RIGHT}", "--out", scratch / "bad", *bad)
        assert result.returncode != 0 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    result = ns.run("record", "--cameras", f"{LEFT},{RIGHT}", "--out", scratch / "clamped", "--frames", 2,
                    "--rate", 100000)
    assert result.returncode == 0, result.stderr
    assert "asked 100000" in result.stderr and "1000 Hz" in result.stderr, result.stderr


def test_early_checks_refuse_within_two_seconds(two_fakes, resources, scratch):
    ns = two_fakes
    rig = write_rig(resources, scratch)

    def refused(*args):
        start = time.time()
        result = ns.run("serve", "--port", 0, *args, timeout=30)
        elapsed = time.time() - start
        assert result.returncode != 0 and "listening on" not in result.stdout, result.stdout
        return result.stderr.strip().splitlines()[-1], elapsed

    # The same camera by serial and by address.
    line, elapsed = refused("--cameras", f"{LEFT},127.0.0.1", "--rig", rig)
    assert "same camera" in line and elapsed < 2.0, (line, elapsed)
    # A camera held by another program.
    holder = subprocess.Popen([str(ns.wrapper), "record", "--cameras", f"{RIGHT},{LEFT}", "--out",
                               str(scratch / "holder"), "--duration", "20"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 10
        while not (scratch / "holder" / "timestamps.csv").exists():
            assert holder.poll() is None and time.time() < deadline, holder.stderr.read() if holder.poll() else ""
            time.sleep(0.1)
        line, elapsed = refused("--cameras", f"{LEFT},{RIGHT}", "--rig", rig)
        assert "in use by another program" in line and elapsed < 2.0, (line, elapsed)
    finally:
        holder.send_signal(signal.SIGINT)
        holder.communicate(timeout=15)
    # A rig calibrated for other cameras, or at another image size.
    line, _ = refused("--cameras", f"{LEFT},{RIGHT}", "--rig", write_rig(resources, scratch, serials=("A1", "B2")))
    assert "calibrated for cameras A1,B2" in line, line
    line, _ = refused("--cameras", f"{LEFT},{RIGHT}", "--rig", write_rig(resources, scratch, serials=(RIGHT, LEFT)))
    assert "swapped" in line, line
    line, _ = refused("--cameras", f"{LEFT},{RIGHT}", "--rig", write_rig(resources, scratch, size=640))
    assert "512x512" in line and "640x640" in line, line
