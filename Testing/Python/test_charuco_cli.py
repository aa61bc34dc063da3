"""nirtrack simulate-board and calibrate with a ChArUco board end to end: a rendered sequence (views
with the whole board, and views with part of it outside the images) written, read back, calibrated
and compared with its true rig; views with too few corners skipped with the reason; malformed specs
refused."""
import json

import pytest

from conftest import run

SPEC = "charuco:10x7:50:30"  # 10 x 7 squares of 50 mm, 30 mm markers: 54 corners, as checkerboard:9x6:50


def test_calibrate_rendered_charuco_boards(nirtrack, scratch):
    seq = scratch / "charuco"
    summary = json.loads(run(nirtrack, "simulate-board", "--out", seq, "--board", SPEC, "--views", "8",
                             "--partial-views", "2", "--seed", "3", "--overwrite", "--json",
                             check=True, timeout=300).stdout)
    assert summary["views"] == 10 and summary["board"] == SPEC + ":DICT_4X4_50"
    board = json.loads((seq / "board.json").read_text())
    assert board["type"] == "charuco" and board["spec"] == SPEC + ":DICT_4X4_50" and board["corners"] == 54

    rig = scratch / "rig.yml"
    out = json.loads(run(nirtrack, "calibrate", "--input", seq, "--board", SPEC, "--out", rig, "--truth",
                         seq / "rig.yml", "--json", check=True, timeout=300).stdout)
    assert rig.exists() and "K1:" in rig.read_text()
    assert out["board"] == SPEC + ":DICT_4X4_50"
    assert out["views_used"] == 10
    views = out["views"]
    for view in views[:8]:  # the whole board in both images
        assert view["corners_left"] == view["corners_right"] == view["corners_stereo"] == 54, view
    for view in views[8:]:  # part of the board outside the images: still used, with what is seen
        assert view["used"], view
        assert 12 <= view["corners_stereo"] < 54, view
    assert out["rms_stereo_px"] < 0.1 and out["epipolar_rms_px"] < 0.1
    truth = out["versus_truth"]
    # 10 views only: the bounds of the checkerboard end-to-end test (measured here 0.35 mm, 0.062 deg).
    assert truth["translation_mm"] < 1.0 and truth["rotation_deg"] < 0.1
    assert truth["triangulation"]["distance_100mm_rms_mm"] < 0.05

    # A higher corner minimum skips the partly visible views for the pair, saying why.
    strict = json.loads(run(nirtrack, "calibrate", "--input", seq, "--board", SPEC, "--out",
                            scratch / "strict.yml", "--min-corners", "40", "--json", check=True,
                            timeout=300).stdout)
    assert strict["views_used"] == 8
    for view in strict["views"][8:]:
        assert not view["used"]
        assert "ChArUco corners, at least 40 needed" in view["dropped_reason"], view


@pytest.mark.parametrize("spec,problem", [
    ("charuco:10x7:50", "MARKER_MM"),
    ("charuco:10x7:50:50", "marker size"),
    ("charuco:10x7:50:30:DICT_4X4_51", "unknown dictionary"),
    ("charuco:12x9:50:30", "needs 54 markers"),
    ("charuco:2x7:50:30", "squares per side"),
])
@pytest.mark.parametrize("command", ["calibrate", "simulate-board"])
def test_refuses_malformed_charuco_board(nirtrack, scratch, spec, problem, command):
    result = run(nirtrack, command, "--input" if command == "calibrate" else "--out", scratch / "none",
                 "--board", spec, *(["--out", scratch / "x.yml"] if command == "calibrate" else []))
    assert result.returncode != 0
    assert "--board" in result.stderr and problem in result.stderr and result.stderr.count("\n") == 1
