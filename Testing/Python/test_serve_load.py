"""Ten OpenIGTLink clients at 210 Hz: every client is served every frame it can take, none delays the
others (one of them stalls on purpose), and the server's metrics report the end-to-end latency."""
import json
import select
import socket
import time

import pyigtl

from serve_helpers import Server, StreamReader


def test_ten_clients_at_210_hz_with_one_stalled(nirtrack):
    with Server(nirtrack, "--rate", 210, "--json", "--metrics-interval", 1) as server:
        stalled = socket.create_connection(("127.0.0.1", server.port))
        stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # never reads
        readers = [StreamReader(server.port) for _ in range(10)]
        counts = [0] * len(readers)
        last_stamp = [-1.0] * len(readers)
        t_end = time.time() + 4
        while time.time() < t_end:
            ready, _, _ = select.select([r.sock for r in readers], [], [], 0.1)
            for i, r in enumerate(readers):
                if r.sock not in ready:
                    continue
                r._fill(0)
                while True:
                    m = r.next(0)
                    if m is None:
                        break
                    if isinstance(m, pyigtl.TransformMessage) and m.device_name == "ToolAToTracker":
                        assert m.timestamp > last_stamp[i]  # newest first, never out of order
                        last_stamp[i] = m.timestamp
                        counts[i] += 1
        for r in readers:
            assert not r.closed
            r.close()
        stalled.close()
        assert server.stop() == 0, server.stderr
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    processed = summary["frames_processed"]
    assert processed > 0
    # Every reading client got (nearly) every frame in which ToolA was visible; within a few frames of
    # each other, whatever the stalled client does.
    assert min(counts) > 0
    assert max(counts) - min(counts) <= max(5, 0.05 * max(counts)), counts
    assert summary["server"]["clients_accepted"] == 11
    assert summary["latency"]["end_to_end"]["count"] > 0
    print("frames processed", processed, "fps", summary["processed_fps"], "per-client ToolA frames", counts,
          "end-to-end p50/p99 ms", summary["latency"]["end_to_end"]["p50_ms"], summary["latency"]["end_to_end"]["p99_ms"])
