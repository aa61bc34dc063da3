"""What `nirtrack serve` sends equals what `nirtrack track` computes on the same frames: a sequence
rendered by `nirtrack simulate` is tracked offline and replayed through the server to a header-v1 and a
header-v2 client (pyigtl's parser), frame by frame. The stream's timestamps are UTC capture times, so
frames are matched by the header-v2 MESSAGE_ID (the n-th published frame) and, for the v1 client, by
the timestamp the v2 client saw with that id."""
import json
import time

import numpy as np
import pyigtl
import pytest

from conftest import run
from serve_helpers import Server, StreamReader, transforms, v2_hello

FRAMES = 24


@pytest.fixture(scope="module")
def sequence(nirtrack, tmp_path_factory):
    folder = tmp_path_factory.mktemp("serve_track")
    seq = folder / "seq"
    run(nirtrack, "simulate", "--out", seq, "--frames", FRAMES, check=True, timeout=600)
    track = folder / "track.jsonl"
    run(nirtrack, "track", "--input", seq, "--out", track, check=True, timeout=600)
    frames = [json.loads(line) for line in track.read_text().splitlines() if line.strip()]
    assert len(frames) == FRAMES
    tools = {json.loads(p.read_text())["name"]: json.loads(p.read_text()) for p in (seq / "tools").glob("*.json")}
    return seq, frames, tools


def frames_by_id(v2_messages):
    """message_id -> {device: message}, and timestamp -> message_id."""
    table, ids = {}, {}
    for m in transforms(v2_messages):
        if "TipTo" in m.device_name:
            continue
        table.setdefault(m.message_id, {})[m.device_name] = m
        ids[m.timestamp] = m.message_id
    return table, ids


def test_every_tool_of_every_frame_equals_nirtrack_track(nirtrack, sequence):
    seq, frames, tools = sequence
    assert any(t["visible"] for f in frames for t in f["tools"]), "the simulated sequence shows no tool"
    with Server(nirtrack, "--rig-check", "off", "--input", seq, "--rate", 30, "--wait-clients", 2, "--exit-at-end") as server:
        v2 = StreamReader(server.port)
        v2.send(v2_hello())
        time.sleep(0.5)  # the server has read the v2 hello before the frames start
        v1 = StreamReader(server.port)
        v1_messages = v1.all_until_closed(120)
        v2_messages = v2.all_until_closed(30)
        assert server.wait(60) == 0, server.stderr

    # Tips, sent on connect: <Tool>TipTo<Tool> is the tool definition's tip.
    for name, tool in tools.items():
        tip_name = f"{name}TipTo{name}"
        tips = [m for m in transforms(v1_messages) if m.device_name == tip_name]
        if "tip" in tool:
            assert tips, f"no {tip_name}"
            np.testing.assert_allclose(tips[0].matrix[:3, 3], tool["tip"], atol=1e-3)
            np.testing.assert_allclose(tips[0].matrix[:3, :3], np.eye(3), atol=1e-7)
        else:
            assert not tips

    v2_frames, id_of_time = frames_by_id(v2_messages)
    v1_frames = {}
    for m in transforms(v1_messages):
        if "TipTo" not in m.device_name:
            assert m.timestamp in id_of_time, "the v1 client got a frame the v2 client did not"
            v1_frames.setdefault(id_of_time[m.timestamp], {})[m.device_name] = m
    # UTC seconds of the capture (host clock), not the sequence's own times.
    assert all(abs(t - time.time()) < 600 for t in id_of_time)
    compared = 0
    for index, frame in enumerate(frames):
        for tool in frame["tools"]:
            device = f"{tool['name']}ToTracker"
            sent_v1 = v1_frames.get(index + 1, {}).get(device)
            sent_v2 = v2_frames.get(index + 1, {}).get(device)
            if tool["visible"]:
                assert sent_v2 is not None, f"frame {frame['frame']}: v2 client got no {device}"
                assert sent_v2.header_version == 2
                expected = np.asarray(tool["matrix"])
                assert sent_v1 is not None, f"frame {frame['frame']}: v1 client got no {device}"
                np.testing.assert_allclose(sent_v1.matrix[:3, :3], expected[:3, :3], atol=2e-6)
                np.testing.assert_allclose(sent_v1.matrix[:3, 3], expected[:3, 3], atol=2e-3)
                np.testing.assert_allclose(sent_v2.matrix, sent_v1.matrix, atol=0)
                assert sent_v2.metadata == {"TransformStatus": "OK", "TransformValid": "1"}
                compared += 1
            else:
                # Not visible: no TRANSFORM at all, on either header version (PlusServer's default).
                assert sent_v1 is None, f"frame {frame['frame']}: v1 client got invisible {device}"
                assert sent_v2 is None, f"frame {frame['frame']}: v2 client got invisible {device}"
    assert compared >= FRAMES  # at least one tool per frame on average


def test_after_the_source_ends_no_pose_stays_valid(nirtrack, sequence):
    """With --send-invalid, once frames stop every tool's last word is MISSING; by default nothing more
    is sent for them (PlusServer's behaviour: the client sees the stream stop)."""
    seq, frames, tools = sequence
    with Server(nirtrack, "--rig-check", "off", "--input", seq, "--rate", 30, "--max-frames", 6, "--stale-after", 0.2,
                "--wait-clients", 1) as server:
        v2 = StreamReader(server.port)
        v2.send(v2_hello())
        timed = []
        deadline = time.time() + 3
        while time.time() < deadline:
            m = v2.next(0.5)
            if m is not None:
                timed.append((time.time(), m))
        poses = [(t, m) for t, m in timed if isinstance(m, pyigtl.TransformMessage) and "TipTo" not in m.device_name]
        assert poses and all(m.metadata["TransformValid"] == "1" for _, m in poses)
        assert len({m.message_id for _, m in poses}) <= 6
        # Nothing but keep-alives (and tips) in the last second.
        assert not [m for t, m in poses if t > deadline - 1.0]
        assert any(isinstance(m, tuple) and m[0] == "STATUS" for _, m in timed[-5:])
        v2.close()
        assert server.stop() == 0
    with Server(nirtrack, "--rig-check", "off", "--input", seq, "--rate", 30, "--max-frames", 6, "--stale-after", 0.2,
                "--wait-clients", 1, "--send-invalid") as server:
        v2 = StreamReader(server.port)
        v2.send(v2_hello())
        messages = []
        deadline = time.time() + 4  # 6 frames at 30 Hz, then well past --stale-after
        while time.time() < deadline:
            m = v2.next(0.5)
            if m is not None:
                messages.append(m)
        poses = [m for m in transforms(messages) if "TipTo" not in m.device_name]
        assert any(m.metadata["TransformValid"] == "1" for m in poses), server.stderr
        # Once frames stop, every tool's last word is MISSING / not valid: no stale pose stays valid.
        for name in tools:
            last = [m for m in poses if m.device_name == f"{name}ToTracker"][-1]
            assert last.metadata == {"TransformStatus": "MISSING", "TransformValid": "0"}
            np.testing.assert_allclose(last.matrix, np.eye(4))
        # And the keep-alive STATUS keeps coming (a type pyigtl does not decode: a raw tuple).
        assert any(isinstance(m, tuple) and m[0] == "STATUS" for m in messages[-5:])
        v2.close()
        assert server.stop() == 0
