#!/usr/bin/env python3
"""Reference COCO bbox evaluation for the cross-check test `coco_eval_cross_check`.

Usage: coco_eval.py GT1 DT1 [GT2 DT2 ...]

For each (ground truth, results) pair, runs pycocotools' COCOeval(gt, gt.loadRes(dt), 'bbox')
with default parameters (evaluate, accumulate, summarize) and prints one JSON line: the 12
`stats` as a list of floats (repr precision, so they round-trip). pycocotools' own progress
output goes to stderr.
"""
import contextlib
import json
import sys

from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        sys.exit("usage: coco_eval.py GT DT [GT DT ...]")
    for gt_path, dt_path in zip(argv[0::2], argv[1::2]):
        with contextlib.redirect_stdout(sys.stderr):
            gt = COCO(gt_path)
            dt = gt.loadRes(dt_path)
            ev = COCOeval(gt, dt, "bbox")
            ev.evaluate()
            ev.accumulate()
            ev.summarize()
        print(json.dumps([float(x) for x in ev.stats]), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
