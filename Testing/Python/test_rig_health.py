"""The rig's calibration health as `nirtrack serve` tells it to OpenIGTLink clients: a STATUS message on
every change of state (PlusServer-style: a STATUS to each client, vtkPlusOpenIGTLinkServer.cxx), read here
by a header-v2 client on pyigtl's parser. The simulated right camera is turned 0.2 deg about its vertical
axis at 2 s of scene time (the rig file is the one before): the client is told UNCHECKED, then OK, then
BUMPED, and no pose reaches it after BUMPED. The AcceptRig command (a PLUS-form COMMAND) is the user's word
that the bumped rig may be used as it is; `--refine auto|ask` refines the bumped rig from the tracked tool
while serving (applied at once, or on the ApplyRigRefinement command)."""
import json
import time

import pyigtl

from serve_helpers import Server, StreamReader, ask, is_type, next_matching, slicer_hello, v2_hello


def status_parts(message):
    """(error name, text) of a STATUS message (serve_helpers gives unknown types as (type, header, body))."""
    if not (isinstance(message, tuple) and message[0] == "STATUS"):
        return None
    body = message[2]
    offset = 12 if message[1].get("header_version", 1) >= 2 else 0  # the v2 extended header
    name = body[offset + 10:offset + 30].split(b"\0", 1)[0].decode(errors="replace")
    text = body[offset + 30:].split(b"\0", 1)[0].decode(errors="replace")
    return name, text


def bumped_scene(scratch, seed, turn_deg, period_s=8):
    """The scene file: ToolA moving, the right camera turned turn_deg about its vertical axis at 2 s."""
    scene = {"frames": 0, "frame_rate_hz": 30, "seed": seed,
             "tools": [{"definition": "ToolA",
                        "motion": {"type": "smooth_random", "centre": [215, 20, 1400], "extent": [200, 120, 200],
                                   "max_angle_deg": 20, "roll_deg": 20, "period_s": period_s}}],
             "rig_bumps": [{"time_s": 2.0, "rotation_deg": [0, turn_deg, 0]}]}
    path = scratch / "bumped_scene.json"
    path.write_text(json.dumps(scene))
    return path


def test_a_bump_reaches_the_client_as_status_and_stops_the_poses(nirtrack, scratch):
    path = bumped_scene(scratch, 3, 0.2)
    with Server(nirtrack, "--scene", path, "--rate", 30, "--wait-clients", 1, "--metrics-interval", 0,
                "--json") as server:
        client = StreamReader(server.port)
        client.send(v2_hello())
        log = []
        deadline = time.time() + 40
        while time.time() < deadline:
            m = client.next(0.5)
            if m is None:
                continue
            log.append(m)
            parts = status_parts(m)
            if parts and parts[0] == "RigBUMPED":
                break
        # A little more of the stream after BUMPED.
        end = time.time() + 1.5
        while time.time() < end:
            m = client.next(0.3)
            if m is not None:
                log.append(m)
        client.close()
        assert server.stop() == 0, server.stderr
    states = [status_parts(m)[0] for m in log if status_parts(m) and status_parts(m)[0].startswith("Rig")]
    assert states[:3] == ["RigUNCHECKED", "RigOK", "RigBUMPED"], (states, server.stderr)
    texts = [status_parts(m)[1] for m in log if status_parts(m) and status_parts(m)[0] == "RigBUMPED"]
    assert texts[0].startswith("rig BUMPED"), texts
    bumped_at = next(i for i, m in enumerate(log) if status_parts(m) and status_parts(m)[0] == "RigBUMPED")
    poses_before = [m for m in log[:bumped_at] if isinstance(m, pyigtl.TransformMessage) and "TipTo" not in m.device_name]
    poses_after = [m for m in log[bumped_at:] if isinstance(m, pyigtl.TransformMessage) and "TipTo" not in m.device_name]
    assert poses_before, "no pose while the rig was OK"
    assert not poses_after, "a pose was sent after the rig was found BUMPED"
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["rig_health"]["state"] == "BUMPED"


def test_accept_rig_is_refused_until_bumped_then_the_poses_come_back(nirtrack, scratch):
    path = bumped_scene(scratch, 4, 0.05)
    with Server(nirtrack, "--scene", path, "--rate", 30, "--metrics-interval", 0, "--json") as server:
        client = StreamReader(server.port)
        client.send_raw(slicer_hello())
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 40) is not None, server.stderr
        r = ask(client, 1, "AcceptRig", '<Command Name="AcceptRig" />')
        assert r["metadata"]["Status"] == "FAIL", r
        assert r["metadata"]["Error"] == "AcceptRig: the rig is OK: its tools are valid, nothing to accept", r
        bumped = next_matching(client, lambda m: (status_parts(m) or ("",))[0] == "RigBUMPED", 40)
        assert bumped is not None, server.stderr
        r = ask(client, 2, "AcceptRig", '<Command Name="AcceptRig" />')
        assert r["metadata"]["Status"] == "SUCCESS", r
        assert r["metadata"]["Message"].startswith("AcceptRig: the rig is accepted as it is"), r
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 10) is not None, server.stderr
        r = ask(client, 3, "AcceptRig", '<Command Name="AcceptRig" />')
        assert r["metadata"]["Error"] == "AcceptRig: the rig was already accepted", r
        client.close()
        assert server.stop() == 0, server.stderr
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["rig_health"]["accepted"] is True


def rig_states_until(client, last, timeout):
    """The Rig* STATUS error names (and texts) received until `last` arrives, and whether a ToolA pose came after it."""
    states, deadline = [], time.time() + timeout
    while time.time() < deadline:
        m = client.next(0.5)
        parts = status_parts(m) if m is not None else None
        if parts and parts[0].startswith("Rig"):
            states.append(parts)
            if parts[0] == last:
                break
    return states


def test_refine_auto_refines_a_bumped_rig_while_serving_and_keeps_the_old_file(nirtrack, scratch):
    # The tool waved briskly (a 1.5 s period): a window of 3 s must spread its positions over 30 mm.
    scene = bumped_scene(scratch, 5, 0.05, period_s=1.5)
    # The scene's own rig: the refined file goes to serve's current folder.
    with Server(nirtrack, "--scene", scene, "--rate", 30, "--refine", "auto", "--metrics-interval", 0, "--json",
                cwd=scratch) as server:
        client = StreamReader(server.port)
        client.send_raw(slicer_hello())
        states = rig_states_until(client, "RigBUMPED", 40)
        assert [s[0] for s in states][-1:] == ["RigBUMPED"], (states, server.stderr)
        states = rig_states_until(client, "RigOK", 60)
        names = [s[0] for s in states]
        assert "RigRefinement" in names and names[-1] == "RigOK", (states, server.stderr)
        assert names.index("RigRefinement") < names.index("RigUNCHECKED"), states  # checked again once applied
        refined = [s[1] for s in states if s[0] == "RigRefinement"][0]
        assert refined.startswith("rig refined and applied"), refined
        assert next_matching(client, is_type("TRANSFORM", "ToolAToTracker"), 10) is not None, server.stderr
        client.close()
        assert server.stop() == 0, server.stderr
    written = sorted(scratch.glob("rig-refined-*.yml"))
    assert len(written) == 1, list(scratch.iterdir())
    assert "right_from_left" in written[0].read_text() or "R" in written[0].read_text()


def test_refine_ask_proposes_and_applies_on_the_command(nirtrack, scratch):
    scene = bumped_scene(scratch, 5, 0.05, period_s=1.5)
    with Server(nirtrack, "--scene", scene, "--rate", 30, "--metrics-interval", 0, cwd=scratch) as server:
        client = StreamReader(server.port)
        client.send_raw(slicer_hello())
        r = ask(client, 1, "ApplyRigRefinement", '<Command Name="ApplyRigRefinement" />')
        assert r["metadata"]["Error"] == "ApplyRigRefinement: no refinement is proposed", r
        states = rig_states_until(client, "RigRefinement", 60)
        assert states and states[-1][0] == "RigRefinement", (states, server.stderr)
        assert states[-1][1].startswith("rig refinement proposed: refined: the right camera turned"), states[-1]
        assert "RigBUMPED" in [s[0] for s in states]
        assert not list(scratch.glob("rig-refined-*.yml"))  # nothing written before the user's word
        r = ask(client, 2, "ApplyRigRefinement", '<Command Name="ApplyRigRefinement" />')
        assert r["metadata"]["Status"] == "SUCCESS", r
        assert "written to" in r["metadata"]["Message"], r
        states = rig_states_until(client, "RigOK", 30)
        assert states and states[-1][0] == "RigOK", (states, server.stderr)
        client.close()
        assert server.stop() == 0, server.stderr
    assert len(list(scratch.glob("rig-refined-*.yml"))) == 1
