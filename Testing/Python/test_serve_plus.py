"""`nirtrack serve` as PlusServer speaks OpenIGTLink, checked with clients that greet like Slicer's
OpenIGTLinkIF (a header-v2 STATUS with metadata first, vtkMRMLIGTLConnectorNode.cxx): invalid tools
(PlusLib vtkPlusOpenIGTLinkServer SendValidTransformsOnly), UTC timestamps, header v3, tips, the
commands of PlusLib src/PlusServer/Commands/ in both forms (RTS_COMMAND and STRING ACK_<uid>), and the
connection limit. The scene: ToolA still in view, ToolB in view for 1 s, out of view for 1 s, in a loop."""
import json
import struct
import time

import numpy as np
import pyigtl
import pytest

from conftest import sanitized
from serve_helpers import (Server, StreamReader, ask, command_message, is_type, next_matching, old_command_message,
                           parse_rts_command, slicer_hello, split_body, transforms)

TOOLB_IN = [60, -150, 1550]
TOOLB_OUT = [4000, -150, 1550]  # far beside both cameras' fields of view


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("plus_scene") / "scene.json"
    path.write_text(json.dumps({
        "rig": "paper", "frames": 300, "frame_rate_hz": 30, "seed": 3,
        "tools": [
            {"definition": "ToolA", "motion": {"type": "static", "position": [215, 20, 1400]}},
            {"definition": "ToolB", "motion": {"type": "keyframes", "loop": True, "keyframes": [
                {"time_s": 0.0, "position": TOOLB_IN}, {"time_s": 1.0, "position": TOOLB_IN},
                {"time_s": 1.01, "position": TOOLB_OUT}, {"time_s": 2.0, "position": TOOLB_OUT},
                {"time_s": 2.01, "position": TOOLB_IN}]}}]}))
    return path


def slicer_client(server, version=2):
    reader = StreamReader(server.port)
    reader.send_raw(slicer_hello(version))
    return reader


def collect(reader, seconds):
    """(receive time, message) for every message within `seconds`."""
    out = []
    deadline = time.time() + seconds
    while time.time() < deadline:
        m = reader.next(max(0.01, deadline - time.time()))
        if m is not None:
            out.append((time.time(), m))
    return out


def longest_gap_with_toola_only(timed):
    """Longest stretch (s) in which ToolAToTracker kept coming and ToolBToTracker never came."""
    best, start = 0.0, None
    for t, m in timed:
        if not isinstance(m, pyigtl.TransformMessage):
            continue
        if m.device_name == "ToolBToTracker":
            start = None
        elif m.device_name == "ToolAToTracker":
            start = t if start is None else start
            best = max(best, t - start)
    return best


def test_hidden_tool_gets_no_transform_by_default_and_times_are_utc(nirtrack, scene):
    with Server(nirtrack, "--scene", scene, "--rate", 30) as server:
        client = slicer_client(server)
        timed = collect(client, 4.5)
        client.close()
        assert server.stop() == 0, server.stderr
    poses = [(t, m) for t, m in timed if isinstance(m, pyigtl.TransformMessage) and "TipTo" not in m.device_name]
    b = [m for _, m in poses if m.device_name == "ToolBToTracker"]
    assert b, "ToolB was never sent while in view"
    # Every ToolB that arrives is valid; none is an identity standing for "not visible".
    for m in b:
        assert m.header_version == 2
        assert m.metadata == {"TransformStatus": "OK", "TransformValid": "1"}
        assert 1300 < m.matrix[2][3] < 1800
    # While ToolB was out of view (about 1 s per 2 s loop) no TRANSFORM for it came, ToolA's did.
    assert longest_gap_with_toola_only(timed) > 0.7
    # Timestamps are UTC seconds of the capture time: within 1 s of this client's clock.
    for t, m in poses:
        assert abs(m.timestamp - t) < 1.0, (m.device_name, m.timestamp, t)


def test_send_invalid_gives_identity_with_transform_valid_zero(nirtrack, scene):
    with Server(nirtrack, "--scene", scene, "--rate", 30, "--send-invalid") as server:
        client = slicer_client(server)
        timed = collect(client, 3.0)
        client.close()
        assert server.stop() == 0, server.stderr
    b = [m for _, m in timed if isinstance(m, pyigtl.TransformMessage) and m.device_name == "ToolBToTracker"]
    hidden = [m for m in b if m.metadata.get("TransformValid") == "0"]
    shown = [m for m in b if m.metadata.get("TransformValid") == "1"]
    assert hidden and shown
    for m in hidden:
        # OUT_OF_VIEW; MISSING if frames stalled for --stale-after (a loaded machine)
        assert m.metadata["TransformStatus"] in ("OUT_OF_VIEW", "MISSING")
        np.testing.assert_allclose(m.matrix, np.eye(4))
    assert any(m.metadata == {"TransformStatus": "OUT_OF_VIEW", "TransformValid": "0"} for m in hidden)
    # A stream of ToolB every frame: no gap with ToolA only.
    assert longest_gap_with_toola_only(timed) < 0.3


def test_v3_greeting_is_served_at_v2_and_tips_come_back_every_second(nirtrack, scene):
    with Server(nirtrack, "--scene", scene, "--rate", 30) as server:
        client = slicer_client(server, version=3)
        timed = collect(client, 3.5)
        assert not client.closed, "a header-v3 client was disconnected"
        client.close()
        assert server.stop() == 0, server.stderr
    assert "disconnected: sent data that is not OpenIGTLink" not in server.stderr
    frames = [m for _, m in timed if isinstance(m, pyigtl.TransformMessage) and m.device_name == "ToolAToTracker"]
    # 30 Hz for 3.5 s, less the rig check's first 20 frames: about 85; an AddressSanitizer build on a
    # loaded machine serves a fraction of that.
    assert len(frames) > (10 if sanitized() else 30)
    assert all(m.header_version == 2 for m in frames)
    tips = [t for t, m in timed if isinstance(m, pyigtl.TransformMessage) and m.device_name == "ToolATipToToolA"]
    assert len(tips) >= 3, "the tip was not re-sent"
    assert max(np.diff(tips)) < 1.2  # a deleted tip node comes back within about a second
    tip = [m for _, m in timed if isinstance(m, pyigtl.TransformMessage) and m.device_name == "ToolATipToToolA"][-1]
    np.testing.assert_allclose(tip.matrix[:3, 3], [0, 214.14, -13.77], atol=1e-3)
    assert tip.metadata == {"TransformStatus": "OK", "TransformValid": "1"}


def ask_old(client, uid, xml):
    client.send_raw(old_command_message(uid, xml))
    reply = next_matching(client, is_type("STRING", f"ACK_{uid}"))
    assert reply is not None, f"no ACK_{uid}"
    return reply.string


def test_commands_get_plusservers_replies_in_both_forms(nirtrack, scene):
    with Server(nirtrack, "--scene", scene, "--rate", 30) as server:
        client = slicer_client(server)
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 30) is not None, server.stderr

        r = ask(client, 1, "RequestChannelIds", '<Command Name="RequestChannelIds" />')
        assert r["device"] == "SlicerClient" and r["name"] == "RequestChannelIds" and r["version"] == 2
        assert r["xml"] == '<CommandReply Name="RequestChannelIds" Status="SUCCESS" Message="TrackerStream"></CommandReply>'
        assert list(r["metadata"].items()) == [("Message", "TrackerStream"), ("Status", "SUCCESS"),
                                               ("TrackerStream", "TrackerStream")]
        assert abs(r["timestamp"] - time.time()) < 1.0

        r = ask(client, 2, "RequestDeviceIds", '<Command Name="RequestDeviceIds" />')
        assert r["xml"] == '<CommandReply Name="RequestDeviceIds" Status="SUCCESS" Message="NIRTracker"></CommandReply>'
        assert r["metadata"] == {"Message": "NIRTracker", "NIRTracker": "NIRTracker", "Status": "SUCCESS"}

        r = ask(client, 3, "RequestDeviceChannelIds", '<Command Name="RequestDeviceChannelIds" DeviceId="NIRTracker" />')
        assert r["xml"] == ('<CommandReply Name="RequestDeviceChannelIds" Status="SUCCESS" '
                            'Message="TrackerStream,"></CommandReply>')
        r = ask(client, 4, "RequestDeviceChannelIds", '<Command Name="RequestDeviceChannelIds" DeviceId="Nope" />')
        assert r["metadata"]["Status"] == "FAIL"
        assert r["metadata"]["Error"] == "Device with id: Nope not found."

        # GetTransform of the still tool: its current pose, row by row in the metadata.
        r = ask(client, 5, "GetTransform", '<Command Name="GetTransform" TransformName="ToolAToTracker" />')
        assert r["metadata"]["Status"] == "SUCCESS", r
        assert r["metadata"]["Message"] == "GetTransform (ToolAToTracker) Command successful."
        values = np.array([float(v) for v in r["metadata"]["ToolAToTracker"].split(" ")]).reshape(4, 4)
        live = next_matching(client, is_type("TRANSFORM", "ToolAToTracker"))
        np.testing.assert_allclose(values[:3, 3], live.matrix[:3, 3], atol=0.05)  # 6 significant digits
        np.testing.assert_allclose(values[3], [0, 0, 0, 1])
        assert (r["metadata"]["persistent"], r["metadata"]["error"]) == ("false", "0")
        r = ask(client, 6, "GetTransform", '<Command Name="GetTransform" TransformName="ToolATipToToolA" />')
        np.testing.assert_allclose([float(v) for v in r["metadata"]["ToolATipToToolA"].split()][3::4][:3],
                                   [0, 214.14, -13.77])
        r = ask(client, 7, "GetTransform", '<Command Name="GetTransform" TransformName="NoSuchToTracker" />')
        assert r["xml"] == ('<CommandReply Name="GetTransform" Status="FAIL" Error="GetTransform (NoSuchToTracker) '
                            'Failed. Transform not found." Message="Command failed. See error message."></CommandReply>')
        # While ToolB is out of view its pose is never given as a value.
        deadline, command_id = time.time() + 6, 100
        while True:
            command_id += 1
            r = ask(client, command_id, "GetTransform", '<Command Name="GetTransform" TransformName="ToolBToTracker" />')
            if r["metadata"]["Status"] == "FAIL" or time.time() > deadline:
                break
            time.sleep(0.1)
        assert r["metadata"]["Error"] == "GetTransform (ToolBToTracker) Failed. Transform is not valid (OUT_OF_VIEW)."

        # Anything else: FAIL with a message.
        r = ask(client, 8, "Teleport", '<Command Name="Teleport" />')
        assert r["xml"] == ('<CommandReply Name="Teleport" Status="FAIL" Error="Unknown command type requested." '
                            'Message="Error attempting to process command."></CommandReply>')
        # Recording is refused clearly when the server has no recordings folder.
        r = ask(client, 9, "StartRecording", '<Command Name="StartRecording" CaptureDeviceId="CaptureDevice" />')
        assert r["metadata"]["Status"] == "FAIL"
        assert r["metadata"]["Error"].startswith("VirtualCapture has not been found (CaptureDevice), StartRecording")

        # The older form: STRING CMD_<uid> answered by STRING ACK_<uid>.
        assert ask_old(client, 21, '<Command Name="RequestChannelIds" />') == \
            '<CommandReply Status="SUCCESS" Message="TrackerStream" />'
        assert ask_old(client, 22, '<Command Name="RequestDeviceIds" />') == \
            '<CommandReply Status="SUCCESS" Message="NIRTracker" />'
        reply = ask_old(client, 23, '<Command Name="GetTransform" TransformName="ToolATipToToolA" />')
        assert reply.startswith('<CommandReply Status="SUCCESS" Message="GetTransform (ToolATipToToolA)'
                                '&lt;name=&quot;ToolATipToToolA&quot; value=&quot;1 0 0 0 0 1 0 214.14 0 0 1 -13.77 0 0 0 1'
                                '&quot; persistent=&quot;true&quot;'), reply
        assert ask_old(client, 24, '<Command Name="Teleport" />') == \
            '<CommandReply Status="FAIL" Message="Error attempting to process command." />'

        # The stream went on throughout.
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker")) is not None
        client.close()
        assert server.stop() == 0, server.stderr


def test_a_client_beyond_max_clients_is_refused_and_the_others_are_served(nirtrack, scene):
    with Server(nirtrack, "--scene", scene, "--rate", 30, "--max-clients", 2, "--json") as server:
        first, second = slicer_client(server), slicer_client(server)
        for c in (first, second):
            assert next_matching(c, is_type("TRANSFORM", "ToolAToTracker"), 30) is not None, server.stderr
        third = StreamReader(server.port)
        refusal = third.next(5)
        assert isinstance(refusal, tuple) and refusal[0] == "STATUS", refusal
        content, _, _ = split_body(refusal[1], refusal[2])
        code, _, error_name = struct.unpack("> H Q 20s", content[:30])
        assert code == 6  # STATUS_BUSY
        assert error_name.rstrip(b"\0") == b"TooManyClients"
        assert b"at most 2 clients" in content[30:]
        assert third.next(3) is None and third.closed
        for c in (first, second):
            assert next_matching(c, is_type("TRANSFORM", "ToolAToTracker")) is not None
            c.close()
        assert server.stop() == 0
    assert json.loads(server.stdout.strip().splitlines()[-1])["server"]["clients_refused"] == 1
    assert "refusing" in server.stderr
