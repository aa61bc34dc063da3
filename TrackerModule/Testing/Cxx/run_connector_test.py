#!/usr/bin/env python3
"""run_connector_test.py TEST_DRIVER: the module served by SlicerOpenIGTLink's real server connector,
received by pyigtl (an OpenIGTLink implementation independent of SlicerOpenIGTLink's; every message
decoded, through Testing/Python/serve_helpers.py's StreamReader, since pyigtl's own client keeps only
the latest message per device).

Starts `TEST_DRIVER vtkSlicerNIRTrackerConnectorTest PORT` (vtkSlicerNIRTrackerConnectorTest.cxx: the
module tracking the simulator on a scene with OpenIGTLinkIF's logic), connects a client to
127.0.0.1:PORT once it prints SERVING, receives for a while, disconnects, and checks:
  - the module's tool transforms arrive, named as the nodes (ToolAToTracker, as PlusServer names them);
  - every TRANSFORM ToolAToTracker is one of the poses the module wrote into its node, in order and
    with none missing once the client was connected (matched by content), so no pose was sent that
    the node did not hold as valid, not even while ToolA was out of view;
  - ToolA did go out of view while the client was connected (the test can fail);
  - header v2, metadata TransformStatus OK on every TRANSFORM; which metadata keys arrive is printed
    (the connector sends no TransformValid: docs/slicer.md).
"""
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "Testing", "Python"))
from serve_helpers import StreamReader  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    driver = sys.argv[1]
    port = free_port()
    proc = subprocess.Popen([driver, "vtkSlicerNIRTrackerConnectorTest", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1)
    lines = []
    lock = threading.Lock()

    def reader():
        for line in proc.stdout:
            with lock:
                lines.append(line.rstrip("\n"))

    threading.Thread(target=reader, daemon=True).start()

    def seen(prefix):
        with lock:
            return any(l.startswith(prefix) for l in lines)

    deadline = time.time() + 60
    while not seen("SERVING") and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    if not seen("SERVING"):
        proc.kill()
        print("\n".join("  server| " + l for l in lines))
        print("FAIL: the module's connector never served")
        return 1

    client = StreamReader(port)
    received = []

    def receive():
        while not client.closed:
            m = client.next(timeout=0.2)
            if m is not None and not isinstance(m, tuple):  # (type, header, body): a type pyigtl lacks
                received.append(m)

    receiver = threading.Thread(target=receive, daemon=True)
    receiver.start()
    deadline = time.time() + 60
    # Until ToolA has left the view and come back, and a second more.
    while time.time() < deadline:
        with lock:
            statuses = [l for l in lines if l.startswith("STATUS ToolA ")]
        if len(statuses) >= 3 and statuses[-1].endswith(" OK") and any("OUT_OF_VIEW" in s for s in statuses):
            break
        time.sleep(0.01)
    time.sleep(1.0)
    client.closed = True
    receiver.join(timeout=2)
    client.close()
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    time.sleep(0.2)
    with lock:
        out = list(lines)
    print("\n".join("  server| " + l for l in out if not l.startswith("POSE ")))

    ok = True

    def check(cond, what):
        nonlocal ok
        print(("ok   " if cond else "FAIL ") + what)
        ok = ok and cond

    poses = [np.array([float(v) for v in l.split()[2:]]).reshape(3, 4) for l in out if l.startswith("POSE ToolAToTracker ")]
    tool = [m for m in received if m.message_type == "TRANSFORM" and m.device_name == "ToolAToTracker"]
    names = sorted({(m.message_type, m.device_name) for m in received})
    print("received %d messages: %s" % (len(received), names))
    print("metadata keys of the first ToolAToTracker: %s" % (sorted(tool[0].metadata) if tool else None))
    check(len(tool) >= 20, "at least 20 TRANSFORM ToolAToTracker (got %d)" % len(tool))
    # Find where the received sequence starts in the written one, then compare one to one.
    matched = 0
    if tool:
        first = np.asarray(tool[0].matrix)[:3, :]
        starts = [i for i, p in enumerate(poses) if np.abs(p - first).max() < 1e-3]
        if starts:
            start = starts[0]
            for k, m in enumerate(tool):
                if start + k < len(poses) and np.abs(np.asarray(m.matrix)[:3, :] - poses[start + k]).max() < 1e-3:
                    matched += 1
    check(matched == len(tool), "every ToolAToTracker received is the next pose the module wrote into its node "
          "(%d of %d matched in order)" % (matched, len(tool)))
    statuses = [l.split()[2] for l in out if l.startswith("STATUS ToolA ")]
    check("OUT_OF_VIEW" in statuses, "ToolA went out of view while served (statuses %s)" % statuses)
    check(all(m.header_version >= 2 and m.metadata.get("TransformStatus") == "OK" for m in tool),
          "header v2 with TransformStatus OK on every ToolAToTracker")
    check("TransformValid" not in (tool[0].metadata if tool else {}),
          "the connector sends no TransformValid (what it sends is valid by construction)")
    check(proc.returncode == 0, "the test driver exited 0 after the client left (got %s)" % proc.returncode)
    print("connector test: %s" % ("PASSED" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
