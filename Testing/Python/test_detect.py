"""nirtrack detect end to end: a sequence rendered by `nirtrack simulate` is detected, and the left
view's centres are compared with the renderer's truth projected here, independently, with the rig's
K1/D1 (OpenCV's distortion model written out in numpy)."""
import json
import re

import numpy as np
import pytest

from conftest import run

FRAMES = 3


@pytest.fixture(scope="module")
def sequence(nirtrack, tmp_path_factory):
    seq = tmp_path_factory.mktemp("detect") / "seq"
    run(nirtrack, "simulate", "--out", seq, "--frames", FRAMES, check=True, timeout=600)
    truth = [json.loads(line) for line in (seq / "truth.jsonl").read_text().splitlines() if line.strip()]
    return seq, truth


def matrix(yaml_text, key):
    block = re.search(key + r":\s*!!opencv-matrix.*?data:\s*\[([^\]]*)\]", yaml_text, re.S)
    return np.array([float(v) for v in block.group(1).replace("\n", " ").split(",")])


def project(point, k, d):
    x, y = point[0] / point[2], point[1] / point[2]
    k1, k2, p1, p2, k3 = d[:5]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.array([k[0] * xd + k[1] * yd + k[2], k[4] * yd + k[5]])


def test_left_centres_match_the_rendered_truth(nirtrack, sequence, scratch):
    seq, truth = sequence
    out, overlay = scratch / "detections.jsonl", scratch / "overlay"
    result = run(nirtrack, "detect", "--input", seq, "--out", out, "--overlay", overlay, "--json",
                 check=True, timeout=300)
    summary = json.loads(result.stdout)
    assert summary["frames"] == FRAMES
    lines = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    assert [line["frame"] for line in lines] == [t["frame"] for t in truth]
    rig = (seq / "rig.yml").read_text()
    k1, d1 = matrix(rig, "K1"), matrix(rig, "D1")
    checked = 0
    for line, want in zip(lines, truth):
        left = np.array(line["left"]).reshape(-1, 2)
        assert len(line["markers"]["left"]) == len(left)
        for tool in want["tools"]:
            for marker in tool["markers"]:
                if marker is None:
                    continue
                expected = project(np.array(marker), k1, d1)
                if not (20 < expected[0] < 1260 and 20 < expected[1] < 1004):
                    continue
                errors = np.linalg.norm(left - expected, axis=1)
                # A marker seen in the left view may be hidden in the right one (truth is per tool):
                # when detected, it is accurate; most are detected.
                if errors.min() < 1.0:
                    assert errors.min() < 0.1, (line["frame"], expected, errors.min())
                    checked += 1
        for side in ("left", "right"):
            for rejected in line["rejected"][side]:
                assert rejected["reason"] in {"too_small", "too_large", "not_round", "touches_border", "merged",
                                              "not_in_lens_domain", "other"}
            assert (overlay / f"{line['frame']}_{side}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert checked >= 6 * FRAMES


def test_stdout_and_the_paper_detector(nirtrack, sequence):
    seq, _ = sequence
    result = run(nirtrack, "detect", "--input", seq, "--detector", "paper", check=True, timeout=300)
    lines = [json.loads(line) for line in result.stdout.splitlines() if line.strip()]
    assert len(lines) == FRAMES and all("left" in line and "right" in line for line in lines)


def test_bad_input_is_a_one_line_error(nirtrack, sequence, scratch):
    seq, _ = sequence
    missing = run(nirtrack, "detect", "--input", scratch / "no-such-sequence")
    assert missing.returncode != 0 and len(missing.stderr.strip().splitlines()) == 1
    small_rig = scratch / "small_rig.yml"
    small_rig.write_text(re.sub(r"image_width:\s*\d+", "image_width: 640", (seq / "rig.yml").read_text()))
    wrong = run(nirtrack, "detect", "--input", seq, "--rig", small_rig)
    assert wrong.returncode != 0
    assert "1280x1024" in wrong.stderr and "640x1024" in wrong.stderr, wrong.stderr
    assert len(wrong.stderr.strip().splitlines()) == 1
    unknown = run(nirtrack, "detect", "--input", seq, "--detector", "canny")
    assert unknown.returncode != 0
