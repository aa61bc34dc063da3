"""nirtrack pivot against scikit-surgerycalibration (PyPI; sksurgerycalibration.algorithms.pivot) on
the same poses: the one-step (aos) tip, pivot and residual_error (its RMS over the 3N coordinates)
must agree to 1e-6 relative. The other two error definitions are recomputed here from the
scikit-surgerycalibration solution: RMS tip-to-pivot distance, and SlicerIGT's mean distance (IGSIO
vtkIGSIOPivotCalibrationAlgo::ComputePivotCalibrationError). Also: the outcome codes in --json, the
input filter, and spin calibration with a known shaft."""
import json

import numpy as np
import pytest
from sksurgerycalibration.algorithms import pivot as skpivot

from conftest import run

TIP = np.array([0.0, 214.14, -13.77])
PIVOT = np.array([30.0, -20.0, 1400.0])
MARKERS = np.array([[0, 0, 0], [70.71, 0, 0], [23.57, 47.14, 0], [0, 70.71, 0], [-47.14, 23.57, 0],
                    [-70.71, 0, 0]], float)  # the paper's tool A


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def measured(truth, sigma, rng):
    """The pose a tracker reports when each marker is seen with noise sigma (Kabsch fit)."""
    if sigma == 0:
        return truth
    seen = MARKERS @ truth[:3, :3].T + truth[:3, 3] + rng.normal(scale=sigma, size=MARKERS.shape)
    a, b = MARKERS - MARKERS.mean(0), seen - seen.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1, 1, d]) @ u.T
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = seen.mean(0) - r @ MARKERS.mean(0)
    return m


def pivoting_poses(count, sigma, seed, max_angle=0.5):
    rng = np.random.default_rng(seed)
    poses = []
    for _ in range(count):
        r = rotation(rng.normal(size=3), rng.uniform(0.1, max_angle)) @ rotation([1, 0, 0], np.pi)
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = PIVOT - r @ TIP
        poses.append(measured(m, sigma, rng))
    return np.array(poses)


def write_csv(path, poses):
    # repr: the shortest text that reads back as the same double, so both programs see equal data.
    path.write_text("\n".join(",".join(repr(float(v)) for v in m.ravel()) for m in poses) + "\n")


def pivot_json(nirtrack, csv, *extra, check=True):
    result = run(nirtrack, "pivot", "--input", csv, "--json", *extra, check=check)
    return json.loads(result.stdout), result


def relative(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(np.asarray(b))


@pytest.mark.parametrize("sigma,outliers", [(0.1, False), (1.0, False), (0.1, True)])
def test_aos_and_rms_equal_scikit_surgery(nirtrack, scratch, sigma, outliers):
    poses = pivoting_poses(300, sigma, seed=int(sigma * 10) + outliers)
    if outliers:  # 10 % slipped 10-20 mm out of the divot: both solvers must agree on them too
        rng = np.random.default_rng(5)
        for m in poses[::10]:
            m[:3, 3] += rng.uniform(10, 20) * rng.normal(size=3) / np.sqrt(3)
    csv = scratch / "poses.csv"
    write_csv(csv, poses)
    ours, _ = pivot_json(nirtrack, csv, "--method", "aos")
    tip, pivot, residual_error = skpivot.pivot_calibration(poses, {"method": "aos"})
    tip, pivot = np.ravel(tip), np.ravel(pivot)
    assert relative(ours["tip"], tip) < 1e-6
    assert relative(ours["pivot"], pivot) < 1e-6
    assert abs(ours["rms_coordinate_mm"] - residual_error) / residual_error < 1e-6
    distances = np.linalg.norm(poses[:, :3, :3] @ tip + poses[:, :3, 3] - pivot, axis=1)
    assert abs(ours["rms_distance_mm"] - np.sqrt(np.mean(distances ** 2))) / residual_error < 1e-6
    assert abs(ours["mean_distance_mm"] - np.mean(distances)) / np.mean(distances) < 1e-6
    assert ours["rms_mm"] == ours["rms_distance_mm"]
    if not outliers:
        # Bound 1 sigma (pivot_calibration_test.cc bounds by 4 least-squares standard errors).
        assert np.linalg.norm(tip - TIP) < sigma + 0.02
    else:
        # IGSIO's iterative 3-sigma removal drops the slipped poses that aos cannot.
        robust, _ = pivot_json(nirtrack, csv, "--method", "3sigma")
        assert np.linalg.norm(np.array(robust["tip"]) - TIP) < 2 * sigma  # as on clean data
        assert np.linalg.norm(tip - TIP) > 0.5
        assert all(f"line {i + 1}" in robust["outliers"] for i in range(0, 300, 10))


def test_outcome_codes(nirtrack, scratch):
    def refused(poses, *extra):
        csv = scratch / "refused.csv"
        write_csv(csv, poses)
        out, result = pivot_json(nirtrack, csv, *extra, check=False)
        assert result.returncode != 0
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert out["outcome"] in result.stderr and out["message"] in result.stderr
        return out

    assert refused(pivoting_poses(9, 0.1, 1))["outcome"] == "not_enough_points"
    small = refused(pivoting_poses(50, 0.1, 2, max_angle=0.12))
    assert small["outcome"] == "not_enough_variation" and "first pose" in small["message"]
    one_axis = [np.eye(4) for _ in range(30)]
    for i, m in enumerate(one_axis):
        m[:3, :3] = rotation([1, 0, 0], -0.4 + 0.8 * i / 29) @ rotation([1, 0, 0], np.pi)
        m[:3, 3] = PIVOT - m[:3, :3] @ TIP
    assert refused(np.array(one_axis))["outcome"] == "not_enough_variation"
    high = refused(pivoting_poses(100, 1.0, 3), "--max-error", "0.5")
    assert high["outcome"] == "high_error" and "0.5" in high["message"]
    csv = scratch / "ok.csv"
    write_csv(csv, pivoting_poses(100, 1.0, 3))
    ok, _ = pivot_json(nirtrack, csv, "--max-error", "5")
    assert ok["outcome"] == "success" and ok["mean_distance_mm"] < 5


def test_input_filter_skips_repeated_poses(nirtrack, scratch):
    poses = pivoting_poses(60, 0.1, 4)
    held = np.repeat(poses, 3, axis=0)  # the tool held still for three frames at each pose
    held[1::3, :3, 3] += 0.5           # jitter of 0.5 mm: still "the same pose"
    a, b = scratch / "distinct.csv", scratch / "held.csv"
    write_csv(a, poses)
    write_csv(b, held)
    distinct, _ = pivot_json(nirtrack, a)
    filtered, _ = pivot_json(nirtrack, b, "--min-step-mm", "3", "--min-step-deg", "5")
    assert filtered["skipped_close"] >= 120
    # Only repeats (and a few genuinely close neighbours) were skipped: the result barely moves.
    assert filtered["poses_given"] == 180 - filtered["skipped_close"]
    assert np.linalg.norm(np.array(filtered["tip"]) - np.array(distinct["tip"])) < 0.1


def spin_poses(count, range_deg, sigma, seed, shaft):
    rng = np.random.default_rng(seed)
    base = rotation([0, 1, 0], np.radians(20)) @ rotation([1, 0, 0], np.pi)
    poses = []
    for i in range(count):
        m = np.eye(4)
        m[:3, :3] = base @ rotation(shaft, np.radians(range_deg) * i / (count - 1))
        m[:3, 3] = PIVOT - m[:3, :3] @ TIP
        poses.append(measured(m, sigma, rng))
    return np.array(poses)


def test_spin_orients_the_tip_frame(nirtrack, scratch):
    # The shaft from the tip toward the markers, 6 deg off the tip offset's direction.
    shaft = rotation([0, 0, 1], np.radians(6)) @ (-TIP / np.linalg.norm(TIP))
    pivots, spins = scratch / "pivot.csv", scratch / "spin.csv"
    write_csv(pivots, pivoting_poses(200, 0.1, 6))
    write_csv(spins, spin_poses(200, 360, 0.1, 7, shaft))
    out, _ = pivot_json(nirtrack, pivots, "--spin", spins)
    found = np.array(out["spin"]["shaft"])
    assert np.degrees(np.arccos(np.clip(found @ shaft, -1, 1))) < 0.5
    m = np.array(out["tool_from_tip"]).reshape(4, 4)
    assert np.allclose(m[:3, 3], out["tip"]) and np.allclose(m[3], [0, 0, 0, 1])
    assert np.allclose(m[:3, 2], -found, atol=1e-12)          # tip frame -Z along the shaft
    assert np.allclose(m[:3, :3].T @ m[:3, :3], np.eye(3), atol=1e-12)
    flipped, _ = pivot_json(nirtrack, pivots, "--spin", spins, "--flip")
    assert np.allclose(flipped["spin"]["shaft"], -found, atol=1e-12)
    # Without a spin the tip frame has the tool's orientation.
    plain, _ = pivot_json(nirtrack, pivots)
    assert np.allclose(np.array(plain["tool_from_tip"]).reshape(4, 4)[:3, :3], np.eye(3))

    few = scratch / "few.csv"
    write_csv(few, spin_poses(8, 360, 0.1, 8, shaft))
    out, result = pivot_json(nirtrack, pivots, "--spin", few, check=False)
    assert result.returncode != 0 and out["outcome"] == "not_enough_points" and out["step"] == "spin"
    narrow = scratch / "narrow.csv"
    write_csv(narrow, spin_poses(30, 12, 0.0, 9, shaft))
    out, result = pivot_json(nirtrack, pivots, "--spin", narrow, check=False)
    assert result.returncode != 0 and out["outcome"] == "not_enough_variation"


if __name__ == "__main__":
    # The figures of docs/calibration.md ("Measured"):
    #   NIRTRACK=build/Apps/nirtrack/nirtrack .venv/bin/python Testing/Python/test_pivot_sksurgery.py
    import os
    import pathlib
    import tempfile

    binary = os.environ["NIRTRACK"]
    folder = pathlib.Path(tempfile.mkdtemp())
    print("noise  method  tip_err_mm  vs_sksurgery_rel  rms_3N_mm  rms_dist_mm  mean_dist_mm  used")
    for sigma, outliers in [(0.1, False), (1.0, False), (0.1, True)]:
        poses = pivoting_poses(300, sigma, seed=int(sigma * 10) + outliers)
        if outliers:
            rng = np.random.default_rng(5)
            for m in poses[::10]:
                m[:3, 3] += rng.uniform(10, 20) * rng.normal(size=3) / np.sqrt(3)
        csv = folder / "poses.csv"
        write_csv(csv, poses)
        sk_tip, sk_pivot, sk_rms = skpivot.pivot_calibration(poses, {"method": "aos"})
        for method in ["aos", "3sigma", "ransac"]:
            out, _ = pivot_json(binary, csv, "--method", method)
            rel = relative(out["tip"], np.ravel(sk_tip)) if method == "aos" else float("nan")
            label = f"{sigma}{'+10%' if outliers else ''}"
            print(f"{label:6} {method:7} {np.linalg.norm(np.array(out['tip']) - TIP):10.4f}  "
                  f"{rel:16.2e}  {out['rms_coordinate_mm']:9.4f}  {out['rms_distance_mm']:11.4f}  "
                  f"{out['mean_distance_mm']:12.4f}  {out['poses_used']}")
        print(f"{'':6} sksurgery aos residual_error {sk_rms:.6f} mm")
    shaft = rotation([0, 0, 1], np.radians(6)) @ (-TIP / np.linalg.norm(TIP))
    for sigma in [0.1, 1.0]:
        write_csv(folder / "pivot.csv", pivoting_poses(200, sigma, 6))
        write_csv(folder / "spin.csv", spin_poses(200, 360, sigma, 7, shaft))
        out, _ = pivot_json(binary, folder / "pivot.csv", "--spin", folder / "spin.csv")
        angle = np.degrees(np.arccos(np.clip(np.array(out["spin"]["shaft"]) @ shaft, -1, 1)))
        print(f"spin 200 poses over 360 deg, marker noise {sigma} mm: shaft error {angle:.3f} deg, "
              f"spin error {out['spin']['error']:.5f} ({out['spin']['error_deg']:.3f} deg)")
