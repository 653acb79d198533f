"""ardet: makes any off-the-shelf 2D object detector better inside a mobile AR session.

An AR framework (ARCore, ARKit, any VIO) knows the camera pose, the gravity direction, the
intrinsics and a sparse cloud of metric 3D points. ardet uses them to (1) rotate each frame
upright before the detector sees it, (2) reject detections whose metric size is implausible
for their class, and (3) keep an online 3D semantic map whose multi-view evidence re-scores
every new detection (Li et al., "Object Detection in the Context of Mobile Augmented
Reality", ISMAR 2020).

This package is the Rust library compiled as a CPython extension (PyO3, abi3). numpy arrays
in, numpy arrays out:

- ``Intrinsics``, ``Frame`` (``Frame.from_arcore``, ``Frame.from_arkit``): one camera frame.
- ``Pipeline``: the paper's stages, each switchable, over any detector (a Python callable,
  an ``OnnxDetector``, or detections passed per frame), optionally with the object stage.
- ``evaluate`` / ``COCOeval``: COCO bbox evaluation, bit-identical to pycocotools.
- ``synth``, ``synth_session``, ``read_session``: deterministic synthetic AR sessions and
  recorded ones; ``ablation``: the paper's Tables 1 and 2.

Conventions: metres, seconds, radians (degrees only in names ending ``_deg``); the OpenCV
camera frame (x right, y down, z forward); COCO category ids and names.

Errors raise ``ArdetError`` (``InputError`` for invalid input) with the message the ``ardet``
command line prints for the same failure.
"""

from ._ardet import (
    ArdetError,
    COCOeval,
    Detection,
    Frame,
    InputError,
    Intrinsics,
    OnnxDetector,
    Pipeline,
    Session,
    UprightView,
    __version__,
    ablation,
    categories,
    evaluate,
    read_session,
    synth,
    synth_session,
)

__all__ = [
    "ArdetError",
    "COCOeval",
    "Detection",
    "Frame",
    "InputError",
    "Intrinsics",
    "OnnxDetector",
    "Pipeline",
    "Session",
    "UprightView",
    "__version__",
    "ablation",
    "categories",
    "evaluate",
    "read_session",
    "synth",
    "synth_session",
]
