"""nirtrack track end to end: a sequence rendered by `nirtrack simulate` is tracked and compared with the
renderer's truth.jsonl (independent of detection, recognition and pose)."""
import json

import numpy as np
import pytest

from conftest import run

FRAMES = 12


@pytest.fixture(scope="module")
def sequence(nirtrack, tmp_path_factory):
    seq = tmp_path_factory.mktemp("track") / "seq"
    run(nirtrack, "simulate", "--out", seq, "--frames", FRAMES, check=True, timeout=600)
    truth = [json.loads(line) for line in (seq / "truth.jsonl").read_text().splitlines() if line.strip()]
    return seq, truth


def lines(path):
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def seen(tool):
    return sum(m is not None for m in tool["markers"])


def test_tracks_every_frame_against_the_truth(nirtrack, sequence, scratch):
    seq, truth = sequence
    out = scratch / "track.jsonl"
    result = run(nirtrack, "track", "--input", seq, "--rig", seq / "rig.yml", "--tools", seq / "tools",
                 "--out", out, "--json", check=True, timeout=600)
    summary = json.loads(result.stdout)
    assert summary["frames"] == FRAMES
    frames = lines(out)
    assert [f["frame"] for f in frames] == [t["frame"] for t in truth]
    found = expected = 0
    for got, want in zip(frames, truth):
        assert abs(got["timestamp"] - want["timestamp"]) < 1e-9
        assert [t["name"] for t in got["tools"]] == [t["name"] for t in want["tools"]]
        for g, w in zip(got["tools"], want["tools"]):
            if w["visible"] and seen(w) >= 5:
                expected += 1
                found += g["visible"]
            if not g["visible"]:
                assert "matrix" not in g
                continue
            # Never a wrong pose: tip and matrix close to the truth's.
            assert w["visible"], f"{g['name']} reported in frame {got['frame']} but not visible in the truth"
            assert np.linalg.norm(np.subtract(g["tip"], w["tip"])) < 1.0
            assert np.allclose(np.array(g["matrix"])[:3, :3], np.array(w["matrix"])[:3, :3], atol=0.01)
            assert len(g["markers"]) == len(w["markers"])
            assert 0 <= g["fre"] < 1.0
    assert expected > 0 and found == expected


def test_reference_tool_and_stdout(nirtrack, sequence, scratch):
    seq, truth = sequence
    result = run(nirtrack, "track", "--input", seq, "--reference", "ToolB", check=True, timeout=600)
    frames = [json.loads(line) for line in result.stdout.splitlines() if line.strip()]
    assert len(frames) == FRAMES
    for got, want in zip(frames, truth):
        b = next(t for t in got["tools"] if t["name"] == "ToolB")
        a = next(t for t in got["tools"] if t["name"] == "ToolA")
        if not b["visible"]:
            assert not a["visible"]
            continue
        assert np.allclose(b["matrix"], np.eye(4), atol=1e-9)
        wa = next(t for t in want["tools"] if t["name"] == "ToolA")
        wb = next(t for t in want["tools"] if t["name"] == "ToolB")
        if a["visible"] and wa["visible"] and wb["visible"]:
            expected = np.linalg.inv(np.array(wb["matrix"])) @ np.array(wa["matrix"])
            assert np.linalg.norm(np.array(a["matrix"])[:3, 3] - expected[:3, 3]) < 1.5


def test_paper_pipeline_runs(nirtrack, sequence, scratch):
    seq, _ = sequence
    out = scratch / "paper.jsonl"
    run(nirtrack, "track", "--input", seq, "--recognizer", "paper", "--detector", "paper",
        "--pose-method", "paper", "--out", out, check=True, timeout=600)
    assert len(lines(out)) == FRAMES


def test_errors_name_the_problem(nirtrack, sequence, scratch):
    seq, _ = sequence
    result = run(nirtrack, "track", "--input", scratch / "missing")
    assert result.returncode != 0 and "missing" in result.stderr
    result = run(nirtrack, "track", "--input", seq, "--reference", "NoSuchTool")
    assert result.returncode != 0 and "NoSuchTool" in result.stderr
    bad = scratch / "bad.json"
    bad.write_text('{"name": "Bad", "markers": [[0, 0, 0]]}')
    result = run(nirtrack, "track", "--input", seq, "--tools", bad)
    assert result.returncode != 0 and "bad.json" in result.stderr
    assert run(nirtrack, "track", "--help").returncode == 0


def test_marker_allowance(nirtrack, sequence, scratch):
    """The outlier test against the measured covariances alone (allowance 0) still keeps the tools
    (the covariances are honest on rendered frames) and keeps no more markers than the default;
    a negative allowance is refused by name."""
    seq, truth = sequence
    counts = {}
    for allowance in ("0", "0.05"):
        out = scratch / f"allowance_{allowance}.jsonl"
        run(nirtrack, "track", "--input", seq, "--marker-allowance", allowance, "--out", out, check=True, timeout=600)
        found = expected = markers = 0
        for got, want in zip(lines(out), truth):
            for g, w in zip(got["tools"], want["tools"]):
                expected += w["visible"] and seen(w) >= 5
                if g["visible"]:
                    found += 1
                    markers += seen(g)
                    assert np.linalg.norm(np.subtract(g["tip"], w["tip"])) < 1.0
        counts[allowance] = (found, markers)
        assert found >= 0.9 * expected
    assert counts["0"][1] <= counts["0.05"][1]
    result = run(nirtrack, "track", "--input", seq, "--marker-allowance", "-1")
    assert result.returncode != 0 and "marker-allowance" in result.stderr
