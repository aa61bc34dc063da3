"""StartRecording / StopRecording (PlusLib vtkPlusStartStopRecordingCommand) on `nirtrack serve
--recordings DIR`: a Slicer-like client records the live stream, the recording is a sequence folder
that `nirtrack track` replays to the same poses, at the same times, as the stream sent; file names that
would leave the recordings folder get a clear FAIL."""
import json
import time

import numpy as np
import pyigtl
import pytest

from conftest import run, sanitized
from serve_helpers import (Server, StreamReader, command_message, is_type, next_matching, old_command_message,
                           parse_rts_command, slicer_hello)


def ask(client, command_id, name, xml, timeout=30):
    client.send_raw(command_message(command_id, name, xml))
    reply = next_matching(client, lambda m: isinstance(m, tuple) and m[0] == "RTS_COMMAND"
                          and parse_rts_command(m)["id"] == command_id, timeout)
    assert reply is not None, f"no RTS_COMMAND for {name}"
    return parse_rts_command(reply)


def test_recording_replays_through_track_to_the_poses_the_stream_sent(nirtrack, scratch):
    recordings = scratch / "recordings"
    recordings.mkdir()
    with Server(nirtrack, "--rig-check", "off", "--rate", 20, "--recordings", recordings, "--json") as server:
        client = StreamReader(server.port)
        client.log = []  # every message, also those skipped while waiting for a reply
        client.send_raw(slicer_hello())
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 30) is not None, server.stderr

        r = ask(client, 1, "StartRecording",
                '<Command Name="StartRecording" CaptureDeviceId="CaptureDevice" OutputFilename="Run1.igs.mha" />')
        assert r["xml"] == ('<CommandReply Name="StartRecording" Status="SUCCESS" '
                            'Message="VirtualCapture (CaptureDevice) StartRecording successful."></CommandReply>')
        r = ask(client, 2, "StartRecording", '<Command Name="StartRecording" OutputFilename="Other" />')
        assert r["metadata"]["Error"] == ("VirtualCapture (CaptureDevice) StartRecording Recording to file is "
                                          "already in progress.")
        # Record at least 2 s and until 30 frames have been streamed since the start (under ASan the
        # server renders more slowly than 20 Hz).
        recorded_from = len(client.log)
        start = time.time()
        deadline = start + 2.0
        while time.time() < start + 60:
            streamed_since = {m.timestamp for m in client.log[recorded_from:] if isinstance(m, pyigtl.TransformMessage)}
            if time.time() >= deadline and len(streamed_since) >= 30:
                break
            client.next(0.5)
        deadline = time.time()
        r = ask(client, 3, "StopRecording", '<Command Name="StopRecording" CaptureDeviceId="CaptureDevice" />')
        assert r["metadata"]["Status"] == "SUCCESS", r
        prefix = "VirtualCapture (CaptureDevice) StopRecording Recording "
        message = r["metadata"]["Message"]
        assert message.startswith(prefix) and message.endswith(f" frames successful to file {recordings.resolve()}/Run1")
        frames_written = int(message[len(prefix):].split(" ")[0])
        dropped = int(r["metadata"]["FramesDropped"])
        assert frames_written + dropped >= 20
        if not sanitized():  # at 20 Hz the writer keeps up; under ASan it may fall behind (drops are counted)
            assert dropped == 0 and frames_written >= 20
        else:
            assert frames_written >= 5
        # Until the next recording: StopRecording again has nothing to stop.
        r = ask(client, 4, "StopRecording", '<Command Name="StopRecording" />')
        assert r["metadata"]["Error"] == "VirtualCapture (CaptureDevice) StopRecording No frames to record."
        # The stream goes on.
        while time.time() < deadline + 1.0:
            client.next(0.5)
        client.close()
        assert server.stop() == 0, server.stderr

    summary = json.loads(server.stdout.strip().splitlines()[-1])
    print("recording at 20 Hz: frames written", frames_written, "dropped", dropped, "processed fps",
          summary["processed_fps"], "end-to-end p50/p99 ms", summary["latency"]["end_to_end"]["p50_ms"],
          summary["latency"]["end_to_end"]["p99_ms"])
    run_folder = recordings / "Run1"
    for part in ("left", "right", "timestamps.csv", "rig.yml", "tools", "tracking.jsonl", "Run1.igs.mha"):
        assert (run_folder / part).exists(), part
    assert len(list((run_folder / "left").glob("*.png"))) == frames_written
    replay = scratch / "replay.jsonl"
    run(nirtrack, "track", "--input", run_folder, "--out", replay, check=True, timeout=300)
    tracked = [json.loads(line) for line in replay.read_text().splitlines() if line.strip()]
    assert len(tracked) == frames_written

    # The live stream's frames, by their UTC timestamp (the recording's time too); every tool of a
    # frame carries the frame's time.
    by_time = {}
    for m in client.log:
        if isinstance(m, pyigtl.TransformMessage) and "TipTo" not in m.device_name:
            by_time.setdefault(m.timestamp, {})[m.device_name] = m
    times = np.array(sorted(by_time))
    compared = 0
    for frame in tracked:
        assert abs(frame["timestamp"] - time.time()) < 600  # UTC seconds, not seconds since start
        nearest = times[np.argmin(np.abs(times - frame["timestamp"]))]
        # 32.32-bit fixed point on the wire, %.9f in timestamps.csv: equal to well under 0.1 ms.
        streamed = by_time[nearest] if abs(nearest - frame["timestamp"]) < 1e-4 else {}
        if not streamed:  # a frame with no valid tool sends nothing
            assert not any(t["visible"] for t in frame["tools"]), f"recorded frame {frame['frame']} was not streamed"
        for tool in frame["tools"]:
            live = streamed.get(f"{tool['name']}ToTracker")
            if not tool["visible"]:
                assert live is None, f"frame {frame['frame']}: the stream sent a pose the replay finds invisible"
                continue
            assert live is not None, f"frame {frame['frame']}: {tool['name']} visible in the replay, not streamed"
            expected = np.asarray(tool["matrix"])
            np.testing.assert_allclose(live.matrix[:3, :3], expected[:3, :3], atol=2e-6)
            np.testing.assert_allclose(live.matrix[:3, 3], expected[:3, 3], atol=2e-3)
            compared += 1
    assert compared >= frames_written  # the stylus and the reference tool, most frames

    # tracking.jsonl holds what was tracked live: the replay finds the same.
    live_tracked = [json.loads(line) for line in (run_folder / "tracking.jsonl").read_text().splitlines()]
    assert [f["timestamp"] for f in live_tracked] == pytest.approx([f["timestamp"] for f in tracked], abs=1e-6)
    for a, b in zip(live_tracked, tracked):
        assert [t["visible"] for t in a["tools"]] == [t["visible"] for t in b["tools"]]

    # Run1/Run1.igs.mha, the PLUS sequence Slicer opens, holds the same frames as tracking.jsonl.
    plus_file = run_folder / "Run1.igs.mha"
    assert plus_file.exists()
    header = plus_file.read_bytes().decode("latin-1")
    dim_size = next(line for line in header.splitlines() if line.startswith("DimSize ="))
    assert dim_size.split("=")[1].split() == ["0", "0", str(frames_written)]  # the count is padded
    from_plus = scratch / "from_plus.jsonl"
    run(nirtrack, "convert", "--input", plus_file, "--out", from_plus, check=True, timeout=60)
    plus_frames = [json.loads(line) for line in from_plus.read_text().splitlines() if line.strip()]
    assert len(plus_frames) == len(live_tracked)
    for a, b in zip(plus_frames, live_tracked):
        assert a["timestamp"] == pytest.approx(b["timestamp"], abs=1e-9)
        for ta, tb in zip(a["tools"], b["tools"]):
            assert ta["name"] == tb["name"] and ta["visible"] == tb["visible"]
            if tb["visible"]:
                np.testing.assert_allclose(np.asarray(ta["matrix"]), np.asarray(tb["matrix"]), rtol=0, atol=1e-9)


def test_file_names_that_leave_the_recordings_folder_are_refused(nirtrack, scratch):
    recordings = scratch / "recordings"
    recordings.mkdir()
    (recordings / "Taken").mkdir()
    with Server(nirtrack, "--rig-check", "off", "--rate", 20, "--recordings", recordings) as server:
        client = StreamReader(server.port)
        client.send_raw(slicer_hello())
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 30) is not None, server.stderr
        base = "VirtualCapture (CaptureDevice) StartRecording Failed to open file "
        for i, (name, why) in enumerate([("../escape.mha", "leaves the recordings folder"),
                                         ("a/../../escape", "leaves the recordings folder"),
                                         ("/tmp/escape", "absolute path"),
                                         ("Taken", "already exists")]):
            r = ask(client, 10 + i, "StartRecording", f'<Command Name="StartRecording" OutputFilename="{name}" />')
            assert r["metadata"]["Status"] == "FAIL"
            assert r["metadata"]["Error"].startswith(base + name + ". "), r
            assert why in r["metadata"]["Error"]
        # The old form is refused the same way.
        client.send_raw(old_command_message(77, '<Command Name="StartRecording" OutputFilename="../x" />'))
        reply = next_matching(client, is_type("STRING", "ACK_77"))
        assert reply.string == '<CommandReply Status="FAIL" Message="Command failed. See error message." />'
        # An unknown capture device is not ours.
        r = ask(client, 20, "StartRecording", '<Command Name="StartRecording" CaptureDeviceId="Capture2" />')
        assert r["metadata"]["Error"] == "VirtualCapture has not been found (Capture2), StartRecording"
        client.close()
        assert server.stop() == 0
    assert not (scratch / "escape.mha").exists() and not (scratch / "escape").exists()
    assert not (scratch / "x").exists()
    assert sorted(p.name for p in recordings.iterdir()) == ["Taken"]


def test_a_missing_recordings_folder_is_a_clear_error(nirtrack, scratch):
    result = run(nirtrack, "serve", "--port", "0", "--recordings", scratch / "nope")
    assert result.returncode != 0
    assert "recordings folder" in result.stderr and "does not exist" in result.stderr
