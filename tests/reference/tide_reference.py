"""TIDE reference for ardet's cross-check (tests/tide_cross_check.rs): runs the pinned `tidecv`
(1.0.1, bbox mode, default thresholds) on a COCO ground-truth file and a COCO results file and
prints one JSON object: {"ap", "main": {short_name: dAP}, "special": {"FalsePos", "FalseNeg"},
"counts": {short_name: n}, "outcomes": [per detection, in file order: "TP", an error's short
name, "ignored" or null (not evaluated)]}.

tidecv imports OpenCV, matplotlib, pandas, seaborn and appdirs for its plots, its example
viewer and its data-set downloader; none of them takes part in the error computation (numpy
and pycocotools do), so they are replaced by empty stand-in modules here instead of being
installed, and the run is made with `TIDERun` directly (what `TIDE.evaluate` does, without
the plotter it constructs). The data are added with
tidecv's own `Data` API (crowd annotations as ignore regions), as its COCO loader does, minus
the segmentation masks that bbox mode does not read.

Usage: python tide_reference.py GT.json DT.json
"""
import json
import sys
import types


class _Stub(types.ModuleType):
    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return _Stub(name)

    def __call__(self, *args, **kwargs):
        return _Stub("call")

    def __setitem__(self, key, value):
        pass

    def __getitem__(self, key):
        return _Stub("item")


for name in ["cv2", "matplotlib", "matplotlib.pyplot", "matplotlib.lines", "pandas", "seaborn"]:
    sys.modules.setdefault(name, _Stub(name))
try:
    import appdirs  # noqa: F401
except ImportError:
    sys.modules["appdirs"] = _Stub("appdirs")

from tidecv import TIDE, Data  # noqa: E402
from tidecv.quantify import TIDERun  # noqa: E402
from tidecv.errors.main_errors import (  # noqa: E402
    BackgroundError, BoxError, ClassError, DuplicateError, MissedError, OtherError)


def main():
    gt_json = json.load(open(sys.argv[1]))
    dt_json = json.load(open(sys.argv[2]))
    gt = Data("gt", max_dets=100)
    for image in gt_json["images"]:
        gt.add_image(image["id"], image.get("file_name") or str(image["id"]))
    for cat in gt_json.get("categories", []):
        gt.add_class(cat["id"], cat["name"])
    for ann in gt_json["annotations"]:
        if ann.get("iscrowd", 0):
            gt.add_ignore_region(ann["image_id"], ann["category_id"], ann["bbox"], None)
        else:
            gt.add_ground_truth(ann["image_id"], ann["category_id"], ann["bbox"], None)
    dt = Data("dt")
    for det in dt_json:
        dt.add_detection(det["image_id"], det["category_id"], det["score"], det["bbox"], None)

    # What `TIDE().evaluate(gt, dt)` runs (the `TIDE` object only adds its plotter), and
    # what `get_main_errors` / `get_special_errors` report for the run.
    run = TIDERun(gt, dt, 0.5, 0.1, TIDE.BOX, gt.max_dets, True)
    main_errors = {e.short_name: v for e, v in run.fix_main_errors().items()}
    special = {e.short_name: v for e, v in run.fix_special_errors().items()}
    counts = {e.short_name: len(run.error_dict[e]) for e in TIDE._error_types}

    outcomes = [None] * len(dt_json)
    for pred in dt.annotations:
        if "used" in pred:
            if pred["used"] is True:
                outcomes[pred["_id"]] = "TP"
            elif pred["used"] is None:
                outcomes[pred["_id"]] = "ignored"
    for error in run.errors:
        if hasattr(error, "pred") and error.pred.get("used") is False:
            outcomes[error.pred["_id"]] = error.short_name
    print(json.dumps({
        "ap": run.ap,
        "main": main_errors,
        "special": {"FalsePos": special["FalsePos"], "FalseNeg": special["FalseNeg"]},
        "counts": counts,
        "outcomes": outcomes,
    }))


if __name__ == "__main__":
    main()
