"""nirtrack bench end to end, at a small size: every stage it promises is in the JSON, the pipeline it
times sees the scene's three tools, and its recognition protocol finds them with no wrong pose.
Timings are printed figures, not asserted (docs: benchmarks print, tests check behaviour)."""
import json

from conftest import run


def test_bench_json_has_every_stage_and_a_clean_protocol(nirtrack):
    result = run(nirtrack, "bench", "--frames", 2, "--repeats", 1, "--timing-frames", 5,
                 "--latency-seconds", 1, "--rate", 60, "--clients", 2, "--protocol-frames", 200,
                 "--mode-frames", 20, "--high-resolution", "", "--json",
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
                 "--protocol-frames", 0, "--mode-frames", 10, "--high-resolution", "", "--json",
                 check=True, timeout=600)
    assert "recognition_protocol" not in json.loads(result.stdout)
    result = run(nirtrack, "bench", "--protocol-frames", -1)
    assert result.returncode != 0 and "protocol-frames" in result.stderr


def test_bench_sets_both_recognition_modes_side_by_side(nirtrack):
    """Tracking mode against the full search in one run: the rendered scene at both sizes, synthetic
    moving tools (3, 10, 25 with strays), the moving protocol and a tool crossing the view. The two
    modes report the same tools from the same detections but in rare frames; tracking mode reports the
    crossing tool within its full-search period of the full search."""
    result = run(nirtrack, "bench", "--frames", 3, "--repeats", 1, "--timing-frames", 2, "--no-latency",
                 "--protocol-frames", 60, "--mode-frames", 60, "--strays", 20, "--full-search-every", 10,
                 "--json", check=True, timeout=900)
    out = json.loads(result.stdout)
    assert out["full_search_every"] == 10
    sizes = out["modes_rendered"]
    assert [s["image"] for s in sizes] == ["1280x1024", "2448x2048"]
    for size in sizes:
        assert size["pixel_pass"] > 0 and size["detect_view"] > 0
        for mode in ("full", "tracking"):
            assert size[mode]["stereo_frame"] > 0
            assert size[mode]["tools_visible_per_frame"] == 3, (size["image"], mode)
    synthetic = out["modes_synthetic"]
    assert set(synthetic["by_tool_count"]) == {"3", "10", "25"}
    for name, c in list(synthetic["by_tool_count"].items()) + [("protocol", synthetic["protocol_moving"])]:
        # Tracking mode adds no wrong pose to the full search's; it differs from it in rare frames (by a
        # marker the full search leaves to neither tool as contested: docs/recognition.md), besides
        # frames where it matched in both views a marker the full search did not.
        assert c["tracking"]["wrong"] <= c["full"]["wrong"], name
        assert 0 <= c["frames_with_more_markers"] <= c["frames_differing"], name
        assert c["frames_differing"] - c["frames_with_more_markers"] <= max(1, c["frames"] // 20), name
        assert abs(c["tracking"]["found_pct"] - c["full"]["found_pct"]) <= 1.0, name
        assert c["full_searches"] < c["frames"], name
    crossing = synthetic["crossing"]
    assert 0 <= crossing["first_full"] <= crossing["first_tracking"] < crossing["first_full"] + 10
    assert crossing["reported_not_visible_tracking"] == crossing["reported_not_visible_full"]
    result = run(nirtrack, "bench", "--full-search-every", 0)
    assert result.returncode != 0 and "full-search-every" in result.stderr
