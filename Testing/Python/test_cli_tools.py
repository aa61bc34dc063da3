"""nirtrack tools --check on the shipped and on hand-made tool files."""
import json

from conftest import run


def test_paper_tools_a_and_b_are_one_body_turned_over(nirtrack, resources):
    result = run(nirtrack, "tools", "--check", resources / "Tools", "--json", check=True)
    report = json.loads(result.stdout)
    assert [t["name"] for t in report["tools"]] == ["ToolA", "ToolB", "ToolC"]
    pairs = {(c["first"], c["second"]) for c in report["coincidences"]}
    assert pairs == {("ToolA", "ToolB")}
    a_b = report["coincidences"][0]
    assert abs(a_b["rotation_deg"] - 180.0) < 0.1
    assert a_b["facing_distinguishes"] is True
    assert [s["first"] for s in report["self_symmetries"]] == ["ToolC"]
    assert report["identifiable"] is True


def test_congruent_tools_without_facing_are_reported_ambiguous(nirtrack, scratch):
    a = {"name": "ProbeA", "markers": [[0, 0, 0], [60, 0, 0], [0, 40, 0], [10, 10, 30]]}
    # ProbeB: the same body moved and with its markers listed in another order.
    b = {"name": "ProbeB", "markers": [[100, 40, 0], [100, 0, 0], [160, 0, 0], [110, 10, 30]]}
    (scratch / "a.json").write_text(json.dumps(a))
    (scratch / "b.json").write_text(json.dumps(b))
    result = run(nirtrack, "tools", "--check", scratch / "a.json", scratch / "b.json")
    assert result.returncode == 3, result.stdout + result.stderr
    assert "NOT told apart" in result.stdout or "cannot be told apart" in result.stdout


def test_malformed_tool_file_is_named(nirtrack, scratch):
    bad = scratch / "bad.json"
    bad.write_text('{"name": "Probe", "markers": [[0,0,0],[5,0,0],[0,50,0]]}')
    result = run(nirtrack, "tools", "--check", bad)
    assert result.returncode != 0
    assert "bad.json" in result.stderr and "closer than one marker diameter" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
