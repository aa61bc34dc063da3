"""Files of the PLUS / Slicer world end to end: track -> .igs.mha -> convert -> JSON Lines exact to the last
digit; the .igs.mha read by a plain parser written here (the fields Slicer's
vtkMRMLLinearTransformSequenceStorageNode reads); pivot from a PLUS file; NDI and Atracsys tool import
into tools --check; JPEG sequences tracked and OpenCV's stereo samples calibrated."""
import json
import pathlib
import shutil

import numpy as np
import pytest
from PIL import Image

from conftest import run

DATA = pathlib.Path(__file__).resolve().parents[1] / "Data"
FRAMES = 6


@pytest.fixture(scope="module")
def sequence(nirtrack, tmp_path_factory):
    seq = tmp_path_factory.mktemp("plus") / "seq"
    run(nirtrack, "simulate", "--out", seq, "--frames", FRAMES, check=True, timeout=600)
    return seq


def parse_plus(path):
    """A PLUS sequence header read the way Slicer's storage node does: name = value lines up to
    ElementDataFile; frame fields Seq_FrameNNNN_Field."""
    frames, header = {}, {}
    with open(path, "rb") as f:
        for raw in f:
            line = raw.decode()
            name, _, value = line.partition("=")
            name, value = name.strip(), value.strip()
            if name == "ElementDataFile":
                header[name] = value
                assert f.read() == b"", "a tracker-only file has no pixel data"
                break
            if name.startswith("Seq_Frame"):
                number, _, field = name[len("Seq_Frame"):].partition("_")
                frames.setdefault(int(number), {})[field] = value
            else:
                header[name] = value
    return header, frames


def test_track_to_plus_and_back_is_exact(nirtrack, sequence, scratch):
    jsonl, mha, back = scratch / "run.jsonl", scratch / "run.igs.mha", scratch / "back.jsonl"
    run(nirtrack, "track", "--input", sequence, "--out", jsonl, check=True, timeout=600)
    run(nirtrack, "track", "--input", sequence, "--out", mha, check=True, timeout=600)
    result = run(nirtrack, "convert", "--input", mha, "--out", back, "--json", check=True)
    assert json.loads(result.stdout)["frames"] == FRAMES
    # Equal to the last digit written: the same text.
    assert back.read_text() == jsonl.read_text()
    # And the other way: JSON Lines -> PLUS gives the file track wrote.
    again = scratch / "again.seq.mha"
    run(nirtrack, "convert", "--input", jsonl, "--out", again, check=True)
    assert again.read_bytes() == mha.read_bytes()

    # The file as Slicer reads it: one transform sequence per <Tool>ToTracker, 16 numbers, indexed by
    # Timestamp; a tool not visible is MISSING (identity), never a stale matrix marked OK.
    header, frames = parse_plus(mha)
    assert header["ObjectType"] == "Image" and header["NDims"] == "3"
    assert header["DimSize"].split() == ["0", "0", str(FRAMES)]
    assert header["ElementDataFile"] == "LOCAL"
    tracked = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert sorted(frames) == list(range(FRAMES))
    visible = 0
    for number, want in enumerate(tracked):
        fields = frames[number]
        assert float(fields["Timestamp"]) == want["timestamp"]
        assert fields["FrameName"] == want["frame"]
        for tool in want["tools"]:
            matrix = np.array(fields[tool["name"] + "ToTrackerTransform"].split(), float).reshape(4, 4)
            status = fields[tool["name"] + "ToTrackerTransformStatus"]
            if tool["visible"]:
                visible += 1
                assert status == "OK"
                assert (matrix == np.array(tool["matrix"])).all()
                if "tip" in tool:
                    tip = np.array(fields[tool["name"] + "TipToTrackerTransform"].split(), float).reshape(4, 4)
                    assert (tip[:3, 3] == np.array(tool["tip"])).all()
            else:
                assert status == "MISSING"
                assert (matrix == np.eye(4)).all()
    assert visible > 0


def test_convert_chooses_tools_and_refuses_bad_files(nirtrack, scratch):
    plus = DATA / "plus" / "NwirePhantomFreehandCropped.igs.mha"
    out = scratch / "probe.jsonl"
    run(nirtrack, "convert", "--input", plus, "--out", out, "--tool", "Probe", "--tool", "Stylus", check=True)
    frames = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(frames) == 20  # the file's 20 ultrasound images are skipped, their transforms kept
    assert [t["name"] for t in frames[0]["tools"]] == ["Probe", "Stylus"]
    assert all(f["tools"][0]["visible"] and not f["tools"][1]["visible"] for f in frames)  # Stylus INVALID
    assert frames[0]["tools"][0]["matrix"][2][3] == -1949.07  # Seq_Frame0000_ProbeToTrackerTransform
    assert frames[0]["timestamp"] == 345.627957

    text = (DATA / "plus" / "Prostate10_tracker.igs.mha").read_text()
    truncated = scratch / "truncated.igs.mha"
    truncated.write_text(text[: len(text) // 2])
    result = run(nirtrack, "convert", "--input", truncated, "--out", scratch / "x.jsonl")
    assert result.returncode == 1
    assert "ElementDataFile: missing" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    broken = scratch / "broken.igs.mha"
    broken.write_text(text.replace("Seq_Frame0004_ToolToTrackerTransform = -0.20", "Seq_Frame0004_ToolToTrackerTransform = -O.20"))
    result = run(nirtrack, "convert", "--input", broken, "--out", scratch / "x.jsonl")
    assert result.returncode == 1
    assert "Seq_Frame0004_ToolToTrackerTransform: '-O.20" in result.stderr, result.stderr
    result = run(nirtrack, "convert", "--input", plus, "--out", scratch / "x.jsonl", "--tool", "Needle")
    assert result.returncode == 1 and "NeedleToTrackerTransform: in no frame" in result.stderr


def test_pivot_reads_a_plus_sequence(nirtrack, scratch):
    # Poses rotated about a fixed tip (numpy), one frame MISSING with a wrong matrix that must be skipped.
    rng = np.random.default_rng(4)
    tip, pivot = np.array([1.5, -2.0, -160.0]), np.array([30.0, 40.0, 1200.0])
    lines = ["ObjectType = Image", "NDims = 3", "DimSize = 0 0 41", "Kinds = domain domain list",
             "ElementType = MET_UCHAR"]
    for i in range(41):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.2, 0.6)
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rotation = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        m = np.eye(4)
        m[:3, :3] = rotation
        m[:3, 3] = pivot - rotation @ tip
        status = "OK"
        if i == 7:
            m[:3, 3] += 50.0
            status = "MISSING"
        lines.append(f"Seq_Frame{i:04d}_StylusToTrackerTransform = " + " ".join(repr(float(v)) for v in m.ravel()))
        lines.append(f"Seq_Frame{i:04d}_StylusToTrackerTransformStatus = {status}")
        lines.append(f"Seq_Frame{i:04d}_Timestamp = {i * 0.1}")
    lines.append("ElementDataFile = LOCAL")
    path = scratch / "pivot.igs.mha"
    path.write_text("\n".join(lines) + "\n")
    result = json.loads(run(nirtrack, "pivot", "--input", path, "--tool", "Stylus", "--json", check=True).stdout)
    assert np.allclose(result["tip"], tip, atol=1e-6)
    assert np.allclose(result["pivot"], pivot, atol=1e-6)
    assert result["poses_given"] == 40 and result["skipped_not_visible"] == 1


def test_import_ndi_and_atracsys_tools(nirtrack, scratch):
    roms = DATA / "ndi-rom"
    probe = scratch / "probe.json"
    result = run(nirtrack, "tools", "--import", roms / "8700339.rom", "--out", probe, check=True)
    tool = json.loads(probe.read_text())
    # NDI's geometry of its passive 4-marker probe, and the facing side from the file's normals.
    assert tool["name"] == "NDI8700339"
    assert tool["markers"] == [[0, 0, 0], [0, 28.59, 41.02], [0, 0, 88], [0, -44.32, 40.45]]
    assert tool["facing"] == [1, 0, 0]
    assert "every tool is identifiable" in result.stdout
    # The same tool typed by hand: tools --check finds the two are one rigid body (misfit 0).
    typed = scratch / "typed.json"
    typed.write_text(json.dumps({"name": "Typed", "markers": tool["markers"], "facing": [1, 0, 0]}))
    report = run(nirtrack, "tools", "--check", probe, typed, "--json")
    assert report.returncode == 3
    coincidence = json.loads(report.stdout)["coincidences"][0]
    assert coincidence["permutation"] == [0, 1, 2, 3] and coincidence["rms_mm"] < 1e-9

    user = scratch / "hololens.json"
    run(nirtrack, "tools", "--import", roms / "P4_001.rom", "--out", user, check=True)
    assert json.loads(user.read_text())["min_visible_markers"] == 3
    # Imported and checked with another tool at once; .rom read directly by --check too.
    both = run(nirtrack, "tools", "--import", roms / "P4_001.rom", "--out", user, roms / "8700339.rom", "--json",
               check=True)
    assert [t["name"] for t in json.loads(both.stdout)["tools"]] == ["HoloLens", "NDI8700339"]

    # NDI's 8700248: three markers on one line (0, 50, 105 mm) import as a 5-DOF tool on its Z axis.
    line = scratch / "line.json"
    collinear = run(nirtrack, "tools", "--import", roms / "8700248.rom", "--out", line, check=True)
    tool = json.loads(line.read_text())
    assert tool["dof"] == 5 and tool["markers"] == [[0, 0, 0], [0, 0, 50], [0, 0, 105]]
    assert "5-DOF" in collinear.stderr and "every tool is identifiable" in collinear.stdout
    # An active-marker tool (marker type byte 655 not passive) is refused, saying why.
    active = scratch / "active.rom"
    data = bytearray((roms / "8700339.rom").read_bytes())
    data[655] = 1
    data[4:6] = (sum(data[6:]) & 0xFFFF).to_bytes(2, "little")
    active.write_bytes(bytes(data))
    refused = run(nirtrack, "tools", "--import", active, "--out", scratch / "a.json")
    assert refused.returncode == 1 and "active-marker" in refused.stderr and "byte 655" in refused.stderr
    assert not (scratch / "a.json").exists()
    corrupt = scratch / "corrupt.rom"
    data = bytearray((roms / "8700339.rom").read_bytes())
    data[100] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    result = run(nirtrack, "tools", "--import", corrupt, "--out", scratch / "c.json")
    assert result.returncode == 1 and "checksum" in result.stderr and len(result.stderr.strip().splitlines()) == 1

    stylus = scratch / "stylus.json"
    run(nirtrack, "tools", "--import", DATA / "atracsys" / "stylus.ini", "--out", stylus, check=True)
    tool = json.loads(stylus.read_text())
    assert tool["name"] == "stylus" and tool["tip"] == [0, 0, 0] and len(tool["markers"]) == 4
    # A vendor-prefixed file name: the derived name fits the 7 characters a tool with a tip allows.
    prefixed = scratch / "atracsys-stylus.ini"
    prefixed.write_text((DATA / "atracsys" / "stylus.ini").read_text())
    run(nirtrack, "tools", "--import", prefixed, "--out", stylus, check=True)
    assert json.loads(stylus.read_text())["name"] == "stylus"
    unnamed = scratch / "2024-01.ini"
    unnamed.write_text((DATA / "atracsys" / "stylus.ini").read_text())
    refused = run(nirtrack, "tools", "--import", unnamed, "--out", scratch / "u.json")
    assert refused.returncode == 1 and "give --name" in refused.stderr


def jpeg_copy(seq, out, colour):
    for side in ("left", "right"):
        (out / side).mkdir(parents=True)
        for png in sorted((seq / side).glob("*.png")):
            image = Image.open(png)
            array = np.array(image)
            if array.dtype != np.uint8:
                array = (array / 256).astype(np.uint8)
            picture = Image.fromarray(array)
            if colour:
                picture = picture.convert("RGB")
            picture.save(out / side / (png.stem + ".jpg"), quality=98)
    for name in ("rig.yml", "timestamps.csv"):
        if (seq / name).exists():
            shutil.copy(seq / name, out / name)
    shutil.copytree(seq / "tools", out / "tools")


@pytest.mark.parametrize("colour", [False, True])
def test_track_accepts_jpeg_sequences(nirtrack, sequence, scratch, colour):
    jpeg = scratch / "jpeg"
    jpeg_copy(sequence, jpeg, colour)
    out = scratch / "jpeg.jsonl"
    result = run(nirtrack, "track", "--input", jpeg, "--out", out, "--json", check=True, timeout=600)
    assert ("converted to grey" in result.stderr) == colour
    frames = [json.loads(line) for line in out.read_text().splitlines()]
    truth = [json.loads(line) for line in (sequence / "truth.jsonl").read_text().splitlines()]
    assert len(frames) == FRAMES
    seen = 0
    for got, want in zip(frames, truth):
        for g, w in zip(got["tools"], want["tools"]):
            if g["visible"]:
                seen += 1
                assert w["visible"]
                assert np.linalg.norm(np.array(g["matrix"])[:3, 3] - np.array(w["matrix"])[:3, 3]) < 2.0
    assert seen > 0


def test_calibrate_opencv_stereo_samples(nirtrack, scratch):
    # OpenCV's own samples (left01.jpg ... right14.jpg in one folder; 9x6 inner corners). Square side 1:
    # lengths in squares.
    rig = scratch / "rig.yml"
    result = run(nirtrack, "calibrate", "--input", DATA / "opencv-stereo", "--board", "checkerboard:9x6:1",
                 "--out", rig, "--json", check=True, timeout=600)
    out = json.loads(result.stdout)
    assert out["views_given"] == 13 and out["views_used"] >= 10
    assert out["rms_left_px"] < 1.0 and out["rms_right_px"] < 1.0
    t = np.array(out["T"])
    # The right camera sits beside the left one along x (left camera's frame: right is at +x, so
    # right_from_left moves points by -x), a baseline of a few squares.
    assert t[0] < 0 and abs(t[0]) > 5 * max(abs(t[1]), abs(t[2])) and 1 < np.linalg.norm(t) < 10
    assert rig.exists()


def test_unsupported_images_say_what_was_found(nirtrack, scratch):
    for side in ("left", "right"):
        (scratch / "seq" / side).mkdir(parents=True)
        for i in range(3):
            (scratch / "seq" / side / f"{i:04d}.gif").write_bytes(b"GIF89a")
    for command in (["calibrate", "--board", "checkerboard:9x6:25", "--out", scratch / "r.yml"], ["track"]):
        result = run(nirtrack, command[0], "--input", scratch / "seq", *command[1:])
        assert result.returncode == 1
        assert "found 3 files (.gif: 3); accepted: .png" in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
