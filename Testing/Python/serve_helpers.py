"""Running `nirtrack serve` for tests, and reading its OpenIGTLink stream with pyigtl's own parser.

The server is started with --port 0 and the bound port is read from its "listening on HOST:PORT"
line, so tests running in parallel never collide on ports.
"""
import os
import re
import select
import signal
import socket
import struct
import subprocess
import threading
import time

import pyigtl

HEADER_SIZE = pyigtl.MessageBase.IGTL_HEADER_SIZE


class Server:
    def __init__(self, nirtrack, *args, startup_timeout=60.0):
        self.args = [nirtrack, "serve", "--port", "0", *map(str, args)]
        self.proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.stdout_lines = []
        self.stderr_lines = []
        self._listening = threading.Event()
        self.host = None
        self.port = None
        self._threads = [threading.Thread(target=self._drain, args=(self.proc.stdout, self.stdout_lines, True), daemon=True),
                         threading.Thread(target=self._drain, args=(self.proc.stderr, self.stderr_lines, False), daemon=True)]
        for t in self._threads:
            t.start()
        deadline = time.time() + startup_timeout
        while not self._listening.wait(0.05):
            if self.proc.poll() is not None or time.time() > deadline:
                self.proc.kill()
                self.proc.wait()
                for t in self._threads:
                    t.join(5)
                raise AssertionError(f"nirtrack serve did not start ({self.proc.returncode}): {self.stderr}")

    def _drain(self, stream, lines, look_for_port):
        for line in stream:
            lines.append(line)
            if look_for_port:
                m = re.match(r"listening on (\S+):(\d+)", line)
                if m:
                    self.host, self.port = m.group(1), int(m.group(2))
                    self._listening.set()

    @property
    def stderr(self):
        return "".join(self.stderr_lines)

    @property
    def stdout(self):
        return "".join(self.stdout_lines)

    def stop(self, sig=signal.SIGINT, timeout=30.0):
        """Interrupts the server and returns its exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError("nirtrack serve did not stop on " + str(sig))
        for t in self._threads:
            t.join(5)
        return code

    def wait(self, timeout=60.0):
        code = self.proc.wait(timeout)
        for t in self._threads:
            t.join(5)
        return code

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class StreamReader:
    """A raw TCP client that decodes every message with pyigtl (pyigtl's own client keeps only the
    latest message per device name; tests that compare every frame need all of them)."""

    def __init__(self, port, host="127.0.0.1"):
        self.sock = socket.create_connection((host, port), timeout=10)
        self.buffer = b""
        self.closed = False

    def send(self, message):
        self.sock.sendall(message.pack())

    def _fill(self, timeout):
        ready, _, _ = select.select([self.sock], [], [], timeout)
        if not ready:
            return False
        try:
            chunk = self.sock.recv(65536)
        except (ConnectionResetError, socket.timeout):
            chunk = b""
        if not chunk:
            self.closed = True
            return False
        self.buffer += chunk
        return True

    def next(self, timeout=5.0):
        """The next message (a pyigtl message, or a (type, header, body) tuple for types pyigtl does
        not know), or None on timeout / close."""
        deadline = time.time() + timeout
        while True:
            if len(self.buffer) >= HEADER_SIZE:
                header = pyigtl.MessageBase.parse_header(self.buffer[:HEADER_SIZE])
                total = HEADER_SIZE + header["body_size"]
                if len(self.buffer) >= total:
                    body = self.buffer[HEADER_SIZE:total]
                    crc = struct.unpack("> Q", self.buffer[50:58])[0]
                    assert crc == pyigtl.messages.CRC64(body), "CRC mismatch from the server"
                    self.buffer = self.buffer[total:]
                    message = pyigtl.MessageBase.create_message(header["message_type"])
                    if message is None:
                        return (header["message_type"], header, body)
                    message.unpack(header, body)
                    return message
            remaining = deadline - time.time()
            if self.closed or remaining <= 0 or not self._fill(remaining):
                return None

    def all_until_closed(self, timeout=60.0):
        messages = []
        deadline = time.time() + timeout
        while time.time() < deadline:
            m = self.next(max(0.01, deadline - time.time()))
            if m is None:
                if self.closed:
                    break
                continue
            messages.append(m)
        return messages

    def close(self):
        self.sock.close()


def v2_hello(device_name="TestClient"):
    """A header-v2 message (pyigtl STRING with metadata): how a client tells the server it reads v2."""
    message = pyigtl.StringMessage("hello", device_name=device_name)
    message.header_version = 2
    message.metadata = {"Client": "pytest"}
    return message


def transforms(messages):
    return [m for m in messages if isinstance(m, pyigtl.TransformMessage)]
