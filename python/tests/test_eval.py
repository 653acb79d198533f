"""COCO evaluation from Python, cross-checked against pycocotools 2.0.11 (pinned in .venv):
the same 12 stats to the last bit, the same printed summary, the same precision array, and the
same keys and values as `ardet eval --json`."""

import contextlib
import io
import json

import numpy as np
import pytest

import ardet
from conftest import run_cli


def random_case(seed, n_images=12, n_cats=4):
    """Ground truth with crowds and every area range, detections near and far from it."""
    rng = np.random.default_rng(seed)
    cats = [{"id": c, "name": f"c{c}"} for c in (1, 3, 62, 90)[:n_cats]]
    images, anns, dets = [], [], []
    for i in range(1, n_images + 1):
        images.append({"id": i, "width": 640, "height": 480})
        for _ in range(rng.integers(0, 8)):
            w, h = (float(v) for v in rng.choice([8.0, 40.0, 150.0]) * rng.uniform(0.5, 1.5, 2))
            x, y = float(rng.uniform(0, 600)), float(rng.uniform(0, 440))
            cat = int(rng.choice([c["id"] for c in cats]))
            anns.append({"id": len(anns) + 1, "image_id": i, "category_id": cat,
                         "bbox": [x, y, w, h], "area": w * h,
                         "iscrowd": int(rng.uniform() < 0.08)})
            if rng.uniform() < 0.8:
                jitter = rng.normal(0, 0.1 * min(w, h), 4)
                dets.append({"image_id": i, "category_id": cat if rng.uniform() < 0.85 else
                             int(rng.choice([c["id"] for c in cats])),
                             "bbox": [x + jitter[0], y + jitter[1], max(1.0, w + jitter[2]),
                                      max(1.0, h + jitter[3])],
                             "score": float(rng.uniform())})
        for _ in range(rng.integers(0, 4)):  # false positives
            dets.append({"image_id": i, "category_id": int(rng.choice([c["id"] for c in cats])),
                         "bbox": [float(v) for v in rng.uniform([0, 0, 5, 5], [600, 440, 200, 200])],
                         "score": float(rng.uniform())})
    return {"images": images, "annotations": anns, "categories": cats}, dets


def pycocotools_eval(gt_path, dt_path):
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO(str(gt_path))
        dt = gt.loadRes(str(dt_path))
        e = COCOeval(gt, dt, "bbox")
        e.evaluate()
        e.accumulate()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        e.summarize()
    return e, out.getvalue()


KEYS = ["AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100", "ARs", "ARm", "ARl"]


@pytest.mark.parametrize("seed", range(6))
def test_evaluate_is_bit_identical_to_pycocotools(seed, tmp_path):
    gt, dt = random_case(seed)
    gt_path, dt_path = tmp_path / "gt.json", tmp_path / "dt.json"
    gt_path.write_text(json.dumps(gt))
    dt_path.write_text(json.dumps(dt))
    reference, printed = pycocotools_eval(gt_path, dt_path)

    stats = ardet.evaluate(gt_path, dt_path)
    assert list(stats) == KEYS
    assert [stats[k] for k in KEYS] == [float(v) for v in reference.stats]
    # In-memory dicts give the same numbers.
    assert ardet.evaluate(gt, dt) == stats

    e = ardet.COCOeval(str(gt_path), str(dt_path), "bbox")
    e.evaluate()
    e.accumulate()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        e.summarize()
    assert out.getvalue() == printed
    np.testing.assert_array_equal(e.stats, reference.stats)
    np.testing.assert_array_equal(e.eval["precision"], reference.eval["precision"])
    np.testing.assert_array_equal(e.eval["recall"], reference.eval["recall"])


def test_keys_and_values_equal_ardet_eval_json(ardet_bin, tmp_path):
    gt, dt = random_case(99)
    gt_path, dt_path = tmp_path / "gt.json", tmp_path / "dt.json"
    gt_path.write_text(json.dumps(gt))
    dt_path.write_text(json.dumps(dt))
    cli = json.loads(run_cli(ardet_bin, "eval", "--gt", str(gt_path), "--dt", str(dt_path), "--json"))
    ours = ardet.evaluate(str(gt_path), str(dt_path))
    assert list(cli) == list(ours)
    assert cli == ours


def test_errors_name_the_file_and_field(tmp_path):
    gt, dt = random_case(0)
    gt_path = tmp_path / "gt.json"
    gt_path.write_text(json.dumps(gt))
    bad = tmp_path / "dt.json"
    bad.write_text(json.dumps([{"image_id": 1, "category_id": 1, "bbox": [0, 0, 1], "score": 0.5}]))
    with pytest.raises(ardet.ArdetError, match=r"dt\.json.*bbox"):
        ardet.evaluate(gt_path, bad)
    truncated = tmp_path / "trunc.json"
    truncated.write_text(json.dumps(gt)[:50])
    with pytest.raises(ardet.ArdetError, match="trunc.json"):
        ardet.evaluate(truncated, bad)
    with pytest.raises(ardet.ArdetError, match="missing.json"):
        ardet.evaluate(tmp_path / "missing.json", bad)
    e = ardet.COCOeval(gt_path, [])
    with pytest.raises(ardet.ArdetError, match="evaluate"):
        e.summarize()
    with pytest.raises(ardet.InputError, match="only \"bbox\""):
        ardet.COCOeval(gt_path, [], "segm")


def test_messages_equal_the_clis(ardet_bin, tmp_path):
    from conftest import cli_error

    gt, _ = random_case(1)
    gt_path = tmp_path / "gt.json"
    gt_path.write_text(json.dumps(gt))
    cases = {
        "bad bbox": json.dumps([{"image_id": 1, "category_id": 1, "bbox": [0, 0, 1], "score": 0.5}]),
        "unknown image": json.dumps([{"image_id": 999, "category_id": 1, "bbox": [0, 0, 1, 1], "score": 0.5}]),
        "not json": "[{",
    }
    for name, text in cases.items():
        dt = tmp_path / f"{name.replace(' ', '_')}.json"
        dt.write_text(text)
        with pytest.raises(ardet.ArdetError) as e:
            ardet.evaluate(gt_path, dt)
        assert str(e.value) == cli_error(ardet_bin, "eval", "--gt", str(gt_path), "--dt", str(dt)), name
