"""`nirtrack serve` against real OpenIGTLink peers: pyigtl's client, raw sockets (garbage), repeated
connections, signals, port conflicts and config files. The server runs the built-in simulated scene
(the README's main command) unless a test says otherwise."""
import json
import signal
import socket
import subprocess
import time

import numpy as np
import pyigtl
import pytest

from serve_helpers import Server, StreamReader, transforms, v2_hello


def is_rigid(matrix):
    m = np.asarray(matrix, dtype=float)
    r = m[:3, :3]
    return (np.allclose(r.T @ r, np.eye(3), atol=1e-4) and abs(np.linalg.det(r) - 1) < 1e-4
            and np.allclose(m[3], [0, 0, 0, 1]))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_default_scene_reaches_a_pyigtl_client_and_stops_cleanly(nirtrack, sig):
    with Server(nirtrack, "--metrics-interval", "0.5") as server:
        assert server.host == "127.0.0.1"  # loopback unless asked otherwise
        client = pyigtl.OpenIGTLinkClient(host=server.host, port=server.port)
        try:
            message = client.wait_for_message("ToolAToTracker", timeout=30)
            assert message is not None, server.stderr
            assert is_rigid(message.matrix)
            # The simulated tools are in the working volume in front of the left camera (z: 1-2.5 m).
            assert 800 < message.matrix[2][3] < 2600
            assert client.wait_for_message("ToolAToTracker", timeout=5) is not None  # it keeps coming
        finally:
            client.stop()
        time.sleep(0.6)
        code = server.stop(sig)
    assert code == 0, server.stderr
    assert "total:" in server.stderr
    assert "fps" in server.stderr


def test_garbage_client_is_disconnected_and_the_server_goes_on(nirtrack):
    with Server(nirtrack) as server:
        good = StreamReader(server.port)
        assert transforms([good.next(30) for _ in range(5)]), server.stderr
        bad = socket.create_connection(("127.0.0.1", server.port), timeout=5)
        bad.sendall(b"GET / HTTP/1.1\r\nHost: localhost\r\n\r\n" + bytes(range(256)))
        # The server closes the connection: recv ends (after whatever it had already queued).
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                if not bad.recv(65536):
                    break
            except ConnectionResetError:
                break
        else:
            pytest.fail("the garbage client was not disconnected")
        bad.close()
        # The well-behaved client is still served.
        t0 = time.time()
        got = []
        while time.time() - t0 < 2:
            m = good.next(2)
            if isinstance(m, pyigtl.TransformMessage):
                got.append(m)
        assert len(got) > 5
        good.close()
        assert server.stop() == 0
    assert "not OpenIGTLink" in server.stderr


def test_clients_disconnect_and_reconnect(nirtrack):
    with Server(nirtrack, "--json") as server:
        for _ in range(3):
            reader = StreamReader(server.port)
            names = set()
            for _ in range(20):
                m = reader.next(30)
                assert m is not None, server.stderr
                names.add(getattr(m, "device_name", ""))
                if "ToolAToTracker" in names:
                    break
            assert "ToolAToTracker" in names
            reader.close()
        client = pyigtl.OpenIGTLinkClient(port=server.port)
        assert client.wait_for_message("ToolAToTracker", timeout=20) is not None
        client.stop()
        assert server.stop() == 0
    summary = json.loads(server.stdout.strip().splitlines()[-1])
    assert summary["server"]["clients_accepted"] >= 4
    assert summary["server"]["clients_rejected_garbage"] == 0


def test_header_v2_client_gets_metadata_and_v1_client_does_not(nirtrack):
    with Server(nirtrack) as server:
        v1 = StreamReader(server.port)
        v2 = StreamReader(server.port)
        v2.send(v2_hello())
        time.sleep(0.3)
        seen_v2 = None
        for _ in range(200):
            m = v2.next(10)
            if isinstance(m, pyigtl.TransformMessage) and m.header_version == 2 and m.device_name == "ToolAToTracker":
                seen_v2 = m
                break
        assert seen_v2 is not None, server.stderr
        assert seen_v2.metadata["TransformStatus"] in ("OK", "OUT_OF_VIEW", "MISSING")
        assert seen_v2.metadata["TransformValid"] == ("1" if seen_v2.metadata["TransformStatus"] == "OK" else "0")
        for _ in range(20):
            m = v1.next(10)
            assert m is not None
            if isinstance(m, tuple) and m[0] == "STATUS":  # the rig's health on a change (raw: pyigtl lacks STATUS)
                assert m[1]["header_version"] == 1
                continue
            assert m.header_version == 1
            assert not getattr(m, "metadata", {})
        v1.close()
        v2.close()
        assert server.stop() == 0


def test_port_in_use_is_a_clear_error(nirtrack):
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen(1)
    port = holder.getsockname()[1]
    try:
        result = subprocess.run([nirtrack, "serve", "--port", str(port)], capture_output=True, text=True, timeout=60)
    finally:
        holder.close()
    assert result.returncode != 0
    error_lines = [l for l in result.stderr.splitlines() if "nirtrack serve:" in l]
    assert len(error_lines) == 1, result.stderr
    assert f"port {port} on 127.0.0.1 is already in use" in error_lines[0]


def test_config_file_holds_the_flags(nirtrack, scratch):
    config = scratch / "serve.json"
    config.write_text(json.dumps({"rate": 30, "metrics_interval": 0.3, "port": 1, "host": "127.0.0.1"}))
    # --port 0 (added by Server) on the command line overrides the file's port.
    with Server(nirtrack, "--config", config) as server:
        client = pyigtl.OpenIGTLinkClient(port=server.port)
        assert client.wait_for_message("ToolAToTracker", timeout=30) is not None
        client.stop()
        time.sleep(0.5)
        assert server.stop() == 0
    assert "at 30 Hz" in server.stderr
    bad = scratch / "bad.json"
    bad.write_text(json.dumps({"prot": 18944}))
    result = subprocess.run([nirtrack, "serve", "--config", str(bad)], capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert 'key "prot"' in result.stderr and str(bad) in result.stderr
