"""nirtrack calibrate --refine end to end: a tool waved in front of a rig whose right camera was turned
before the recording (`rig_bumps` from time 0; the sequence's rig.yml is the rig as it was, rig_moved.yml
the truth), refined from that sequence, then a second recording of the same moved rig tracked with the
refined rig file: the rig check is OK again and the tips against truth.jsonl are back near the level of
the true rig. The renderer's truth is independent of detection, recognition, pose and refinement."""
import json

import numpy as np

from conftest import run

BUMP = {"time_s": 0.0, "rotation_deg": [0, 0.05, 0], "translation_mm": [0.2, 0, 0]}


def scene(seed, bumped):
    s = {"frames": 72, "frame_rate_hz": 30, "seed": seed,
         "tools": [{"definition": "ToolA",
                    "motion": {"type": "smooth_random", "centre": [215, 20, 1450], "extent": [260, 160, 300],
                               "max_angle_deg": 25, "roll_deg": 30, "period_s": 2}},
                   {"definition": "ToolB",
                    "motion": {"type": "smooth_random", "centre": [100, -60, 1350], "extent": [200, 120, 200],
                               "max_angle_deg": 20, "roll_deg": 20, "period_s": 3}}]}
    if bumped:
        s["rig_bumps"] = [BUMP]
    return s


def simulate(nirtrack, scratch, name, seed, bumped):
    path = scratch / f"{name}.json"
    path.write_text(json.dumps(scene(seed, bumped)))
    seq = scratch / name
    run(nirtrack, "simulate", "--out", seq, "--scene", path, check=True, timeout=900)
    return seq


def tip_errors(nirtrack, seq, rig, out):
    """Tip errors (mm) of the valid poses of `track --rig-check on`, and its summary."""
    result = run(nirtrack, "track", "--input", seq, "--rig", rig, "--out", out, "--rig-check", "on", "--json",
                 check=True, timeout=900)
    truth = [json.loads(line) for line in (seq / "truth.jsonl").read_text().splitlines() if line.strip()]
    got = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
    errors = [np.linalg.norm(np.subtract(g["tip"], w["tip"]))
              for frame, want in zip(got, truth) for g, w in zip(frame["tools"], want["tools"])
              if g["visible"] and g.get("tip") is not None and w.get("tip") is not None]
    return np.array(errors), json.loads(result.stdout)


def test_refine_a_bumped_rig_from_a_waved_tool(nirtrack, scratch):
    wave = simulate(nirtrack, scratch, "wave", 5, True)
    new_rig = scratch / "refined.yml"
    old_text = (wave / "rig.yml").read_text()

    # The old rig file is never overwritten.
    same = run(nirtrack, "calibrate", "--refine", "--input", wave, "--rig", wave / "rig.yml",
               "--out", wave / "rig.yml")
    assert same.returncode != 0 and "old rig file" in same.stderr

    # A window below the rules is refused with the reason, and nothing is written.
    refused = run(nirtrack, "calibrate", "--refine", "--input", wave, "--rig", wave / "rig.yml", "--out", new_rig,
                  "--min-frames", 100, "--json")
    assert refused.returncode == 1 and not new_rig.exists()
    assert "too few frames" in json.loads(refused.stdout)["reason"]

    out = json.loads(run(nirtrack, "calibrate", "--refine", "--input", wave, "--rig", wave / "rig.yml",
                         "--tools", wave / "tools", "--out", new_rig, "--truth", wave / "rig_moved.yml", "--json",
                         check=True, timeout=900).stdout)
    assert out["accepted"], out["reason"]
    assert new_rig.exists() and (wave / "rig.yml").read_text() == old_text
    assert out["held_out_rms_after_px"] < out["held_out_rms_before_px"]
    # The update undoes the turn (new_right_from_old), within 4 of its standard deviations plus 0.005 deg.
    assert abs(out["rotation_deg"][1] + 0.05) < 4 * out["sigma"][1] + 0.005, out
    versus = out["versus_truth"]
    assert versus["refined"]["rotation_deg"] < versus["old"]["rotation_deg"] / 4, versus
    assert versus["refined"]["triangulation"]["distance_100mm_rms_mm"] < 0.05, versus
    assert out["focal"] is None  # the focal length only with --refine-focal

    # With the focal length free too: the bump left it as it was, so it is refined to within its
    # uncertainty of no change, or kept (and said why); the turn is undone as before.
    focal_rig = scratch / "refined_focal.yml"
    with_focal = json.loads(run(nirtrack, "calibrate", "--refine", "--refine-focal", "--input", wave, "--rig",
                                wave / "rig.yml", "--tools", wave / "tools", "--out", focal_rig, "--json",
                                check=True, timeout=900).stdout)
    focal = with_focal["focal"]
    assert with_focal["accepted"] and focal is not None, with_focal
    if focal["refined"]:
        assert abs(focal["right_change_ppm"]) < 4 * focal["right_sigma_ppm"], focal
    else:
        assert focal["note"].startswith("focal length kept"), focal
    assert abs(with_focal["rotation_deg"][1] + 0.05) < 4 * with_focal["sigma"][1] + 0.005, with_focal

    # A new recording of the moved rig, tracked with the old file, with the refined one, and with the
    # true rig (rig_moved.yml): the level of an unbumped rig, to come back to.
    check = simulate(nirtrack, scratch, "check", 6, True)
    old_errors, old_summary = tip_errors(nirtrack, check, check / "rig.yml", scratch / "old.jsonl")
    new_errors, new_summary = tip_errors(nirtrack, check, new_rig, scratch / "new.jsonl")
    ref_errors, _ = tip_errors(nirtrack, check, check / "rig_moved.yml", scratch / "true.jsonl")
    assert old_summary["rig_health"]["state"] == "BUMPED", old_summary["rig_health"]
    assert new_summary["rig_health"]["state"] == "OK", new_summary["rig_health"]
    assert "BUMPED" not in new_summary["rig_health"]["frames_in_state"]
    assert len(new_errors) > 0.8 * len(ref_errors) > 0
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))
    assert rms(new_errors) < 1.5 * rms(ref_errors) + 0.02, (rms(new_errors), rms(ref_errors))
    assert new_errors.max() < 1.0
