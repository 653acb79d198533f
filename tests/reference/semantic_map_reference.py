#!/usr/bin/env python3
"""Independent reference of `ardet replay` (spec §5.2's size test and §5.3's online
semantic map, paper §3.3 Alg. 1), written from the spec's text in plain Python (no numpy) so the
Rust implementation can be cross-checked against it (tests/replay_cross_check.rs).

    semantic_map_reference.py --scale-db DB.toml [FILE|-]

Input: JSON lines, one frame each:
    {"camera_center":[x,y,z], "detections":[{"label":"chair" or 62, "p":0.8,
     "loc":[x,y,z] or null, "size":[D_w,D_h] or null}]}
Output: one line per detection, in input order:
    {"frame":i,"det":j,"label":name,"p_l":...,"p_scale":...,"p_map":...,"p":...}

Conventions shared with the Rust side (the paper is silent on them): frames and detections count
from 0, blank lines are skipped, a detection has geometry only when both `loc` and `size` are
given, `p = p_scale * p_map * p_l`.
"""

import json
import math
import sys
import tomllib

K_S = 0.2
P_SCALE_PENALTY = 0.5
NO_GEOMETRY_P_MAP = 0.5

# The 80 COCO detection categories: official id -> name.
COCO = {
    1: "person", 2: "bicycle", 3: "car", 4: "motorcycle", 5: "airplane", 6: "bus",
    7: "train", 8: "truck", 9: "boat", 10: "traffic light", 11: "fire hydrant",
    13: "stop sign", 14: "parking meter", 15: "bench", 16: "bird", 17: "cat", 18: "dog",
    19: "horse", 20: "sheep", 21: "cow", 22: "elephant", 23: "bear", 24: "zebra",
    25: "giraffe", 27: "backpack", 28: "umbrella", 31: "handbag", 32: "tie",
    33: "suitcase", 34: "frisbee", 35: "skis", 36: "snowboard", 37: "sports ball",
    38: "kite", 39: "baseball bat", 40: "baseball glove", 41: "skateboard",
    42: "surfboard", 43: "tennis racket", 44: "bottle", 46: "wine glass", 47: "cup",
    48: "fork", 49: "knife", 50: "spoon", 51: "bowl", 52: "banana", 53: "apple",
    54: "sandwich", 55: "orange", 56: "broccoli", 57: "carrot", 58: "hot dog",
    59: "pizza", 60: "donut", 61: "cake", 62: "chair", 63: "couch", 64: "potted plant",
    65: "bed", 67: "dining table", 70: "toilet", 72: "tv", 73: "laptop", 74: "mouse",
    75: "remote", 76: "keyboard", 77: "cell phone", 78: "microwave", 79: "oven",
    80: "toaster", 81: "sink", 82: "refrigerator", 84: "book", 85: "clock", 86: "vase",
    87: "scissors", 88: "teddy bear", 89: "hair drier", 90: "toothbrush",
}
NAMES = set(COCO.values())
assert len(COCO) == 80 and len(NAMES) == 80


def label_name(label):
    if isinstance(label, bool):
        raise ValueError(f"bad label {label!r}")
    if isinstance(label, int):
        return COCO[label]
    if label in NAMES:
        return label
    raise ValueError(f"unknown label {label!r}")


def load_scale_db(path):
    """name -> (min_w, max_w, min_h, max_h)."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    db = {}
    for entry in doc["category"]:
        name = entry["name"] if "name" in entry else COCO[entry["id"]]
        (min_w, max_w), (min_h, max_h) = entry["width"], entry["height"]
        db[name] = (float(min_w), float(max_w), float(min_h), float(max_h))
    return db


def round_half_away_from_zero(x):
    a = abs(x)
    r = math.floor(a)
    if a - r >= 0.5:
        r += 1
    return int(-r if x < 0 else r)


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def norm(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def angle_deg(a, b):
    """Angle between two directions, via atan2(|a x b|, a . b)."""
    return math.degrees(math.atan2(norm(cross(a, b)), dot(a, b)))


class Superpoint:
    def __init__(self, loc, label, score, view, scale):
        self.loc = loc
        self.scores = {label: score}
        self.views = [view]
        self.scales = [scale]


class SemanticMap:
    def __init__(self, db):
        self.db = db
        self.superpoints = []

    def observe_frame(self, camera, detections):
        """detections: list of (name, p_l, loc or None). Returns p_map per detection."""
        p_map = [NO_GEOMETRY_P_MAP] * len(detections)
        with_geometry = [j for j, d in enumerate(detections) if d[2] is not None]
        # Descending p_l; Python's sort is stable, so ties keep input order.
        order = sorted(with_geometry, key=lambda j: -detections[j][1])
        for j in order:
            name, p_l, loc = detections[j]
            p_map[j] = self.observe_one(name, p_l, loc, camera)
        return p_map

    def observe_one(self, label, p_l, loc, c):
        min_w, max_w, min_h, max_h = self.db[label]
        min_scale = min(min_w, min_h)
        max_scale = max(max_w, max_h)
        # 1. v_in, s_in.
        offset = sub(loc, c)
        d = norm(offset)
        v_in = (offset[0] / d, offset[1] / d, offset[2] / d)
        s_in = round_half_away_from_zero(math.log2(d))
        # 2. S_in, on the state before this detection.
        before = [(sp, norm(sub(sp.loc, loc))) for sp in self.superpoints]
        s_in_set = [(sp, dist) for sp, dist in before if dist <= max_scale]
        # 3. v_diff, s_diff.
        if not s_in_set:
            v_diff, s_diff = 180.0, math.inf
        else:
            v_diff = min(angle_deg(v_in, v) for sp, _ in s_in_set for v in sp.views)
            s_diff = float(min(abs(s_in - s) for sp, _ in s_in_set for s in sp.scales))
        # 4. w_v, w_s, E_in.
        if v_diff < 45.0:
            w_v = 0.0
        elif v_diff <= 90.0:
            w_v = (v_diff - 45.0) / 45.0
        else:
            w_v = 1.0
        w_s = K_S * s_diff if s_diff < 1.0 / K_S else 1.0
        e_in = (w_v + w_s) / 2.0 * p_l
        # 5. Update every sp of S_in.
        for sp, dist in s_in_set:
            old = sp.scores.get(label, 0.0)
            sp.scores[label] = old + (e_in + 1.0 if dist <= min_scale else e_in)
            if v_diff >= 45.0:
                sp.views.append(v_in)
            if s_diff >= 1.0:
                sp.scales.append(s_in)
        # 6. New superpoint when none was within minScale before this detection.
        if not any(dist <= min_scale for _, dist in before):
            self.superpoints.append(Superpoint(loc, label, e_in, v_in, s_in))
        # 7. S_update after steps 5-6; E_l, E_o; p_map.
        s_update = [sp for sp in self.superpoints if norm(sub(sp.loc, loc)) <= min_scale]
        e_l = max([sp.scores.get(label, 0.0) for sp in s_update], default=0.0)
        e_o = max(
            [s for sp in s_update for l, s in sp.scores.items() if l != label], default=0.0
        )
        if e_l >= e_o:
            return 1.0 / (1.0 + math.exp(e_o - e_l))
        return 0.5


def p_scale(db, label, size):
    min_w, max_w, min_h, max_h = db[label]
    d_w, d_h = size
    if min_w <= d_w <= max_w and min_h <= d_h <= max_h:
        return 1.0
    return P_SCALE_PENALTY


def replay(lines, db, out):
    semantic_map = SemanticMap(db)
    frame = 0
    for line in lines:
        if not line.strip():
            continue
        doc = json.loads(line)
        camera = tuple(float(x) for x in doc["camera_center"])
        parsed = []
        for det in doc["detections"]:
            name = label_name(det["label"])
            if name not in db:
                raise ValueError(f"{name!r} is not in the scale database")
            p_l = float(det["p"])
            loc, size = det.get("loc"), det.get("size")
            if loc is not None and size is not None:
                loc = tuple(float(x) for x in loc)
                size = (float(size[0]), float(size[1]))
            else:
                loc, size = None, None
            parsed.append((name, p_l, loc, size))
        p_map = semantic_map.observe_frame(camera, [(n, p, loc) for n, p, loc, _ in parsed])
        for j, (name, p_l, loc, size) in enumerate(parsed):
            ps = p_scale(db, name, size) if loc is not None else 1.0
            out.write(json.dumps({
                "frame": frame, "det": j, "label": name, "p_l": p_l, "p_scale": ps,
                "p_map": p_map[j], "p": ps * p_map[j] * p_l,
            }) + "\n")
        frame += 1


def main(argv):
    args = argv[1:]
    if len(args) < 2 or args[0] != "--scale-db":
        sys.exit("usage: semantic_map_reference.py --scale-db DB.toml [FILE|-]")
    db = load_scale_db(args[1])
    source = args[2] if len(args) > 2 else "-"
    if source == "-":
        replay(sys.stdin, db, sys.stdout)
    else:
        with open(source) as f:
            replay(f, db, sys.stdout)


if __name__ == "__main__":
    main(sys.argv)
