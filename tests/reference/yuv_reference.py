"""Reference YUV -> RGB conversions for tests/yuv_cross_check.rs.

usage: yuv_reference.py DIR

DIR/cases.json lists {"name", "format", "width", "height", "color"}; DIR/<name>.yuv holds the
frame, tightly packed (NV12 / NV21: Y then the interleaved chroma; I420: Y, U, V). Writes
DIR/<name>.rgb, width*height*3 bytes:
  - color "bt601_video" and the formats OpenCV has: cv2.cvtColor(COLOR_YUV2RGB_NV12 / _NV21 /
    _I420), OpenCV 4.13 (pinned in scripts/requirements.txt);
  - every other color: the standard's floating-point formulas (BT.601 Kr=0.299 Kb=0.114,
    BT.709 Kr=0.2126 Kb=0.0722; video range Y' = (Y-16)*255/219, C' = (C-128)*255/224; full
    range Y' = Y, C' = C-128), each chroma sample shared by its 2x2 block, rounded half up and
    clipped to 0..255.
"""
import json
import sys
from pathlib import Path

import cv2
import numpy as np

CODES = {
    "nv12": cv2.COLOR_YUV2RGB_NV12,
    "nv21": cv2.COLOR_YUV2RGB_NV21,
    "i420": cv2.COLOR_YUV2RGB_I420,
}
KR_KB = {"bt601": (0.299, 0.114), "bt709": (0.2126, 0.0722)}


def planes(raw, fmt, w, h):
    cw, ch = (w + 1) // 2, (h + 1) // 2
    y = raw[: w * h].reshape(h, w).astype(np.float64)
    rest = raw[w * h :]
    if fmt == "i420":
        u = rest[: cw * ch].reshape(ch, cw)
        v = rest[cw * ch : 2 * cw * ch].reshape(ch, cw)
    else:
        pairs = rest[: 2 * cw * ch].reshape(ch, cw, 2)
        first, second = pairs[..., 0], pairs[..., 1]
        u, v = (first, second) if fmt == "nv12" else (second, first)
    # Each chroma sample belongs to its 2x2 block of pixels.
    up = lambda c: np.repeat(np.repeat(c, 2, axis=0), 2, axis=1)[:h, :w].astype(np.float64)
    return y, up(u), up(v)


def float_reference(raw, fmt, w, h, color):
    matrix, rng = color.split("_")
    kr, kb = KR_KB[matrix]
    kg = 1.0 - kr - kb
    y, u, v = planes(raw, fmt, w, h)
    if rng == "video":
        y = np.maximum(y - 16.0, 0.0) * 255.0 / 219.0
        u, v = (u - 128.0) * 255.0 / 224.0, (v - 128.0) * 255.0 / 224.0
    else:
        u, v = u - 128.0, v - 128.0
    r = y + 2.0 * (1.0 - kr) * v
    g = y - 2.0 * kb * (1.0 - kb) / kg * u - 2.0 * kr * (1.0 - kr) / kg * v
    b = y + 2.0 * (1.0 - kb) * u
    rgb = np.stack([r, g, b], axis=-1)
    return np.clip(np.floor(rgb + 0.5), 0, 255).astype(np.uint8)


def main():
    root = Path(sys.argv[1])
    for case in json.loads((root / "cases.json").read_text()):
        name, fmt, w, h = case["name"], case["format"], case["width"], case["height"]
        raw = np.frombuffer((root / f"{name}.yuv").read_bytes(), dtype=np.uint8)
        if case["color"] == "bt601_video":
            if w % 2 or h % 2:
                raise SystemExit(f"{name}: OpenCV's 4:2:0 conversions need even sides")
            rows = raw[: w * h * 3 // 2].reshape(h * 3 // 2, w)
            rgb = cv2.cvtColor(rows, CODES[fmt])
        else:
            rgb = float_reference(raw, fmt, w, h, case["color"])
        (root / f"{name}.rgb").write_bytes(np.ascontiguousarray(rgb).tobytes())


if __name__ == "__main__":
    main()
