"""nirtrack simulate end to end: the sequence folder of interfaces.md, truth.jsonl, determinism, errors."""
import csv
import hashlib
import json

from conftest import run


def digest(folder):
    h = hashlib.sha256()
    for path in sorted((folder / "left").iterdir()) + sorted((folder / "right").iterdir()):
        h.update(path.read_bytes())
    return h.hexdigest()


def test_default_scene_writes_a_complete_sequence(nirtrack, scratch):
    out = scratch / "seq"
    result = run(nirtrack, "simulate", "--out", out, "--frames", 4, "--json", "--overwrite", check=True)
    summary = json.loads(result.stdout)
    assert summary["frames"] == 4
    names = sorted(p.name for p in (out / "left").iterdir())
    assert names == sorted(p.name for p in (out / "right").iterdir())
    assert names == ["000000.png", "000001.png", "000002.png", "000003.png"]
    assert (out / "rig.yml").is_file()
    assert sorted(p.name for p in (out / "tools").iterdir()) == ["ToolA.json", "ToolB.json"]
    with open(out / "timestamps.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["name", "left_timestamp_s", "right_timestamp_s"]
    assert [r[0] for r in rows[1:]] == ["000000", "000001", "000002", "000003"]
    assert abs(float(rows[2][1]) - 1 / 30) < 1e-9
    lines = (out / "truth.jsonl").read_text().splitlines()
    assert len(lines) == 4
    tools = json.loads((out / "tools" / "ToolA.json").read_text())
    for line in lines:
        frame = json.loads(line)
        assert [t["name"] for t in frame["tools"]] == ["ToolA", "ToolB"]
        a = frame["tools"][0]
        assert a["visible"] is True
        m = a["matrix"]
        assert m[3] == [0, 0, 0, 1]
        # markers are the definition moved by the matrix (ToolToTracker, row-major)
        for local, marker in zip(tools["markers"], a["markers"]):
            if marker is None:
                continue
            moved = [sum(m[r][c] * local[c] for c in range(3)) + m[r][3] for r in range(3)]
            assert max(abs(x - y) for x, y in zip(moved, marker)) < 1e-6
        assert 1100 < a["tip"][2] < 1900
        assert len(frame["stray_markers"]) == 1


def test_same_seed_same_images_other_seed_other_images(nirtrack, scratch):
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        run(nirtrack, "simulate", "--out", scratch / name, "--frames", 2, "--seed", seed, "--overwrite", check=True)
    assert digest(scratch / "a") == digest(scratch / "b")
    assert digest(scratch / "a") != digest(scratch / "c")


def test_sixteen_bit_scene_from_resources(nirtrack, scratch, resources):
    scene = json.loads((resources / "Scenes" / "stability.json").read_text())
    scene["sensor"] = {"bit_depth": 12}
    (scratch / "scene.json").write_text(json.dumps(scene))
    out = scratch / "seq12"
    run(nirtrack, "simulate", "--out", out, "--scene", scratch / "scene.json", "--frames", 1, "--overwrite",
        check=True)
    png = (out / "left" / "000000.png").read_bytes()
    assert png[24] == 16  # PNG IHDR bit depth


def test_malformed_scene_is_rejected_naming_the_field(nirtrack, scratch):
    bad = scratch / "bad.json"
    bad.write_text('{"tools": [{"definition": "ToolA", "motion": {"type": "static", "positon": [0, 0, 1500]}}]}')
    result = run(nirtrack, "simulate", "--out", scratch / "never", "--scene", bad)
    assert result.returncode != 0
    assert "bad.json" in result.stderr and "tools[0].motion" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (scratch / "never" / "left").exists()


def test_refuses_to_overwrite_without_flag(nirtrack, scratch):
    out = scratch / "once"
    run(nirtrack, "simulate", "--out", out, "--frames", 1, "--overwrite", check=True)
    result = run(nirtrack, "simulate", "--out", out, "--frames", 1)
    assert result.returncode != 0 and "--overwrite" in result.stderr
