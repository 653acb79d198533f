"""The pipeline from Python: hand-computed geometry, detectors of every kind, the state file,
and a cross-check of every factor against `ardet replay` (the CLI's independent driver of the
scale test and the semantic map)."""

import json
import math

import numpy as np
import pytest

import ardet
from conftest import run_cli

K = ardet.Intrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
LEVEL = dict(gravity_in_camera=[0.0, 1.0, 0.0])


def chair_patch_frame():
    # A 5x5 patch of points, 0.2 m x 0.4 m, centred 2.5 m in front of a level camera.
    pts = [(-0.1 + 0.05 * (i % 5), -0.2 + 0.1 * (i // 5), 2.5) for i in range(25)]
    return ardet.Frame(K, np.eye(4), points=pts, **LEVEL)


def centred_chair():
    return [(320 - 60, 240 - 80, 320 + 60, 240 + 80, "chair", 0.7)]


def test_hand_computed_geometry_and_eq9():
    pipe = ardet.Pipeline()
    (d,) = pipe.run(chair_patch_frame(), centred_chair())
    # loc = component-wise median = (0, 0, 2.5); d = |loc - c| = 2.5.
    assert d.loc == pytest.approx((0.0, 0.0, 2.5), abs=1e-12)
    assert d.distance_m == pytest.approx(2.5, abs=1e-12)
    # Eq. 1: D = box side in pixels · d / f = 120 · 2.5 / 500 and 160 · 2.5 / 500.
    assert d.size_m == pytest.approx((0.6, 0.8), abs=1e-12)
    assert d.n_points == 25
    # Eq. 9, in this order of multiplication.
    assert d.p == d.p_scale * d.p_map * d.p_l
    assert (d.label, d.category_id, d.p_l) == ("chair", 62, 0.7)
    # A level camera: the upright view is the original one.
    assert d.bbox == d.bbox_original == (260.0, 160.0, 380.0, 320.0)
    assert pipe.modules == "ALL"
    assert pipe.n_superpoints > 0
    sp = pipe.superpoints()
    assert sp["loc"].shape == (pipe.n_superpoints, 3)
    assert set(sp["label"]) == {"chair"}
    assert list(sp["category_id"]) == [62] * pipe.n_superpoints


def test_switched_off_modules_contribute_one():
    pipe = ardet.Pipeline(orientation=False, scale_filter=False, semantic_map=False)
    (d,) = pipe.run(chair_patch_frame(), centred_chair())
    assert (d.p_scale, d.p_map, d.p) == (1.0, 1.0, 0.7)
    assert pipe.modules == "SSD"
    assert ardet.Pipeline(semantic_map=False).modules == "SF+OC+SSD"


def test_landscape_frame_is_rotated_upright():
    # Gravity along the camera's +x: the phone is held sideways.
    frame = ardet.Frame(K, np.eye(4), gravity_in_camera=[1.0, 0.0, 0.0],
                        image=np.zeros((480, 640, 3), np.uint8))
    pipe = ardet.Pipeline()
    view = pipe.upright(frame)
    assert abs(abs(view.roll_deg) - 90.0) < 1e-9
    assert (view.intrinsics.width, view.intrinsics.height) == (480, 640)
    assert pipe.upright_image(frame).shape == (640, 480, 3)


def test_bad_detections_are_refused_naming_the_entry():
    pipe = ardet.Pipeline()
    f = chair_patch_frame()
    with pytest.raises(ardet.InputError, match=r"detections\[0\]: score 1.5 is not in \[0, 1\]"):
        pipe.run(f, [(0, 0, 10, 10, "chair", 1.5)])
    with pytest.raises(ardet.InputError, match=r"detections\[1\]: .*unicorn"):
        pipe.run(f, [(0, 0, 10, 10, "chair", 0.5), (0, 0, 10, 10, "unicorn", 0.5)])
    with pytest.raises(ardet.InputError, match=r"detections\[0\]: .*out of order"):
        pipe.run(f, [(10, 0, 0, 10, "chair", 0.5)])
    with pytest.raises(ardet.InputError, match=r"detections: expected an \(N, 6\) array"):
        pipe.run(f, np.zeros((2, 5)))
    with pytest.raises(ardet.InputError, match=r"detections\[0\]: 999 is not a COCO category id"):
        pipe.run(f, np.array([[0, 0, 10, 10, 999, 0.5]]))
    # Nothing was half-applied: the map is still empty.
    assert pipe.n_superpoints == 0


class GridDetector:
    """A deterministic stand-in for a DNN: four boxes per frame, labels and scores drawn from
    a seeded generator; records what it was called with."""

    LABELS = ["chair", "couch", "tv", "dining table", "bed", "potted plant"]

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)
        self.calls = []

    def __call__(self, image, upright):
        w, h = upright.intrinsics.width, upright.intrinsics.height
        self.calls.append((None if image is None else image.shape, (w, h)))
        out = []
        for qx in range(2):
            for qy in range(2):
                x0 = qx * w / 2 + self.rng.uniform(0, w / 8)
                y0 = qy * h / 2 + self.rng.uniform(0, h / 8)
                x1 = x0 + self.rng.uniform(w / 6, w / 2.5)
                y1 = y0 + self.rng.uniform(h / 6, h / 2.5)
                label = self.LABELS[int(self.rng.integers(len(self.LABELS)))]
                out.append((x0, y0, x1, y1, label, float(self.rng.uniform(0.05, 0.95))))
        return out


@pytest.fixture(scope="module")
def session():
    return ardet.synth_session(seed=3, frames=40, images=True, width=320, height=240)


def run_all(pipe, frames, detector=None):
    out = []
    for f in frames:
        if detector is None:
            out.append(pipe.run(f))
        else:
            out.append(pipe.run(f, detector(None, pipe.upright(f))))
    return out


def factors(results):
    return [[(d.label, d.bbox, d.p_l, d.p_scale, d.p_map, d.p, d.loc) for d in r] for r in results]


def test_a_callable_detector_equals_supplied_detections(session):
    frames = session.frames
    called = GridDetector(1)
    a = run_all(ardet.Pipeline(called), frames)
    b = run_all(ardet.Pipeline(), frames, GridDetector(1))
    assert factors(a) == factors(b)
    # The callable saw each frame's image warped upright, in the upright view's size.
    assert len(called.calls) == len(frames)
    for shape, (w, h) in called.calls:
        assert shape == (h, w, 3)
    # Deterministic: a second run gives the same numbers.
    assert factors(run_all(ardet.Pipeline(GridDetector(1)), frames)) == factors(a)


def test_the_callable_sees_exactly_the_upright_image(session):
    frame = session[5]
    seen = []
    pipe = ardet.Pipeline(lambda image, upright: seen.append(image) or [])
    expected = pipe.upright_image(frame)
    pipe.run(frame)
    np.testing.assert_array_equal(seen[0], expected)


def test_a_detector_exception_propagates_as_itself(session):
    def broken(image, upright):
        raise ValueError("the network is on fire")

    pipe = ardet.Pipeline(broken)
    with pytest.raises(ValueError, match="the network is on fire"):
        pipe.run(session[0])
    with pytest.raises(ardet.InputError, match=r"detector\[0\]: expected \(x0, y0, x1, y1, label, score\)"):
        ardet.Pipeline(lambda i, u: [(1, 2, 3)]).run(session[0])
    with pytest.raises(ardet.InputError, match="this pipeline has its own detector"):
        ardet.Pipeline(GridDetector(0)).run(session[0], [])


def test_saved_state_continues_exactly(session, tmp_path):
    frames = session.frames
    whole = ardet.Pipeline(objects=True)
    expected = run_all(whole, frames, GridDetector(7))

    det = GridDetector(7)
    first = ardet.Pipeline(objects=True)
    got = run_all(first, frames[:20], det)
    state = tmp_path / "room.ardetmap"
    first.save_state(state)
    second = ardet.Pipeline(objects=True)
    second.load_state(state)
    got += run_all(second, frames[20:], det)
    assert factors(got) == factors(expected)
    assert [[d.object_id for d in r] for r in got] == [[d.object_id for d in r] for r in expected]
    assert second.objects() == whole.objects()
    assert any(d.object_id is not None for r in got for d in r)

    with pytest.raises(ardet.InputError, match="holds an object stage"):
        ardet.Pipeline().load_state(state)
    (tmp_path / "bad.ardetmap").write_bytes(state.read_bytes()[:100])
    with pytest.raises(ardet.ArdetError, match="bad.ardetmap"):
        ardet.Pipeline(objects=True).load_state(tmp_path / "bad.ardetmap")
    with pytest.raises(ardet.InputError, match="no semantic map"):
        ardet.Pipeline(semantic_map=False).save_state(tmp_path / "x")


def test_every_factor_matches_ardet_replay(session, ardet_bin, tmp_path):
    """The scale test and the map, driven by the CLI's replay from the geometry the Python
    pipeline measured: p_scale, p_map and p agree to the last bit."""
    pipe = ardet.Pipeline(orientation=True)
    results = run_all(pipe, session.frames, GridDetector(11))
    lines = []
    for frame, dets in zip(session.frames, results):
        centre = frame.world_from_camera[:3, 3].tolist()
        lines.append(json.dumps({
            "camera_center": centre,
            "detections": [{"label": d.label, "p": d.p_l,
                            "loc": None if d.loc is None else list(d.loc),
                            "size": None if d.size_m is None else list(d.size_m)} for d in dets],
        }))
    stream = tmp_path / "stream.jsonl"
    stream.write_text("\n".join(lines) + "\n")
    replayed = [json.loads(l) for l in run_cli(ardet_bin, "replay", str(stream)).splitlines()]
    ours = [d for dets in results for d in dets]
    assert len(replayed) == len(ours) > 100
    with_geometry = 0
    for r, d in zip(replayed, ours):
        assert (r["label"], r["p_l"]) == (d.label, d.p_l)
        assert (r["p_scale"], r["p_map"], r["p"]) == (d.p_scale, d.p_map, d.p)
        with_geometry += d.loc is not None
    # The check means something: most boxes held points, and the map moved scores.
    assert with_geometry > len(ours) // 2
    assert len({d.p_map for d in ours}) > 10


def test_objects_stage_reports_gravity_aligned_boxes(session):
    pipe = ardet.Pipeline(GridDetector(5), objects=True)
    run_all(pipe, session.frames)
    objs = pipe.objects()
    assert objs
    for o in objs:
        assert o["state"] in {"tentative", "confirmed", "lost"}
        assert all(s > 0 and math.isfinite(s) for s in o["size"])
        assert 0.0 <= o["score"] <= 1.0
        assert o["first_seen"] <= o["last_seen"]
    with pytest.raises(ardet.InputError, match="need objects=True"):
        ardet.Pipeline(rescore_objects=True)


def test_categories_are_coco_80():
    cats = ardet.categories()
    assert len(cats) == 80
    assert cats[0] == (1, "person") and (62, "chair") in cats and cats[-1] == (90, "toothbrush")


def test_a_detector_calling_back_into_its_pipeline_gets_an_error_not_a_deadlock(session):
    holder = {}

    def reentrant(image, upright):
        holder["pipe"].upright(session[0])
        return []

    holder["pipe"] = ardet.Pipeline(reentrant)
    with pytest.raises(ardet.ArdetError, match="the pipeline is busy"):
        holder["pipe"].run(session[0])
    # The pipeline is usable again afterwards.
    holder["pipe"] = ardet.Pipeline(lambda i, u: [])
    assert holder["pipe"].run(session[0]) == []


def test_other_python_threads_run_during_inference(session):
    import threading

    pipe = ardet.Pipeline(GridDetector(2))
    frames = session.frames
    errors = []

    def work():
        try:
            run_all(ardet.Pipeline(GridDetector(2)), frames)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    t = threading.Thread(target=work)
    t.start()
    run_all(pipe, frames)
    t.join()
    assert errors == []
