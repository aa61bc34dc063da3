"""5-DOF tools on the wire and `nirtrack tools --learn` from the command line, on rendered scenes: a
needle guide with three collinear markers streamed to a header-v2 client (pyigtl, a real OpenIGTLink
peer), and a tool learned from a rendered sequence, with the refusals a user meets."""
import json

import numpy as np
import pyigtl

from conftest import run
from serve_helpers import Server, StreamReader, slicer_hello

GUIDE = {"name": "Guide", "dof": 5, "markers": [[0, 0, 0], [0, 0, 50], [0, 0, 105]]}
NEW_TOOL = {"name": "Drill", "facing": [0, 0, 1],
            "markers": [[0, 0, 0], [62, 0, 0], [14, 47, 0], [-38, 71, 6]]}
MOVING = {"type": "random_facing", "centre": [215, 0, 1400], "extent": [250, 200, 400], "max_angle_deg": 40}


def test_five_dof_tool_is_streamed_with_its_degrees_of_freedom(nirtrack, scratch):
    scene = scratch / "scene.json"
    scene.write_text(json.dumps({"rig": "paper", "frames": 100, "frame_rate_hz": 30, "seed": 3, "tools": [
        {"definition": GUIDE, "motion": {"type": "static", "position": [150, 0, 1400]}},
        {"definition": "ToolA", "motion": {"type": "static", "position": [320, 40, 1500]}}]}))
    with Server(nirtrack, "--scene", scene, "--rate", 30) as server:
        reader = StreamReader(server.port)
        reader.send_raw(slicer_hello(2))
        guide, tool_a = [], []
        for _ in range(400):
            m = reader.next(0.5)
            if isinstance(m, pyigtl.TransformMessage):
                {"GuideToTracker": guide, "ToolAToTracker": tool_a}.get(m.device_name, []).append(m)
            if len(guide) >= 5 and len(tool_a) >= 5:
                break
        reader.close()
        assert server.stop() == 0, server.stderr
    assert guide, "the 5-DOF guide was never sent"
    for m in guide:
        assert m.metadata == {"DegreesOfFreedom": "5", "TransformStatus": "OK", "TransformValid": "1"}
        matrix = np.array(m.matrix)
        np.testing.assert_allclose(matrix[:3, 3], [150, 0, 1400], atol=1.0)
        # The roll rule: X is the tracker's -Z made perpendicular to the axis (Z).
        z = matrix[:3, 2]
        x = np.array([0, 0, -1.0]) - z * -z[2]
        np.testing.assert_allclose(matrix[:3, 0], x / np.linalg.norm(x), atol=1e-4)
    for m in tool_a:
        assert "DegreesOfFreedom" not in m.metadata


def render(nirtrack, scratch, name, tools, spheres=(), frames=150):
    scene = scratch / f"{name}.json"
    scene.write_text(json.dumps({"rig": "paper", "frames": frames, "frame_rate_hz": 30, "seed": 8,
                                 "tools": [{"definition": t, "motion": MOVING} for t in tools],
                                 "loose_spheres": [{"motion": MOVING} for _ in spheres]}))
    seq = scratch / name
    run(nirtrack, "simulate", "--out", seq, "--scene", scene, check=True, timeout=600)
    return seq


def test_learn_writes_a_tool_that_matches_the_shown_one(nirtrack, scratch):
    seq = render(nirtrack, scratch, "shown", [NEW_TOOL])
    out = scratch / "Drill.json"
    result = run(nirtrack, "tools", "--learn", "--out", out, "--input", seq, "--target-uncertainty", "0.001",
                 timeout=600)
    assert result.returncode == 0, result.stderr
    assert "learn: frame 30," in result.stderr and "uncertainty" in result.stderr
    assert "the learned tool is identifiable" in result.stdout
    learned = json.loads(out.read_text())
    assert learned["name"] == "Drill" and len(learned["markers"]) == 4 and learned["min_visible_markers"] == 4
    # Same rigid body: the sorted inter-marker distances agree with the shown tool's within 0.1 mm.
    def distances(markers):
        p = np.array(markers)
        return np.sort([np.linalg.norm(p[i] - p[j]) for i in range(len(p)) for j in range(i + 1, len(p))])
    np.testing.assert_allclose(distances(learned["markers"]), distances(NEW_TOOL["markers"]), atol=0.1)
    np.testing.assert_allclose(np.mean(learned["markers"], axis=0), [0, 0, 0], atol=1e-6)  # centroid origin
    # Learned again with the shown tool's file among the known tools is not possible (it would be
    # explained); checked against it instead, the learned file is the same rigid body.
    known = scratch / "known.json"
    known.write_text(json.dumps(dict(NEW_TOOL, name="Known")))
    check = run(nirtrack, "tools", "--check", out, known)
    assert check.returncode == 3 and "same rigid body: Drill and Known" in check.stdout


def test_learn_refuses_fewer_than_three_markers_and_loose_spheres(nirtrack, scratch):
    two = render(nirtrack, scratch, "two", [], spheres=(1, 2), frames=60)
    result = run(nirtrack, "tools", "--learn", "--out", scratch / "Two.json", "--input", two, timeout=600)
    assert result.returncode == 1 and "fewer than 3 unexplained markers" in result.stderr
    assert not (scratch / "Two.json").exists()
    loose = render(nirtrack, scratch, "loose", [], spheres=(1, 2, 3, 4), frames=60)
    result = run(nirtrack, "tools", "--learn", "--out", scratch / "Loose.json", "--input", loose, timeout=600)
    assert result.returncode == 1 and "do not move rigidly together" in result.stderr, result.stderr
    assert not (scratch / "Loose.json").exists()


GUIDE_TIP = dict(GUIDE, tip=[0, 0, -120])


def render_pivot(nirtrack, scratch, name, tool, frames=90):
    scene = scratch / f"{name}.json"
    scene.write_text(json.dumps({"rig": "paper", "frames": frames, "frame_rate_hz": 30, "seed": 4, "tools": [
        {"definition": tool, "motion": {"type": "pivot", "tip": [215, 0, 1350], "max_angle_deg": 30,
                                        "period_s": 1.5}}]}))
    seq = scratch / name
    run(nirtrack, "simulate", "--out", seq, "--scene", scene, check=True, timeout=600)
    return seq


def test_learn_a_line_as_five_dof_then_its_tip_by_pivoting(nirtrack, scratch):
    shown = render(nirtrack, scratch, "line", [GUIDE_TIP], frames=120)
    pivoted = render_pivot(nirtrack, scratch, "line-pivot", GUIDE_TIP)
    out = scratch / "Needle.json"
    result = run(nirtrack, "tools", "--learn", "--out", out, "--input", shown, "--pivot-input", pivoted, "--json",
                 "--target-uncertainty", "0.001", timeout=600)
    assert result.returncode == 0, result.stderr
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    progress = [line["progress"] for line in lines if "progress" in line]
    assert progress and progress[-1]["dof"] == 5 and progress[-1]["marker_count"] == 3
    assert {"markers_seen", "views", "rotation_spread_deg", "uncertainty_mm"} <= progress[-1].keys()
    outcome = lines[-1]["learned"]
    assert outcome["dof"] == 5 and outcome["identifiable"] and outcome["pivot"]["poses_used"] >= 30
    assert "the target uncertainty 0.0010 mm was reached" in outcome["stopped"]
    learned = json.loads(out.read_text())
    assert learned["dof"] == 5 and "facing" not in learned
    z = sorted(m[2] for m in learned["markers"])
    assert all(m[0] == 0 and m[1] == 0 for m in learned["markers"])
    np.testing.assert_allclose(np.diff(z), [50, 55], atol=0.05)
    # The tip: on the axis, 120 mm beyond the marker of the 50 mm gap's end (the truth's).
    tip = learned["tip"]
    assert tip[0] == 0 and tip[1] == 0
    ends = (z[0], z[2]) if z[1] - z[0] < z[2] - z[1] else (z[2], z[0])  # (end of the 50 mm gap, other end)
    assert abs(abs(tip[2] - ends[0]) - 120) < 0.5 and abs(tip[2] - ends[1]) > 200, (tip, z)


def test_learn_writes_no_tip_when_the_tool_did_not_pivot(nirtrack, scratch):
    shown = render(nirtrack, scratch, "waved", [dict(NEW_TOOL, tip=[0, -150, -10])], frames=120)
    out = scratch / "Drill.json"
    result = run(nirtrack, "tools", "--learn", "--out", out, "--input", shown, "--pivot-input", shown, timeout=600)
    assert result.returncode == 4, result.stderr
    assert "written without a tip, the pivot was refused" in result.stderr
    assert "tip" not in json.loads(out.read_text())
    # Stopping at the time limit (of the frames' timestamps, 30 Hz): after 31 frames.
    result = run(nirtrack, "tools", "--learn", "--out", out, "--input", shown, "--time-limit", 1,
                 "--target-uncertainty", "1e-9", timeout=600)
    assert result.returncode == 0, result.stderr
    assert "refused" not in result.stderr and "from 31 views, the time limit 1 s was reached" in result.stderr
    # A tip needs a name of at most 7 characters.
    result = run(nirtrack, "tools", "--learn", "--out", scratch / "LongName.json", "--input", shown, "--pivot")
    assert result.returncode != 0 and "at most 11 characters (7 with a tip" in result.stderr


def concatenate(first, second, out):
    """One sequence folder: the frames of `first`, then those of `second` (renumbered, later times)."""
    import shutil
    (out / "left").mkdir(parents=True)
    (out / "right").mkdir()
    shutil.copy(first / "rig.yml", out / "rig.yml")
    rows, end = [], 0.0
    for seq in (first, second):
        lines = (seq / "timestamps.csv").read_text().splitlines()[1:]
        offset = end
        for line in lines:
            name, left_t, right_t = line.split(",")
            index = f"{len(rows):06d}"
            for side in ("left", "right"):
                shutil.copy(seq / side / f"{name}.png", out / side / f"{index}.png")
            rows.append(f"{index},{float(left_t) + offset:.9f},{float(right_t) + offset:.9f}")
            end = float(left_t) + offset + 1.0 / 30
    (out / "timestamps.csv").write_text("name,left_timestamp_s,right_timestamp_s\n" + "\n".join(rows) + "\n")
    return out


def test_learn_then_pivot_in_the_same_source(nirtrack, scratch):
    # Shown for 90 frames, then pivoted for 90: learning stops at the frame limit, the rest is the pivot.
    shown = render(nirtrack, scratch, "shown4", [dict(NEW_TOOL, tip=[0, -150, -10])], frames=90)
    pivoted = render_pivot(nirtrack, scratch, "pivot4", dict(NEW_TOOL, tip=[0, -150, -10]))
    both = concatenate(shown, pivoted, scratch / "both")
    out = scratch / "Drill.json"
    result = run(nirtrack, "tools", "--learn", "--out", out, "--input", both, "--pivot", "--max-frames", 90,
                 "--target-uncertainty", "1e-9", "--pivot-time", 0, timeout=600)
    assert result.returncode == 0, result.stderr
    assert "pivot the tool about its tip now" in result.stderr and "pivot from 90 poses of 90 frames" in result.stderr
    learned = json.loads(out.read_text())
    # The tip's distance to each marker is the shown tool's (a rigid-motion invariant of the truth).
    truth = np.array(NEW_TOOL["markers"], float)
    true_tip = np.array([0, -150, -10.0])
    markers = np.array(learned["markers"])
    tip = np.array(learned["tip"])
    np.testing.assert_allclose(np.sort(np.linalg.norm(markers - tip, axis=1)),
                               np.sort(np.linalg.norm(truth - true_tip, axis=1)), atol=0.3)
