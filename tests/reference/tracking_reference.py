"""Tracking-metrics reference for ardet's cross-check (tests/tracking_cross_check.rs).

Reads ONE JSON file holding a list of cases and prints ONE JSON list, a result per case, in the
same order. A case is

    {"name": str, "iou_threshold": float,
     "sequences": [[{"gt": [[id, category, x0, y0, x1, y1], ...], "hyp": [...]}, ...], ...]}

(a sequence is a list of frames). Per case the script builds, in numpy, the similarity of every
gt/hyp pair of a frame with the rule of `ardet_eval::tracking`: IoU in continuous coordinates,
inter / (area_gt + area_hyp - inter), 0 when the categories differ or the boxes do not overlap
(zero-area boxes included). Then:

- py-motmetrics 1.4.0: one `MOTAccumulator` per sequence, `update(gt ids, hyp ids, D, frameid)`
  per frame with D = 1 - IoU and NaN where D > max_iou = 1 - iou_threshold (the convention of
  motmetrics' own `distances.iou_matrix(..., max_iou)`), the LAP solver pinned to scipy, and
  `metrics.create().compute_many(..., generate_overall=True)`: the 'OVERALL' row.
- TrackEval 1.3.0: `trackeval.metrics.HOTA().eval_sequence(data)` per sequence, with `data`
  built directly (ids remapped to 0..n-1 per sequence, sorted by id), then `combine_sequences`
  over all sequences, as TrackEval's Evaluator makes its COMBINED_SEQ row; the summary values
  are the means over the 19 alphas, as TrackEval's summary prints them.

Non-finite numbers (motmetrics' 0/0) are written as the strings "nan", "inf", "-inf" because
JSON has no such values.

Usage: python tracking_reference.py CASES.json
"""
import json
import math
import sys
import warnings

import numpy as np

# numpy 2 removed `np.asfarray`; motmetrics 1.4.0 still calls it in `distances.iou_matrix`.
# This script builds its distance matrices itself and never calls that function, but the shim
# keeps every motmetrics entry point importable and usable on the pinned numpy==2.2.6.
if not hasattr(np, "asfarray"):
    np.asfarray = lambda a, dtype=np.float64: np.asarray(a, dtype=dtype)

import motmetrics as mm  # noqa: E402
import trackeval  # noqa: E402

MOT_METRICS = [
    "num_frames",
    "mota",
    "motp",
    "idf1",
    "idp",
    "idr",
    "idtp",
    "idfp",
    "idfn",
    "precision",
    "recall",
    "num_switches",
    "num_fragmentations",
    "num_objects",
    "num_predictions",
    "num_matches",
    "num_detections",
    "num_false_positives",
    "num_misses",
    "num_unique_objects",
    "mostly_tracked",
    "partially_tracked",
    "mostly_lost",
    "num_transfer",
    "num_ascend",
    "num_migrate",
]

HOTA_ARRAYS = ["HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA", "OWTA",
               "HOTA_TP", "HOTA_FN", "HOTA_FP"]


def number(x):
    """A JSON-safe number: finite floats as they are, the others as strings."""
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def similarity(gt, hyp):
    """IoU of every gt/hyp pair, 0 across categories; gt rows, hyp columns."""
    sim = np.zeros((len(gt), len(hyp)), dtype=np.float64)
    if len(gt) == 0 or len(hyp) == 0:
        return sim
    g = np.array([b[2:6] for b in gt], dtype=np.float64)
    h = np.array([b[2:6] for b in hyp], dtype=np.float64)
    gc = np.array([b[1] for b in gt], dtype=np.int64)
    hc = np.array([b[1] for b in hyp], dtype=np.int64)
    ix = np.maximum(0.0, np.minimum(g[:, None, 2], h[None, :, 2]) - np.maximum(g[:, None, 0], h[None, :, 0]))
    iy = np.maximum(0.0, np.minimum(g[:, None, 3], h[None, :, 3]) - np.maximum(g[:, None, 1], h[None, :, 1]))
    inter = ix * iy
    area_g = (g[:, 2] - g[:, 0]) * (g[:, 3] - g[:, 1])
    area_h = (h[:, 2] - h[:, 0]) * (h[:, 3] - h[:, 1])
    union = (area_g[:, None] + area_h[None, :]) - inter
    ok = (inter > 0) & (gc[:, None] == hc[None, :])
    sim[ok] = inter[ok] / union[ok]
    return sim


def clear_and_identity(sequences, sims, iou_threshold):
    """motmetrics' OVERALL row over one accumulator per sequence."""
    max_iou = 1.0 - iou_threshold
    accs = []
    for frames, seq_sims in zip(sequences, sims):
        acc = mm.MOTAccumulator(auto_id=False)
        for t, (frame, sim) in enumerate(zip(frames, seq_sims)):
            dist = 1.0 - sim
            dist = np.where(dist > max_iou, np.nan, dist)
            acc.update([b[0] for b in frame["gt"]], [b[0] for b in frame["hyp"]], dist, frameid=t)
        accs.append(acc)
    mh = mm.metrics.create()
    with mm.lap.set_default_solver("scipy"):
        summary = mh.compute_many(accs, metrics=MOT_METRICS, names=[f"seq{i}" for i in range(len(accs))],
                                  generate_overall=True)
    row = summary.loc["OVERALL"]
    return {k: number(row[k]) for k in MOT_METRICS}


def hota(sequences, sims):
    """TrackEval's HOTA, per sequence then combined."""
    metric = trackeval.metrics.HOTA()
    per_seq = {}
    for s, (frames, seq_sims) in enumerate(zip(sequences, sims)):
        gt_map = {i: k for k, i in enumerate(sorted({b[0] for f in frames for b in f["gt"]}))}
        tr_map = {i: k for k, i in enumerate(sorted({b[0] for f in frames for b in f["hyp"]}))}
        data = {
            "num_timesteps": len(frames),
            "gt_ids": [np.array([gt_map[b[0]] for b in f["gt"]], dtype=int) for f in frames],
            "tracker_ids": [np.array([tr_map[b[0]] for b in f["hyp"]], dtype=int) for f in frames],
            "similarity_scores": seq_sims,
            "num_gt_dets": sum(len(f["gt"]) for f in frames),
            "num_tracker_dets": sum(len(f["hyp"]) for f in frames),
            "num_gt_ids": len(gt_map),
            "num_tracker_ids": len(tr_map),
        }
        per_seq[f"seq{s}"] = metric.eval_sequence(data)
    res = metric.combine_sequences(per_seq)
    out = {k: [number(x) for x in np.asarray(res[k], dtype=np.float64)] for k in HOTA_ARRAYS}
    for k in ["HOTA", "DetA", "AssA", "LocA", "DetRe", "DetPr", "AssRe", "AssPr", "OWTA"]:
        out[k + "_mean"] = number(np.mean(res[k]))
    for k in ["HOTA(0)", "LocA(0)", "HOTALocA(0)"]:
        out[k] = number(res[k])
    out["alphas"] = [float(a) for a in metric.array_labels]
    return out


def main():
    with open(sys.argv[1]) as f:
        cases = json.load(f)
    results = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for case in cases:
            sequences = case["sequences"]
            sims = [[similarity(f["gt"], f["hyp"]) for f in frames] for frames in sequences]
            results.append({
                "name": case["name"],
                "mot": clear_and_identity(sequences, sims, case["iou_threshold"]),
                "hota": hota(sequences, sims),
            })
    json.dump(results, sys.stdout)


if __name__ == "__main__":
    main()
