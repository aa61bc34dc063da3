"""nirtrack bench end to end, at a small size: every stage it promises is in the JSON, the pipeline it
times sees the scene's three tools, and its recognition protocol finds them with no wrong pose.
Timings are printed figures, not asserted (docs: benchmarks print, tests check behaviour)."""
import json

from conftest import run


def test_bench_json_has_every_stage_and_a_clean_protocol(nirtrack):
    result = run(nirtrack, "bench", "--frames", 2, "--repeats", 1, "--timing-frames", 5,
                 "--latency-seconds", 1, "--rate", 60, "--clients", 2, "--protocol-frames", 200, "--json",
                 check=True, timeout=600)
    out = json.loads(result.stdout)
    for stage in ("render_stereo", "detect_view", "recognize", "stereo_frame"):
        assert out["stages"][stage]["default"] > 0, stage
    assert out["stages"]["detect_view"]["paper"] > 0
    assert out["tools_visible_per_frame"]["default"] == 3
    assert set(out["recognize_by_tool_count"]) == {"1", "2", "3", "10", "25"}
    assert out["latency"]["p99_ms"] > 0
    protocol = out["recognition_protocol"]
    for condition in ("clean", "interference"):
        default = protocol["default"][condition]
        assert default["tool_frames_visible"] >= 350
        assert default["rate_pct"] >= 99.0
        assert default["wrong_identity"] == 0 and default["wrong_tip"] == 0
        assert 0 < default["tip_rms_mm"] < 0.5
        assert protocol["paper"][condition]["found"] > 0


def test_bench_can_skip_the_protocol_and_rejects_bad_counts(nirtrack):
    result = run(nirtrack, "bench", "--frames", 1, "--repeats", 1, "--timing-frames", 2, "--no-latency",
                 "--protocol-frames", 0, "--json", check=True, timeout=600)
    assert "recognition_protocol" not in json.loads(result.stdout)
    result = run(nirtrack, "bench", "--protocol-frames", -1)
    assert result.returncode != 0 and "protocol-frames" in result.stderr
