"""nirtrack cameras / record against real Aravis cameras: a fake GigE Vision camera process
(arv-fake-gv-camera-0.8 on 127.0.0.1, started and killed here) and Aravis's in-process fake camera
(Fake_1). Recorded PNGs are checked by their own headers, independently of the program."""
import fcntl
import json
import os
import pathlib
import signal
import struct
import subprocess
import time

import pytest

from conftest import run

SERIAL = "NIRPYREC"
LOCK = "/tmp/nirtrack-arv-fake-gv-camera.lock"  # shared with the C++ tests: one camera per 127.0.0.1


def list_cameras(nirtrack):
    result = run(nirtrack, "cameras", "--json", check=True)
    return json.loads(result.stdout)["cameras"]


@pytest.fixture()
def fake_gv(nirtrack):
    with open(LOCK, "a+") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        process = subprocess.Popen(["arv-fake-gv-camera-0.8", "-i", "127.0.0.1", "-s", SERIAL],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.time() + 15
            while not any(c["serial"] == SERIAL for c in list_cameras(nirtrack)):
                assert process.poll() is None, "arv-fake-gv-camera-0.8 exited (UDP port 3956 busy?)"
                assert time.time() < deadline, "the fake GigE camera never showed up in discovery"
                time.sleep(0.2)
            yield process
        finally:
            process.kill()
            process.wait()


def png_header(path: pathlib.Path):
    """(width, height, bit depth, colour type) from the IHDR chunk; asserts the file is complete."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    assert data[12:16] == b"IHDR", path
    assert data[-8:-4] == b"IEND", f"{path} is truncated"
    width, height, depth, colour = struct.unpack(">IIBB", data[16:26])
    return width, height, depth, colour


def timestamp_rows(seq: pathlib.Path):
    lines = (seq / "timestamps.csv").read_text().strip().splitlines()
    assert lines[0].startswith("name,"), lines[0]
    return [line.split(",") for line in lines[1:]]


def test_cameras_lists_the_fake_gige_camera(nirtrack, fake_gv):
    cameras = list_cameras(nirtrack)
    camera = next(c for c in cameras if c["serial"] == SERIAL)
    assert camera["protocol"] == "GigEVision"
    assert camera["address"] == "127.0.0.1"
    assert all(c["protocol"] != "Fake" for c in cameras)  # only with --fake
    fake = json.loads(run(nirtrack, "cameras", "--fake", "--json", check=True).stdout)["cameras"]
    assert any(c["id"] == "Fake_1" for c in fake)
    text = run(nirtrack, "cameras", check=True).stdout
    assert SERIAL in text and "127.0.0.1" in text


@pytest.mark.parametrize("pixel_format,depth", [("Mono8", 8), ("Mono16", 16)])
def test_record_writes_every_frame(nirtrack, fake_gv, scratch, pixel_format, depth):
    seq = scratch / f"seq-{pixel_format}"
    result = run(nirtrack, "record", "--cameras", f"{SERIAL},Fake_1", "--out", seq, "--frames", 5,
                 "--pixel-format", pixel_format, "--trigger", "software", "--json", timeout=60)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["frames"] == 5 and summary["stopped"] == "frames"
    names = [f"{i:06d}.png" for i in range(5)]
    for side in ("left", "right"):
        assert sorted(p.name for p in (seq / side).iterdir()) == names
        for name in names:
            # The fake cameras' default image: 512 x 512 grey.
            assert png_header(seq / side / name) == (512, 512, depth, 0)
    rows = timestamp_rows(seq)
    assert [r[0] for r in rows] == [n[:-4] for n in names]
    times = [0.5 * (float(r[1]) + float(r[2])) for r in rows]
    assert times == sorted(times) and times[0] >= 0.0
    assert all(abs(float(r[1]) - float(r[2])) <= 0.05 for r in rows)


def test_record_with_rig_and_tools_writes_a_plus_sequence(nirtrack, fake_gv, scratch):
    # The fakes' images are 512 x 512: the paper rig with that image size and a centred principal point.
    rig_text = (pathlib.Path(os.environ["NIR_RESOURCES"]) / "Rigs" / "paper_rig.yml").read_text()
    rig_text = (rig_text.replace("image_width: 1280", "image_width: 512").replace("image_height: 1024", "image_height: 512")
                .replace("641.047", "256.0").replace("495.806", "256.0"))
    rig = scratch / "rig512.yml"
    rig.write_text(rig_text)
    seq = scratch / "tracked"
    tools = pathlib.Path(os.environ["NIR_RESOURCES"]) / "Tools"
    result = run(nirtrack, "record", "--cameras", f"{SERIAL},Fake_1", "--out", seq, "--frames", 4,
                 "--trigger", "software", "--rig", rig, "--tools", tools, "--json", timeout=60)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["frames"] == 4
    plus_file = seq / "tracked.igs.mha"
    header = plus_file.read_bytes().decode("latin-1")
    dim_size = next(line for line in header.splitlines() if line.startswith("DimSize ="))
    assert dim_size.split("=")[1].split() == ["0", "0", "4"]
    # Grey images hold no markers: every tool is in every frame, none of them visible (MISSING).
    for name in ("ToolA", "ToolB", "ToolC"):
        statuses = [line.split("=")[1].strip() for line in header.splitlines()
                    if line.startswith("Seq_Frame") and line.split("=")[0].strip().endswith(f"_{name}ToTrackerTransformStatus")]
        assert statuses == ["MISSING"] * 4, (name, statuses)
    assert sorted(p.name for p in (seq / "tools").iterdir()) == ["ToolA.json", "ToolB.json", "ToolC.json"]
    # Tools without a rig are refused before any camera is opened.
    refused = run(nirtrack, "record", "--cameras", f"{SERIAL},Fake_1", "--out", scratch / "norig", "--frames", 1,
                  "--tools", tools, timeout=30)
    assert refused.returncode != 0 and "--rig" in refused.stderr


def test_record_keeps_what_it_wrote_when_a_camera_is_lost(nirtrack, fake_gv, scratch):
    seq = scratch / "lost"
    process = subprocess.Popen([nirtrack, "record", "--cameras", f"{SERIAL},Fake_1", "--out", str(seq),
                                "--pixel-format", "Mono8", "--timeout", "1.5"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 20
        while not (seq / "left").is_dir() or len(list((seq / "left").iterdir())) < 3:
            assert process.poll() is None, process.stderr.read()
            assert time.time() < deadline, "no frames recorded"
            time.sleep(0.1)
        fake_gv.kill()
        fake_gv.wait()
        _, stderr = process.communicate(timeout=15)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode != 0
    last = stderr.strip().splitlines()[-1]
    assert SERIAL in last and "frames kept in" in last, stderr
    rows = timestamp_rows(seq)
    assert len(rows) >= 3
    for side in ("left", "right"):
        files = sorted((seq / side).iterdir())
        assert [p.stem for p in files] == [r[0] for r in rows]
        for path in files:
            png_header(path)


def test_record_stops_cleanly_on_interrupt(nirtrack, fake_gv, scratch):
    seq = scratch / "interrupted"
    process = subprocess.Popen([nirtrack, "record", "--cameras", f"{SERIAL},Fake_1", "--out", str(seq),
                                "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 20
    while not (seq / "timestamps.csv").exists() or len(timestamp_rows(seq)) < 2:
        assert process.poll() is None and time.time() < deadline
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=15)
    assert process.returncode == 0, stderr
    summary = json.loads(stdout)
    assert summary["stopped"] == "interrupted"
    assert summary["frames"] == len(timestamp_rows(seq)) >= 2


def test_record_refuses_bad_requests(nirtrack, scratch):
    result = run(nirtrack, "record", "--cameras", "Fake_1", "--out", scratch / "x")
    assert result.returncode != 0 and "two ids" in result.stderr
    result = run(nirtrack, "record", "--cameras", "Fake_1,NoSuchCamera7", "--out", scratch / "y")
    assert result.returncode != 0 and "NoSuchCamera7" in result.stderr
    existing = scratch / "existing"
    (existing / "left").mkdir(parents=True, exist_ok=True)
    (existing / "left" / "000000.png").write_bytes(b"")
    result = run(nirtrack, "record", "--cameras", "Fake_1,Fake_1", "--out", existing)
    assert result.returncode != 0 and "already holds images" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
