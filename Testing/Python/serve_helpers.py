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
    def __init__(self, nirtrack, *args, startup_timeout=60.0, cwd=None):
        self.args = [nirtrack, "serve", "--port", "0", *map(str, args)]
        self.proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)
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
        self._attach(socket.create_connection((host, port), timeout=10))

    @classmethod
    def from_socket(cls, sock):
        """A reader on a socket connected elsewhere (e.g. inside a network namespace)."""
        reader = cls.__new__(cls)
        reader._attach(sock)
        return reader

    def _attach(self, sock):
        self.sock = sock
        self.buffer = b""
        self.closed = False
        self.log = None  # a list: every message next() returns is appended

    def send(self, message):
        self.sock.sendall(message.pack())

    def send_raw(self, data):
        self.sock.sendall(data)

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
                        message = (header["message_type"], header, body)
                    else:
                        message.unpack(header, body)
                    if self.log is not None:
                        self.log.append(message)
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


# ---- Raw OpenIGTLink messages for types pyigtl does not know (STATUS, COMMAND, RTS_COMMAND) ----

def pack_raw(message_type, device_name, content, header_version=2, metadata=None, message_id=0, timestamp=None):
    """One message as OpenIGTLink's header.md lays it out; the CRC is pyigtl's."""
    metadata = metadata or {}
    body = content
    if header_version >= 2:
        meta_header = struct.pack("> H", len(metadata))
        meta_body = b""
        for key, value in metadata.items():
            k, v = key.encode(), value.encode()
            meta_header += struct.pack("> H H I", len(k), 3, len(v))
            meta_body += k + v
        body = struct.pack("> H H I I", 12, len(meta_header), len(meta_body), message_id) + content + meta_header + meta_body
    t = time.time() if timestamp is None else timestamp
    seconds = int(t)
    fraction = int((t - seconds) * 2**32) & 0xFFFFFFFF
    header = struct.pack("> H 12s 20s I I Q Q", header_version, message_type.encode(), device_name.encode(),
                         seconds, fraction, len(body), pyigtl.messages.CRC64(body))
    return header + body


def slicer_hello(version=2):
    """What OpenIGTLinkIF sends on connect (vtkMRMLIGTLConnectorNode.cxx, ConnectedEvent): a STATUS with
    an empty device name and metadata dummy=dummy, so header v2."""
    content = struct.pack("> H Q 20s", 1, 0, b"") + b"\0"
    return pack_raw("STATUS", "", content, header_version=version, metadata={"dummy": "dummy"})


def split_body(header, body):
    """(content, metadata as an ordered dict, message_id) of a raw message."""
    if header["header_version"] < 2:
        return body, {}, 0
    ext, meta_header_size, meta_size, message_id = struct.unpack("> H H I I", body[:12])
    content = body[ext:len(body) - meta_header_size - meta_size]
    meta_header = body[len(body) - meta_header_size - meta_size:len(body) - meta_size]
    meta_body = body[len(body) - meta_size:]
    metadata = {}
    if meta_header_size:
        count = struct.unpack("> H", meta_header[:2])[0]
        used = 0
        for i in range(count):
            key_size, _, value_size = struct.unpack("> H H I", meta_header[2 + 8 * i:10 + 8 * i])
            key = meta_body[used:used + key_size].decode()
            used += key_size
            metadata[key] = meta_body[used:used + value_size].decode()
            used += value_size
    return content, metadata, message_id


def command_message(command_id, name, xml, device_name="SlicerClient"):
    """A COMMAND (OpenIGTLink command.md) as Slicer's OpenIGTLinkIF / Plus Remote send it."""
    text = xml.encode()
    content = struct.pack("> I 128s H I", command_id, name.encode(), 3, len(text)) + text
    return pack_raw("COMMAND", device_name, content, header_version=2, message_id=command_id)


def old_command_message(uid, xml, header_version=2):
    """The older PLUS form: a STRING named CMD_<uid> holding the command XML."""
    text = xml.encode()
    return pack_raw("STRING", f"CMD_{uid}", struct.pack("> H H", 3, len(text)) + text, header_version=header_version)


def parse_rts_command(message):
    """A raw RTS_COMMAND tuple from StreamReader.next -> dict."""
    kind, header, body = message
    assert kind == "RTS_COMMAND"
    content, metadata, message_id = split_body(header, body)
    command_id, name, _, length = struct.unpack("> I 128s H I", content[:138])
    return {"device": header["device_name"], "id": command_id, "name": name.rstrip(b"\0").decode(),
            "xml": content[138:138 + length].decode(), "metadata": metadata, "message_id": message_id,
            "version": header["header_version"], "timestamp": header["timestamp"]}


def next_matching(reader, predicate, timeout=10.0):
    """The first message for which predicate(message) is true, or None."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = reader.next(max(0.05, deadline - time.time()))
        if m is None:
            if reader.closed:
                return None
            continue
        if predicate(m):
            return m
    return None


def is_type(kind, device=None):
    def check(m):
        t = m[0] if isinstance(m, tuple) else m._message_type
        d = m[1]["device_name"] if isinstance(m, tuple) else m.device_name
        return t == kind and (device is None or d == device)
    return check


def ask(client, command_id, name, xml):
    """Sends a COMMAND and returns its RTS_COMMAND reply, parsed."""
    client.send_raw(command_message(command_id, name, xml))
    reply = next_matching(client, lambda m: isinstance(m, tuple) and m[0] == "RTS_COMMAND"
                          and parse_rts_command(m)["id"] == command_id)
    assert reply is not None, f"no RTS_COMMAND for {name}"
    return parse_rts_command(reply)
