#!/usr/bin/env python3
"""Times COCO bbox evaluation of one synthetic 2,000-image set: pycocotools, faster-coco-eval
and `ardet eval`, on the same JSON files.

Usage:
  coco_speed.py write DIR [--images 2000] [--seed 7]    # writes DIR/gt.json, DIR/dt.json
  coco_speed.py time DIR [--ardet PATH] [--repeat 3]     # times every evaluator it can import

`time` runs in whichever interpreter starts it: pycocotools and faster_coco_eval are timed when
importable (faster-coco-eval is NOT a project dependency: install it into a throwaway venv for
this measurement only). Each figure is the best of --repeat runs of load + evaluate +
accumulate + summarize; "eval" excludes reading the two JSON files.
"""
import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import time

import numpy as np


def write(out_dir, n_images, seed):
    rng = np.random.default_rng(seed)
    cat_ids = [c for c in range(1, 91) if c not in (12, 26, 29, 30, 45, 66, 68, 69, 71, 83)]
    images, anns, dets = [], [], []
    ann_id = 1
    for img in range(1, n_images + 1):
        images.append({"id": img, "width": 640, "height": 480, "file_name": f"{img:06d}.png"})
        n_gt = int(rng.integers(0, 16))
        for _ in range(n_gt):
            cat = int(rng.choice(cat_ids))
            size = float(rng.choice([12.0, 48.0, 160.0]))
            w, h = (size * rng.uniform(0.5, 1.6, 2)).tolist()
            x, y = rng.uniform(0, 600), rng.uniform(0, 440)
            crowd = int(rng.random() < 0.03)
            anns.append({"id": ann_id, "image_id": img, "category_id": cat,
                         "bbox": [round(x, 2), round(y, 2), round(w, 2), round(h, 2)],
                         "area": round(w * h, 2), "iscrowd": crowd})
            ann_id += 1
            for _ in range(int(rng.integers(0, 3))):
                j = rng.uniform(-0.15, 0.15, 4)
                dets.append({"image_id": img, "category_id": cat,
                             "bbox": [round(x + j[0] * w, 2), round(y + j[1] * h, 2),
                                      round(w * (1 + j[2]), 2), round(h * (1 + j[3]), 2)],
                             "score": round(float(rng.random()), 3)})
        # false positives: a detector's long tail, > 100 on some images
        n_fp = int(rng.integers(20, 60)) if rng.random() > 0.05 else 150
        for _ in range(n_fp):
            size = float(rng.choice([12.0, 48.0, 160.0]))
            w, h = (size * rng.uniform(0.5, 1.6, 2)).tolist()
            dets.append({"image_id": img, "category_id": int(rng.choice(cat_ids)),
                         "bbox": [round(float(rng.uniform(0, 600)), 2),
                                  round(float(rng.uniform(0, 440)), 2),
                                  round(w, 2), round(h, 2)],
                         "score": round(float(rng.random()) * 0.6, 3)})
    cats = [{"id": c, "name": f"c{c}"} for c in cat_ids]
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "gt.json"), "w") as f:
        json.dump({"images": images, "annotations": anns, "categories": cats}, f)
    with open(os.path.join(out_dir, "dt.json"), "w") as f:
        json.dump(dets, f)
    print(f"{n_images} images, {len(anns)} GT, {len(dets)} detections -> {out_dir}")


def time_python(name, coco_cls, eval_cls, gt_path, dt_path, repeat):
    best_total, best_eval, stats = 1e9, 1e9, None
    for _ in range(repeat):
        with contextlib.redirect_stdout(io.StringIO()):
            t0 = time.perf_counter()
            gt = coco_cls(gt_path)
            with open(dt_path) as f:
                anns = json.load(f)
            t1 = time.perf_counter()
            dt = gt.loadRes(anns)
            ev = eval_cls(gt, dt, "bbox")
            ev.evaluate()
            ev.accumulate()
            ev.summarize()
            t2 = time.perf_counter()
        best_total, best_eval = min(best_total, t2 - t0), min(best_eval, t2 - t1)
        stats = [float(x) for x in ev.stats]
    print(f"{name:<18} total {best_total:8.3f} s   eval {best_eval:8.3f} s   AP {stats[0]:.6f}")
    return stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["write", "time"])
    ap.add_argument("dir")
    ap.add_argument("--images", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--ardet")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if a.mode == "write":
        write(a.dir, a.images, a.seed)
        return
    gt_path, dt_path = os.path.join(a.dir, "gt.json"), os.path.join(a.dir, "dt.json")
    results = {}
    try:
        from pycocotools.coco import COCO
        from pycocotools.cocoeval import COCOeval
        results["pycocotools"] = time_python("pycocotools", COCO, COCOeval, gt_path, dt_path, a.repeat)
    except ImportError:
        print("pycocotools not importable here", file=sys.stderr)
    try:
        from faster_coco_eval import COCO as FCOCO, COCOeval_faster
        results["faster-coco-eval"] = time_python("faster-coco-eval", FCOCO, COCOeval_faster,
                                                  gt_path, dt_path, a.repeat)
    except ImportError:
        print("faster_coco_eval not importable here", file=sys.stderr)
    if a.ardet:
        best = 1e9
        for _ in range(max(a.repeat, 5)):
            t0 = time.perf_counter()
            out = subprocess.run([a.ardet, "eval", "--gt", gt_path, "--dt", dt_path, "--json"],
                                 check=True, capture_output=True, text=True).stdout
            best = min(best, time.perf_counter() - t0)
        s = json.loads(out)
        results["ardet"] = [s[k] for k in ["AP", "AP50", "AP75", "APs", "APm", "APl",
                                           "AR1", "AR10", "AR100", "ARs", "ARm", "ARl"]]
        print(f"{'ardet eval (CLI)':<18} total {best:8.3f} s   (process start + JSON + eval)"
              f"   AP {results['ardet'][0]:.6f}")
    names = list(results)
    for n in names[1:]:
        diff = max(abs(x - y) for x, y in zip(results[names[0]], results[n]))
        print(f"max |{n} - {names[0]}| over the 12 numbers: {diff:.3g}")


if __name__ == "__main__":
    main()
