"""A real network from Python: ardet's ONNX backend through the Pipeline on the real photos of
../shared/images, against the Python onnxruntime reference detections of ../shared/models
(matched as the models' README says: same class, IoU >= 0.9, score within 0.05)."""

import json

import numpy as np
import pytest
from PIL import Image

import ardet
from conftest import require

# The reference's score threshold per model (../shared/models/README.md).
MODELS = [("yolox_nano_416", 0.3), ("yolo11n_int8_320", 0.25)]


def iou(a, b):
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


@pytest.mark.parametrize("model, threshold", MODELS)
def test_onnx_detector_matches_the_onnxruntime_reference(model, threshold, shared):
    """Every reference detection is found, and nothing else scores above the reference's
    threshold + 0.05 (the rule of crates/detect/tests/real_models.rs, here through Python)."""
    reference = json.loads(require(shared / "models" / "reference_detections.json").read_text())[model]
    # Decode down to 0.05 below the reference's threshold, so a reference detection scoring a
    # little lower here still appears and is judged by the score tolerance.
    detector = ardet.OnnxDetector(require(shared / "models" / f"{model}.onnx"),
                                  score_threshold=threshold - 0.05)
    # The raw detector, as the reference ran it: no orientation, no scale filter, no map.
    pipe = ardet.Pipeline(detector, orientation=False, scale_filter=False, semantic_map=False)
    coco_names = {name for _, name in ardet.categories()}
    matched = total = extra = 0
    for image_name, expected in sorted(reference.items()):
        rgb = np.asarray(Image.open(require(shared / "images" / image_name)).convert("RGB"))
        h, w, _ = rgb.shape
        k = ardet.Intrinsics(w, w, w / 2, h / 2, w, h)
        frame = ardet.Frame(k, np.eye(4), gravity_in_camera=[0, 1, 0], image=rgb)
        got = pipe.run(frame)

        def same(d, e):
            return (d.label == e["class"] and iou(d.bbox, e["box_xyxy"]) >= 0.9
                    and abs(d.p_l - e["score"]) <= 0.05)

        for e in expected:
            assert e["class"] in coco_names
            total += 1
            matched += any(same(d, e) for d in got)
        extra += sum(1 for d in got if d.p_l > threshold + 0.05
                     and not any(same(d, e) for e in expected))
    assert total > 20
    assert matched == total, f"{matched} of {total} reference detections matched"
    assert extra == 0


def test_a_missing_model_is_an_error_naming_it(tmp_path):
    with pytest.raises(ardet.ArdetError, match="nope.onnx"):
        ardet.OnnxDetector(tmp_path / "nope.onnx")
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not a model")
    with pytest.raises(ardet.ArdetError, match="bad.onnx"):
        ardet.Pipeline(ardet.OnnxDetector(bad))
