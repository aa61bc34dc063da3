#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz harnesses (Testing/Fuzz/corpus/<harness>/) from the real files in
Resources/ and from small files in each documented format (docs/interfaces.md). OpenIGTLink seeds are
packed by pyigtl (the client of Slicer's world) where it knows the type, otherwise by the same header
rules with pyigtl's CRC-64. Deterministic: rerunning rewrites the same bytes.

    .venv/bin/python Testing/Fuzz/make_seeds.py
"""
import json
import pathlib
import shutil
import struct
import zlib

import numpy as np
import pyigtl
from pyigtl.messages import CRC64

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
RES = ROOT / "Resources"
CORPUS = HERE / "corpus"


def put(harness, name, data):
    folder = CORPUS / harness
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data if isinstance(data, bytes) else data.encode())


# ---- rigs ---------------------------------------------------------------------------------------
def rig_seeds():
    yml = (RES / "Rigs" / "paper_rig.yml").read_text()
    put("fuzz_rig_yaml", "paper_rig.yml", yml)
    put("fuzz_rig_yaml", "with_optional.yml", yml + "rms_reprojection: 0.21\ncamera_serials: [ \"L123\", \"R456\" ]\n")
    put("fuzz_rig_yaml", "d8.yml", yml.replace("cols: 5\n   dt: d\n   data: [ -0.094, 0.34, -5.412e-4, -0.007, -0.05 ]",
                                                  "cols: 8\n   dt: d\n   data: [ -0.094, 0.34, -5.412e-4, -0.007, -0.05, 0, 0, 0.01 ]"))
    k = [[1751.783, 0.3731, 641.047], [0, 1749.971, 495.806], [0, 0, 1]]
    r = [[0.998294634886, 0.013311936434, 0.056838493175],
         [-0.015719916007, 0.998988438694, 0.042130554188],
         [-0.056220158296, -0.042952202549, 0.997494061184]]
    t = [-429.069894635687, 1.88064225211, 21.651711642261]
    nested = {"image_width": 1280, "image_height": 1024, "K1": k, "K2": k,
              "D1": [-0.094, 0.34, -5.412e-4, -0.007, -0.05], "D2": [-0.054, 1.197, -7.05e-4, -7.7e-4, -10.305],
              "R": r, "T": t, "rms_reprojection": 0.2, "calibrated_at": "2022-01-01", "camera_serials": ["L", "R"]}
    put("fuzz_rig_json", "nested.json", json.dumps(nested, indent=1))
    flat = dict(nested, K1=sum(k, []), R=sum(r, []))
    put("fuzz_rig_json", "flat.json", json.dumps(flat))
    opencv = dict(nested, K2={"rows": 3, "cols": 3, "dt": "d", "data": sum(k, [])},
                  T={"rows": 3, "cols": 1, "data": t})
    put("fuzz_rig_json", "opencv_objects.json", json.dumps(opencv))


# ---- tools, scenes, serve config ----------------------------------------------------------------
def json_file_seeds():
    for f in sorted((RES / "Tools").glob("*.json")):
        put("fuzz_tool_definition", f.name, f.read_bytes())
    put("fuzz_tool_definition", "min_visible.json", json.dumps(
        {"name": "Probe", "markers": [[0, 0, 0], [50, 0, 0], [0, 60, 0], [30, 30, 40]], "min_visible_markers": 3}))
    for f in sorted((RES / "Scenes").glob("*.json")):
        put("fuzz_scene", f.name, f.read_bytes())
    configs = {
        "simulate.json": {"simulate": True, "rate": 210, "port": 0, "host": "127.0.0.1", "json": True},
        "input.json": {"input": "seq", "rig": "rig.yml", "tools": ["tools/ToolA.json", "tools"], "loop": True,
                       "exit_at_end": False, "rate": 30, "reference": "ToolB"},
        "cameras.json": {"cameras": ["L", "R"], "detector": "paper", "recognizer": "paper", "pose_method": "rays",
                         "max_tip_error": 0.3, "marker_allowance": 0.1},
        "cameras_string.json": {"cameras": "L,R", "client_queue": 4, "keepalive": 1.0, "stale_after": 0.5,
                                "metrics_interval": 0, "wait_clients": 2, "max_frames": 100, "seed": 7,
                                "scene": "Scenes/default.json"},
    }
    for name, value in configs.items():
        put("fuzz_serve_config", name, json.dumps(value))


# ---- sequences ----------------------------------------------------------------------------------
def png(image):
    h, w = image.shape
    depth = 16 if image.dtype == np.uint16 else 8
    raw = b"".join(b"\0" + row.astype(">u2" if depth == 16 else "u1").tobytes() for row in image)
    chunk = lambda tag, data: struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def tiff(image):
    """Baseline uncompressed little-endian grey TIFF (TIFF 6.0 section 4)."""
    h, w = image.shape
    bits = 16 if image.dtype == np.uint16 else 8
    pixels = image.astype("<u2" if bits == 16 else "u1").tobytes()
    entries = [(256, 3, 1, w), (257, 3, 1, h), (258, 3, 1, bits), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 8), (277, 3, 1, 1), (278, 3, 1, h), (279, 4, 1, len(pixels))]
    ifd_offset = 8 + len(pixels)
    ifd = struct.pack("<H", len(entries))
    for tag, typ, count, value in entries:
        ifd += struct.pack("<HHI", tag, typ, count) + (struct.pack("<HH", value, 0) if typ == 3 else struct.pack("<I", value))
    ifd += struct.pack("<I", 0)
    return b"II*\0" + struct.pack("<I", ifd_offset) + pixels + ifd


def marker_image(w, h, dtype, centres, radius=4.0):
    y, x = np.mgrid[0:h, 0:w]
    img = np.full((h, w), 12.0)
    for cx, cy in centres:
        img += 220.0 * np.clip(radius + 0.5 - np.hypot(x - cx, y - cy), 0, 1)
    if dtype == np.uint16:
        return (img * 256).clip(0, 65535).astype(np.uint16)
    return img.clip(0, 255).astype(np.uint8)


def sequence_seeds():
    centres = [(12, 10), (40, 30), (25, 36)]
    for dtype, tag in ((np.uint8, "8"), (np.uint16, "16")):
        image = marker_image(64, 48, dtype, centres)
        put("fuzz_sequence_images", f"png{tag}.bin", bytes([0]) + png(image))
        put("fuzz_sequence_images", f"tif{tag}.bin", bytes([1]) + tiff(image))
        put("fuzz_sequence_images", f"png{tag}_other_right.bin", bytes([2]) + png(image))
    put("fuzz_timestamps_csv", "header.csv", "name,left_timestamp_s,right_timestamp_s\n0000,0.0,0.0001\n"
        "0001,0.0333,0.0334\n0002,0.0667,0.0668\n")
    put("fuzz_timestamps_csv", "no_header_ext.csv", "0000.png, 1.5, 1.5\n\n0002.tif,2.5,2.5\r\n")
    frame = {"frame": "0007", "timestamp": 0.0333,
             "tools": [{"name": "ToolA", "visible": True,
                        "matrix": [[1, 0, 0, 10], [0, 1, 0, 20], [0, 0, 1, 1500], [0, 0, 0, 1]],
                        "tip": [10, 234.14, 1486.23], "fre": 0.05, "tip_error": 0.2,
                        "markers": [[10, 20, 1500], None, [33.57, 67.14, 1500]]},
                       {"name": "ToolB", "visible": False}],
             "stray_markers": [[1, 2, 3]]}
    put("fuzz_tracking_jsonl", "track.jsonl", json.dumps(frame) + "\n" + json.dumps(dict(frame, frame="0008")) + "\n")


# ---- pivot --------------------------------------------------------------------------------------
def pivot_seeds():
    rng = np.random.default_rng(3)
    tip, pivot = np.array([0, 214.14, -13.77]), np.array([215, 150, 1450])
    poses = []
    for _ in range(12):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = np.radians(rng.uniform(5, 30))
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r, pivot - r @ tip
        poses.append(m)
    text = lambda m: "\n".join(" ".join(f"{v:.9g}" for v in row) for row in m) + "\n"
    put("fuzz_pivot_input", "matrices.bin", bytes([0]) + "\f".join(text(m) for m in poses).encode())
    put("fuzz_pivot_input", "matrices_brackets.bin", bytes([0]) + "\f".join(
        "[" + "; ".join(", ".join(f"{v:.9g}" for v in row) for row in m) + "]" for m in poses[:10]).encode())
    csv = "# poses\nm00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33\n" + "".join(
        ",".join(f"{v:.9g}" for v in m.reshape(-1)) + "\n" for m in poses)
    put("fuzz_pivot_input", "poses.bin", bytes([1]) + csv.encode())
    lines = "".join(json.dumps({"frame": f"{i:04d}", "timestamp": i / 30, "tools": [
        {"name": "ToolA", "visible": i % 5 != 4, "matrix": m.tolist()}]}) + "\n" for i, m in enumerate(poses))
    put("fuzz_pivot_input", "track.bin", bytes([2]) + lines.encode())


# ---- OpenIGTLink ----------------------------------------------------------------------------------
def igtl_message(type_name, device, content, version=1, metadata=None, message_id=0, timestamp=0):
    body = content
    if version >= 2:
        meta = metadata or {}
        meta_header = struct.pack(">H", len(meta))
        meta_bytes = b""
        for key, value in meta.items():
            meta_header += struct.pack(">HHI", len(key), 3, len(value))
            meta_bytes += key.encode() + value.encode()
        body = struct.pack(">HHII", 12, len(meta_header), len(meta_bytes), message_id) + content + meta_header + meta_bytes
    header = struct.pack(">H12s20sQQQ", version, type_name.encode(), device.encode(), timestamp, len(body), CRC64(body))
    return header + body


def igtl_seeds():
    msgs = {}
    s = pyigtl.StringMessage("StartRecording", device_name="CMD_1")
    msgs["string_v1"] = s.pack()
    s2 = pyigtl.StringMessage("hello", device_name="Text")
    s2.header_version = 2
    s2.metadata = {"Priority": "1"}
    msgs["string_v2_metadata"] = s2.pack()
    t = pyigtl.TransformMessage(np.eye(4), device_name="StylusToTracker")
    msgs["transform_v1"] = t.pack()
    t.header_version = 2
    t.metadata = {"TransformStatus": "OK", "TransformValid": "1"}
    msgs["transform_v2"] = t.pack()
    msgs["stt_tdata"] = igtl_message("STT_TDATA", "NIRTracker", struct.pack(">i32s", 50, b"Tracker"))
    msgs["stt_tdata_v2"] = igtl_message("STT_TDATA", "NIRTracker", struct.pack(">i32s", 20, b""), 2, {"a": "b"}, 7)
    msgs["stp_tdata"] = igtl_message("STP_TDATA", "NIRTracker", b"")
    msgs["get_status"] = igtl_message("GET_STATUS", "NIRTracker", b"")
    msgs["get_status_v2"] = igtl_message("GET_STATUS", "", b"", 2)
    msgs["get_capabil"] = igtl_message("GET_CAPABIL", "", b"")
    msgs["status"] = igtl_message("STATUS", "Client", struct.pack(">HQ20s", 1, 0, b"") + b"ok\0")
    # OpenIGTLink v3 COMMAND (command id, name, encoding, length, text) as PLUS clients send it.
    command = b'<Command Name="StartRecording" OutputFilename="a.mha" />'
    msgs["command_v2"] = igtl_message("COMMAND", "CMD_2", struct.pack(">I128sHI", 2, b"StartRecording", 3, len(command)) + command,
                                      2, {"CommandId": "2"}, 2)
    msgs["tdata_v1"] = igtl_message("TDATA", "T", struct.pack(">20sB3x12f", b"ToolA", 1, *([1, 0, 0, 0, 1, 0, 0, 0, 1, 10, 20, 30])))
    # v3 proposal: header version 3 (the server answers v2 at most and refuses what it cannot read).
    msgs["string_v3"] = igtl_message("STRING", "Text", struct.pack(">HH", 3, 2) + b"hi", 3, {"k": "v"})
    for harness in ("fuzz_igtl_messages", "fuzz_serve_client"):
        for name, data in msgs.items():
            put(harness, name + ".bin", bytes([1]) + data)
        put(harness, "session.bin", bytes([1]) + msgs["string_v2_metadata"] + msgs["stt_tdata_v2"] +
            msgs["get_status_v2"] + msgs["stp_tdata"] + msgs["command_v2"])
        put(harness, "bad_crc.bin", bytes([0]) + msgs["get_status"][:-1] + b"x")


if __name__ == "__main__":
    if CORPUS.exists():
        shutil.rmtree(CORPUS)
    rig_seeds()
    json_file_seeds()
    sequence_seeds()
    pivot_seeds()
    igtl_seeds()
    for d in sorted(CORPUS.iterdir()):
        print(f"{d.name}: {len(list(d.iterdir()))} seeds")
