"""nirtrack view --snapshot: one tracked frame rendered offscreen (VTK under Xvfb) into a PNG. The PNG
is decoded here (zlib + PNG row filters, ISO/IEC 15948) and must be the requested size, not uniform,
and show more than the background."""
import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest


def decode_png(data: bytes) -> np.ndarray:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and interlace == 0 and colour in (0, 2, 6), header
    channels = {0: 1, 2: 3, 6: 4}[colour]
    raw = zlib.decompress(idat)
    stride = width * channels
    out = np.zeros((height, stride), np.int32)
    previous = np.zeros(stride, np.int32)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        row = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        if kind == 0:
            cur = row
        elif kind == 2:
            cur = (row + previous) % 256
        else:  # Sub, Average and Paeth depend on the reconstructed left neighbour
            cur = np.zeros(stride, np.int32)
            for x in range(stride):
                a = cur[x - channels] if x >= channels else 0
                b = previous[x]
                c = previous[x - channels] if x >= channels else 0
                if kind == 1:
                    p = a
                elif kind == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (row[x] + p) % 256
        out[y] = cur
        previous = cur
    return out.reshape(height, width, channels).astype(np.uint8)


@pytest.fixture(scope="module")
def xvfb():
    path = shutil.which("xvfb-run")
    if path is None:
        pytest.fail("xvfb-run is missing (scripts/install-deps.sh installs xvfb)")
    return path


def test_snapshot_of_the_simulated_scene(nirtrack, scratch, xvfb):
    out = scratch / "view.png"
    result = subprocess.run([xvfb, "-a", nirtrack, "view", "--snapshot", str(out), "--width", "320",
                             "--height", "240"], capture_output=True, text=True, timeout=180)
    assert result.returncode == 0, result.stderr
    assert "tools visible" in result.stdout
    image = decode_png(out.read_bytes())
    assert image.shape[:2] == (240, 320)
    rgb = image[:, :, :3].reshape(-1, 3)
    colours, counts = np.unique(rgb, axis=0, return_counts=True)
    assert len(colours) > 10, "the image is (nearly) uniform"
    background = colours[counts.argmax()]
    assert np.abs(background.astype(int) - [20, 23, 28]).max() <= 2  # the view's background colour
    assert counts.max() < 0.995 * len(rgb), "nothing but background was drawn"


def test_view_reports_a_bad_source_in_one_line(nirtrack, scratch, xvfb):
    result = subprocess.run([xvfb, "-a", nirtrack, "view", "--input", str(scratch / "missing"),
                             "--snapshot", str(scratch / "x.png")], capture_output=True, text=True, timeout=120)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "missing" in lines[0], result.stderr
