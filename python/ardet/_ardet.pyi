"""Type stubs of the extension module ``ardet._ardet`` (re-exported by ``ardet``)."""

from os import PathLike
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_ArrayLike = npt.ArrayLike
_Box = Tuple[float, float, float, float]
#: One detection passed in: ``(x0, y0, x1, y1, label, score)``, label a COCO name or id.
_DetectionIn = Tuple[float, float, float, float, Union[str, int], float]
#: Detections passed in: such tuples, or an ``(N, 6)`` array
#: ``[x0, y0, x1, y1, category_id, score]``.
_Detections = Union[Iterable[_DetectionIn], npt.NDArray[np.floating[Any]]]

class ArdetError(Exception):
    """An error from ardet, with the message the ``ardet`` CLI prints for the same failure."""

class InputError(ArdetError):
    """Invalid input; the message names the argument and the field."""

class Intrinsics:
    """Pinhole intrinsics ``K`` (pixels) and the image size."""

    def __init__(self, fx: float, fy: float, cx: float, cy: float, width: int, height: int) -> None: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    def matrix(self) -> npt.NDArray[np.float64]:
        """``K`` as a 3x3 array."""

class Frame:
    """One camera frame: intrinsics, ``world_from_camera`` (OpenCV camera: x right, y down,
    z forward), gravity, sparse metric points in the world, optionally the RGB image and a
    metric depth map. Arrays are copied and validated (non-finite values, a non-rotation,
    zero gravity, an image of the wrong size raise ``InputError``)."""

    def __init__(
        self,
        intrinsics: Intrinsics,
        world_from_camera: _ArrayLike,
        *,
        gravity_in_world: Optional[_ArrayLike] = None,
        gravity_in_camera: Optional[_ArrayLike] = None,
        points: Optional[_ArrayLike] = None,
        image: Optional[npt.NDArray[np.uint8]] = None,
        depth: Optional[_ArrayLike] = None,
        depth_intrinsics: Optional[Intrinsics] = None,
        index: int = 0,
        timestamp_s: float = 0.0,
    ) -> None:
        """``world_from_camera``: a 4x4 rigid transform. Exactly one of ``gravity_in_world``
        and ``gravity_in_camera`` (a vector pointing down). ``points``: ``(N, 3)`` metres, or ``(N, 4)`` as ARCore's
        ``PointCloud`` gives them (the confidence column is dropped).
        ``image``: ``(height, width, 3)`` uint8 RGB of the intrinsics' size. ``depth``:
        ``(h, w)`` metres along the optical axis (0 = none), with ``depth_intrinsics`` when
        its size differs from the image's."""

    @staticmethod
    def from_arcore(
        intrinsics: Intrinsics,
        matrix: _ArrayLike,
        *,
        kind: Literal["pose", "view"] = "pose",
        gravity_in_world: Optional[_ArrayLike] = None,
        gravity_in_camera: Optional[_ArrayLike] = None,
        points: Optional[_ArrayLike] = None,
        image: Optional[npt.NDArray[np.uint8]] = None,
        depth: Optional[_ArrayLike] = None,
        depth_intrinsics: Optional[Intrinsics] = None,
        index: int = 0,
        timestamp_s: float = 0.0,
    ) -> "Frame":
        """From ARCore's ``Camera.getPose().toMatrix()`` (``kind="pose"``) or
        ``Camera.getViewMatrix()`` (``kind="view"``): 16 column-major values as the SDK hands
        them, or a 4x4 array as the matrix reads. Gravity defaults to world −y."""

    @staticmethod
    def from_arkit(
        intrinsics: Intrinsics,
        matrix: _ArrayLike,
        *,
        kind: Literal["pose", "view"] = "pose",
        gravity_in_world: Optional[_ArrayLike] = None,
        gravity_in_camera: Optional[_ArrayLike] = None,
        points: Optional[_ArrayLike] = None,
        image: Optional[npt.NDArray[np.uint8]] = None,
        depth: Optional[_ArrayLike] = None,
        depth_intrinsics: Optional[Intrinsics] = None,
        index: int = 0,
        timestamp_s: float = 0.0,
    ) -> "Frame":
        """From ARKit's ``ARCamera.transform`` (``kind="pose"``) or
        ``viewMatrix(for: .landscapeRight)`` (``kind="view"``). Gravity defaults to world −y."""

    @property
    def intrinsics(self) -> Intrinsics: ...
    @property
    def world_from_camera(self) -> npt.NDArray[np.float64]: ...
    @property
    def gravity_in_camera(self) -> npt.NDArray[np.float64]: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    @property
    def image(self) -> Optional[npt.NDArray[np.uint8]]: ...
    @property
    def depth(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def index(self) -> int: ...
    @property
    def timestamp_s(self) -> float: ...

class UprightView:
    """The upright virtual camera a frame is detected in (paper §3.1)."""

    @property
    def roll_rad(self) -> float: ...
    @property
    def roll_deg(self) -> float: ...
    @property
    def intrinsics(self) -> Intrinsics:
        """``K'`` and the canvas size."""
    @property
    def upright_from_original(self) -> npt.NDArray[np.float64]:
        """``A = K'·Rz(θ)·K⁻¹`` (3x3): original pixels → upright pixels."""
    @property
    def world_from_virtual(self) -> npt.NDArray[np.float64]: ...

class Detection:
    """One detection after every stage (Eq. 9: ``p = p_scale · p_map · p_l``)."""

    bbox: _Box
    """``(x0, y0, x1, y1)`` in the upright view's pixels."""
    bbox_original: _Box
    """The box in the original image (hull of the rotated corners)."""
    label: str
    category_id: int
    p: float
    p_l: float
    p_scale: float
    p_map: float
    loc: Optional[Tuple[float, float, float]]
    """``loc``: median of the points in the box, world frame, metres (None: too few points)."""
    distance_m: Optional[float]
    size_m: Optional[Tuple[float, float]]
    """``(D_w, D_h)`` of Eq. 1, metres."""
    n_points: Optional[int]
    object_id: Optional[int]
    """The persistent 3D object (``Pipeline(objects=True)``)."""
    def to_dict(self) -> dict[str, Any]: ...

#: A Python detector: called with the frame's image warped upright (``(h', w', 3)`` uint8, or
#: None when the frame has no image) and the upright view; returns detections in the upright
#: view's pixels.
PythonDetector = Callable[[Optional[npt.NDArray[np.uint8]], UprightView], _Detections]

class OnnxDetector:
    """An ONNX model (YOLOX, Ultralytics YOLOv5/v8/11, TF SSD layouts recognised from the
    outputs) run by ONNX Runtime 1.31, loaded from ``ORT_DYLIB_PATH`` or where pip installed
    ``onnxruntime``."""

    def __init__(self, model_path: _Path, *, score_threshold: Optional[float] = None) -> None: ...
    @property
    def model_path(self) -> Path: ...

class Pipeline:
    """The paper's pipeline: orientation correction, the scale filter, the online semantic
    map and the final score, each switchable, optionally followed by the object stage."""

    def __init__(
        self,
        detector: Union[None, PythonDetector, OnnxDetector, _Path] = None,
        *,
        orientation: bool = True,
        scale_filter: bool = True,
        semantic_map: bool = True,
        objects: bool = False,
        rescore_objects: bool = False,
        scale_db: Optional[_Path] = None,
        geometry: Literal["points", "depth"] = "points",
        max_superpoints: Optional[int] = None,
        max_objects: Optional[int] = None,
    ) -> None: ...
    def run(self, frame: Frame, detections: Optional[_Detections] = None) -> list[Detection]:
        """Every stage on one frame. With ``detector=None``, pass the frame's detections in
        the upright view's pixels (see ``upright``). An exception raised by a Python
        detector propagates as itself."""
    def upright(self, frame: Frame) -> UprightView:
        """The view the next ``run(frame)`` detects in; changes no state."""
    def upright_image(self, frame: Frame) -> npt.NDArray[np.uint8]:
        """The frame's image warped into that view."""
    def superpoints(self) -> dict[str, Any]:
        """Arrays ``id``, ``loc`` (N, 3), ``category_id``, ``score``, ``last_seen`` and the
        list ``label``."""
    def objects(self) -> list[dict[str, Any]]:
        """The object stage's objects (id, label, state, score, center, size, yaw, views,
        first_seen, last_seen)."""
    def save_state(self, path: _Path) -> None:
        """The map (and objects) to one file, atomically."""
    def load_state(self, path: _Path) -> None:
        """Replaces the map (and objects) with a saved state."""
    @property
    def n_superpoints(self) -> int: ...
    @property
    def modules(self) -> str:
        """The paper's row name, e.g. ``ALL`` or ``SF+OC+SSD``."""

def categories() -> list[Tuple[int, str]]:
    """The 80 COCO categories as ``(id, name)``."""

def evaluate(gt_json_path: Union[_Path, dict[str, Any]], dt_json_path: Union[_Path, Sequence[dict[str, Any]]]) -> dict[str, float]:
    """The 12 COCO bbox stats, keyed as ``ardet eval --json`` (``AP``, ``AP50``, ``AP75``,
    ``APs``, ``APm``, ``APl``, ``AR1``, ``AR10``, ``AR100``, ``ARs``, ``ARm``, ``ARl``)."""

class COCOeval:
    """pycocotools' ``COCOeval`` interface (bbox only)."""

    stats: Optional[npt.NDArray[np.float64]]
    def __init__(
        self,
        gt: Union[_Path, dict[str, Any]],
        dt: Union[_Path, Sequence[dict[str, Any]]],
        iou_type: Literal["bbox"] = "bbox",
    ) -> None: ...
    def evaluate(self) -> None: ...
    def accumulate(self) -> None: ...
    def summarize(self) -> None: ...
    @property
    def eval(self) -> dict[str, Any]:
        """``precision`` ``[T, R, K, A, M]``, ``recall`` ``[T, K, A, M]``, ``catIds``."""
    def summary(self) -> dict[str, float]: ...

class Session:
    """A session: intrinsics and frames."""

    @property
    def intrinsics(self) -> Intrinsics: ...
    @property
    def seed(self) -> Optional[int]: ...
    @property
    def dataset(self) -> Optional[str]: ...
    @property
    def path(self) -> Optional[Path]: ...
    @property
    def frames(self) -> list[Frame]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> Frame: ...
    def write(self, dir: _Path) -> None: ...

def read_session(path: _Path, *, images: bool = True) -> Session: ...
def synth_session(
    seed: int = 0,
    *,
    room: int = 0,
    frames: Union[None, int, Tuple[int, int]] = None,
    images: bool = False,
    width: int = 640,
    height: int = 480,
    depth: bool = False,
    assets: Optional[_Path] = None,
) -> Session: ...
def synth(
    out: _Path,
    *,
    rooms: int = 12,
    seed: int = 0,
    frames: Union[None, int, Tuple[int, int]] = None,
    images: bool = False,
    width: int = 640,
    height: int = 480,
    depth: bool = False,
    detections: bool = False,
    assets: Optional[_Path] = None,
    force: bool = False,
) -> list[Path]: ...
def ablation(
    out: _Path,
    *,
    sessions: int = 12,
    seed: int = 0,
    frames: Optional[int] = None,
    from_dir: Optional[_Path] = None,
    detector: str = "sim",
    force: bool = False,
    tide: bool = False,
    verbose: bool = False,
    progress: bool = False,
) -> dict[str, Any]:
    """``ardet ablation`` into ``out``; returns ``results.json``."""
