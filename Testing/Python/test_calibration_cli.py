"""nirtrack pivot, simulate-board and calibrate end to end: poses generated here (numpy) about a known
tip; a rendered board sequence calibrated and compared with its true rig; bad input refused."""
import json
import re

import numpy as np
import pytest

from conftest import run

TIP = np.array([0.0, 214.14, -13.77])
PIVOT = np.array([30.0, -20.0, 1400.0])


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def pivoting_poses(count, sigma_mm, seed, max_angle=0.5):
    """tracker_from_tool poses tilted about random axes through the tip, origin noise sigma_mm."""
    rng = np.random.default_rng(seed)
    poses = []
    for _ in range(count):
        r = rotation(rng.normal(size=3), rng.uniform(0.1, max_angle)) @ rotation([1, 0, 0], np.pi)
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = PIVOT - r @ TIP + rng.normal(scale=sigma_mm, size=3)
        poses.append(m)
    return poses


def write_csv(path, poses):
    path.write_text("\n".join(",".join(f"{v:.9f}" for v in m.ravel()) for m in poses) + "\n")


@pytest.mark.parametrize("method", ["aos", "two-step", "sphere", "ransac"])
def test_pivot_recovers_tip(nirtrack, scratch, method):
    # 0.1 mm origin noise, 100 poses, tilts to ~29 deg: the tip is determined to a few hundredths of a
    # mm by aos; the sphere-based methods use the origins only and scatter more. 0.5 mm catches any
    # systematic error (a transposed rotation moves the tip by hundreds of mm).
    csv = scratch / "poses.csv"
    write_csv(csv, pivoting_poses(100, 0.1, seed=1))
    out = json.loads(run(nirtrack, "pivot", "--input", csv, "--method", method, "--json", check=True).stdout)
    assert np.linalg.norm(np.array(out["tip"]) - TIP) < 0.5
    assert np.linalg.norm(np.array(out["pivot"]) - PIVOT) < 0.5
    assert out["poses_used"] == 100 and out["method"] == method
    assert 0.1 < out["rms_mm"] < 0.3  # sqrt(3) * 0.1 mm


def test_pivot_folder_and_jsonl(nirtrack, scratch):
    poses = pivoting_poses(30, 0.05, seed=2)
    folder = scratch / "matrices"
    folder.mkdir(exist_ok=True)
    frames = []
    for i, m in enumerate(poses):
        (folder / f"{i:03d}.txt").write_text("\n".join(" ".join(f"{v:.9f}" for v in row) for row in m) + "\n")
        frames.append({"frame": f"{i:04d}", "timestamp": i * 0.1, "stray_markers": [],
                       "tools": [{"name": "Stylus", "visible": True, "matrix": m.tolist()}]})
    frames.append({"frame": "9999", "timestamp": 9.9, "stray_markers": [],
                   "tools": [{"name": "Stylus", "visible": False}]})
    jsonl = scratch / "track.jsonl"
    jsonl.write_text("\n".join(json.dumps(f) for f in frames) + "\n")
    from_folder = json.loads(run(nirtrack, "pivot", "--input", folder, "--json", check=True).stdout)
    from_jsonl = json.loads(run(nirtrack, "pivot", "--input", jsonl, "--tool", "Stylus", "--json",
                                check=True).stdout)
    assert from_jsonl["skipped_not_visible"] == 1
    assert np.allclose(from_folder["tip"], from_jsonl["tip"], atol=1e-6)
    assert np.linalg.norm(np.array(from_folder["tip"]) - TIP) < 0.5
    missing_tool = run(nirtrack, "pivot", "--input", jsonl)
    assert missing_tool.returncode != 0 and "--tool" in missing_tool.stderr


def test_pivot_outliers_and_refusals(nirtrack, scratch):
    poses = pivoting_poses(100, 0.1, seed=3)
    for m in poses[::5]:  # 20 % slipped out of the divot by 15 mm
        m[:3, 3] += np.array([15.0, 0, 0])
    csv = scratch / "outliers.csv"
    write_csv(csv, poses)
    aos = json.loads(run(nirtrack, "pivot", "--input", csv, "--json", check=True).stdout)
    ransac = json.loads(run(nirtrack, "pivot", "--input", csv, "--method", "ransac",
                            "--ransac-threshold", "0.6", "--json", check=True).stdout)
    assert np.linalg.norm(np.array(aos["pivot"]) - PIVOT) > 1.0
    assert np.linalg.norm(np.array(ransac["tip"]) - TIP) < 0.5
    assert ransac["poses_used"] == 80 and len(ransac["outliers"]) == 20

    small = scratch / "small.csv"
    write_csv(small, pivoting_poses(50, 0.05, seed=4, max_angle=0.1))
    refused = run(nirtrack, "pivot", "--input", small)
    assert refused.returncode != 0 and "not enough variation" in refused.stderr
    few = scratch / "few.csv"
    write_csv(few, pivoting_poses(4, 0.05, seed=5))
    refused = run(nirtrack, "pivot", "--input", few)
    assert refused.returncode != 0 and "at least 10" in refused.stderr
    bad = scratch / "bad.csv"
    bad.write_text("1,0,0\n")
    refused = run(nirtrack, "pivot", "--input", bad)
    assert refused.returncode != 0 and "bad.csv:1" in refused.stderr


def test_calibrate_rendered_boards(nirtrack, scratch):
    seq = scratch / "boards"
    run(nirtrack, "simulate-board", "--out", seq, "--views", "10", "--seed", "3", "--overwrite",
        check=True, timeout=300)
    assert (seq / "board.json").exists() and len(list((seq / "left").glob("*.png"))) == 10
    rig = scratch / "rig.yml"
    out = json.loads(run(nirtrack, "calibrate", "--input", seq, "--board", "checkerboard:9x6:50",
                         "--out", rig, "--truth", seq / "rig.yml", "--json", check=True, timeout=300).stdout)
    assert rig.exists()
    assert out["views_used"] == 10
    assert out["rms_stereo_px"] < 0.1 and out["epipolar_rms_px"] < 0.1
    truth = out["versus_truth"]
    # 10 views only: looser than the unit test's bounds, still far below a wrong calibration's errors.
    assert truth["translation_mm"] < 1.0 and truth["rotation_deg"] < 0.1
    assert truth["triangulation"]["distance_100mm_rms_mm"] < 0.05
    # The written rig file holds what was reported.
    text = rig.read_text()
    assert "K1:" in text and "D2:" in text and "rms_reprojection:" in text
    data = re.search(r"\nT: !!opencv-matrix.*?data: \[([^\]]*)\]", text, re.S).group(1)
    assert np.allclose([float(v) for v in data.split(",")], out["T"], atol=1e-9)

    few = run(nirtrack, "calibrate", "--input", seq, "--board", "checkerboard:9x6:50", "--out",
              scratch / "x.yml", "--min-views", "11")
    assert few.returncode != 0 and "at least 11" in few.stderr


@pytest.mark.parametrize("spec", ["checkerboard:9x6", "checkerboard:9x6:-1", "charuco:5x7:30", "9x6:40"])
def test_calibrate_refuses_malformed_board(nirtrack, scratch, spec):
    result = run(nirtrack, "calibrate", "--input", scratch, "--board", spec, "--out", scratch / "x.yml")
    assert result.returncode != 0
    assert "--board" in result.stderr and result.stderr.count("\n") == 1
