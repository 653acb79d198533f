"""Frames: conventions (ARCore/ARKit matrices), validation, numpy in and out."""

import math

import numpy as np
import pytest

import ardet


def k():
    return ardet.Intrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)


def test_intrinsics_round_trip_and_matrix():
    K = k()
    assert (K.fx, K.fy, K.cx, K.cy, K.width, K.height) == (500.0, 500.0, 320.0, 240.0, 640, 480)
    np.testing.assert_array_equal(K.matrix(), [[500, 0, 320], [0, 500, 240], [0, 0, 1]])
    assert K == ardet.Intrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, 500.0, 320.0, 240.0, 640, 480), "intrinsics.fx must be > 0 (got 0)"),
        ((500.0, -1.0, 320.0, 240.0, 640, 480), "intrinsics.fy must be > 0 (got -1)"),
        ((500.0, 500.0, math.nan, 240.0, 640, 480), "intrinsics.cx is not finite (got NaN)"),
        ((500.0, 500.0, 320.0, 240.0, 0, 480), "intrinsics.width must be > 0 (got 0)"),
    ],
)
def test_bad_intrinsics_name_the_field(args, message):
    with pytest.raises(ardet.InputError) as e:
        ardet.Intrinsics(*args)
    assert str(e.value) == message
    assert isinstance(e.value, ardet.ArdetError)


def test_identity_arcore_pose_looks_along_minus_z():
    # ARCore's camera is OpenGL's (y up, looking along -z); ardet's is OpenCV's.
    f = ardet.Frame.from_arcore(k(), np.eye(4).reshape(-1))
    np.testing.assert_allclose(f.world_from_camera, np.diag([1.0, -1.0, -1.0, 1.0]), atol=1e-12)
    # Gravity defaults to world -y: seen from a level camera it points along +y (down).
    np.testing.assert_allclose(f.gravity_in_camera, [0.0, 1.0, 0.0], atol=1e-12)


def test_column_major_16_and_4x4_are_the_same_matrix():
    # A pose translated by (1, 2, 3): column-major puts the translation in elements 12..14.
    m = np.eye(4)
    m[:3, 3] = [1.0, 2.0, 3.0]
    a = ardet.Frame.from_arkit(k(), m)
    b = ardet.Frame.from_arkit(k(), m.T.reshape(-1))  # the SDK's float[16]
    np.testing.assert_array_equal(a.world_from_camera, b.world_from_camera)
    np.testing.assert_allclose(a.world_from_camera[:3, 3], [1.0, 2.0, 3.0])
    # The view matrix is the inverse of the pose.
    v = ardet.Frame.from_arkit(k(), np.linalg.inv(m), kind="view")
    np.testing.assert_allclose(v.world_from_camera, a.world_from_camera, atol=1e-12)


def test_float32_and_lists_are_accepted():
    pose = np.eye(4, dtype=np.float32)
    pts = [[0.0, 0.0, 2.0], [0.1, 0.0, 2.0]]
    f = ardet.Frame(k(), pose, gravity_in_camera=np.array([0, 1, 0], np.float32), points=pts)
    assert f.points.shape == (2, 3) and f.points.dtype == np.float64
    np.testing.assert_array_equal(f.points, pts)


def test_bad_frames_raise_input_errors_naming_the_field():
    pose = np.eye(4)
    g = dict(gravity_in_camera=[0, 1, 0])
    bad = pose.copy()
    bad[0, 0] = math.nan
    with pytest.raises(ardet.InputError, match="world_from_camera"):
        ardet.Frame(k(), bad, **g)
    scaled = pose * 2.0
    scaled[3, 3] = 1.0
    with pytest.raises(ardet.InputError, match="world_from_camera is not a rotation"):
        ardet.Frame(k(), scaled, **g)
    with pytest.raises(ardet.InputError, match="gravity_in_camera is a zero vector"):
        ardet.Frame(k(), pose, gravity_in_camera=[0, 0, 0])
    with pytest.raises(ardet.InputError, match="gravity: give gravity_in_world or gravity_in_camera"):
        ardet.Frame(k(), pose)
    with pytest.raises(ardet.InputError, match=r"points: expected shape \(N, 3\)"):
        ardet.Frame(k(), pose, points=np.zeros((4, 2)), **g)
    # ARCore's PointCloud: x, y, z, confidence; the confidence is dropped.
    cloud = ardet.Frame(k(), pose, points=[[0, 0, 1, 0.9], [1, 2, 3, 0.1]], **g)
    np.testing.assert_array_equal(cloud.points, [[0, 0, 1], [1, 2, 3]])
    with pytest.raises(ardet.InputError, match=r"points_in_world\[1\]\.z is not finite"):
        ardet.Frame(k(), pose, points=[[0, 0, 1], [0, 0, math.inf]], **g)
    with pytest.raises(ardet.InputError, match=r"image: expected an RGB array of shape"):
        ardet.Frame(k(), pose, image=np.zeros((10, 10, 3), np.uint8), **g)
    with pytest.raises(ardet.InputError, match="image: expected dtype uint8, got float32"):
        ardet.Frame(k(), pose, image=np.zeros((480, 640, 3), np.float32), **g)
    with pytest.raises(ardet.InputError, match="kind: expected"):
        ardet.Frame.from_arcore(k(), np.eye(4), kind="projection")
    with pytest.raises(ardet.InputError, match="expected 16 column-major values or a 4x4"):
        ardet.Frame.from_arcore(k(), np.eye(3))


def test_image_and_depth_round_trip():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    depth = rng.uniform(0.5, 4.0, (120, 160))
    kd = ardet.Intrinsics(125.0, 125.0, 80.0, 60.0, 160, 120)
    f = ardet.Frame(k(), np.eye(4), gravity_in_camera=[0, 1, 0], image=img, depth=depth,
                    depth_intrinsics=kd, index=7, timestamp_s=0.25)
    np.testing.assert_array_equal(f.image, img)
    np.testing.assert_allclose(f.depth, depth.astype(np.float32))
    assert (f.index, f.timestamp_s) == (7, 0.25)
    with pytest.raises(ardet.InputError, match="depth_intrinsics: required"):
        ardet.Frame(k(), np.eye(4), gravity_in_camera=[0, 1, 0], depth=depth)
