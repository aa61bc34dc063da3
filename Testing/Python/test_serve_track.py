"""What `nirtrack serve` sends equals what `nirtrack track` computes on the same frames: a sequence
rendered by `nirtrack simulate` is tracked offline and replayed through the server to a header-v1 and a
header-v2 client (pyigtl's parser), frame by frame, matched by the source timestamps."""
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


def by_timestamp(messages):
    table = {}
    for m in transforms(messages):
        table.setdefault(round(m.timestamp, 5), {})[m.device_name] = m
    return table


def test_every_tool_of_every_frame_equals_nirtrack_track(nirtrack, sequence):
    seq, frames, tools = sequence
    assert any(t["visible"] for f in frames for t in f["tools"]), "the simulated sequence shows no tool"
    with Server(nirtrack, "--input", seq, "--rate", 30, "--wait-clients", 2, "--exit-at-end") as server:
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

    v1_frames = by_timestamp(v1_messages)
    v2_frames = by_timestamp(v2_messages)
    compared = 0
    for frame in frames:
        key = round(frame["timestamp"], 5)
        for tool in frame["tools"]:
            device = f"{tool['name']}ToTracker"
            sent_v1 = v1_frames.get(key, {}).get(device)
            sent_v2 = v2_frames.get(key, {}).get(device)
            assert sent_v2 is not None, f"frame {frame['frame']}: v2 client got no {device}"
            assert sent_v2.header_version == 2
            if tool["visible"]:
                expected = np.asarray(tool["matrix"])
                assert sent_v1 is not None, f"frame {frame['frame']}: v1 client got no {device}"
                np.testing.assert_allclose(sent_v1.matrix[:3, :3], expected[:3, :3], atol=2e-6)
                np.testing.assert_allclose(sent_v1.matrix[:3, 3], expected[:3, 3], atol=2e-3)
                np.testing.assert_allclose(sent_v2.matrix, sent_v1.matrix, atol=0)
                assert sent_v2.metadata == {"TransformStatus": "OK", "TransformValid": "1"}
                compared += 1
            else:
                # Not visible: absent for v1 clients, flagged (identity) for v2 clients; never a stale pose.
                assert sent_v1 is None, f"frame {frame['frame']}: v1 client got invisible {device}"
                assert sent_v2.metadata == {"TransformStatus": "OUT_OF_VIEW", "TransformValid": "0"}
                np.testing.assert_allclose(sent_v2.matrix, np.eye(4))
    assert compared >= FRAMES  # at least one tool per frame on average


def test_after_the_source_ends_no_pose_stays_valid(nirtrack, sequence):
    seq, frames, tools = sequence
    with Server(nirtrack, "--input", seq, "--rate", 30, "--max-frames", 6, "--stale-after", 0.2,
                "--wait-clients", 1) as server:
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
