"""frames.transforms: batching, inverses, apply, edge cases, against scipy and hand values."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from frames import transforms as tf
from frames.errors import InvalidTransformError

finite = st.floats(-100, 100, allow_nan=False)
angle = st.floats(-10, 10, allow_nan=False)
vec3 = st.tuples(finite, finite, finite)
direction = vec3.filter(lambda v: np.linalg.norm(v) > 1e-3)


@given(direction, angle)
def test_axis_angle_matches_scipy(axis, th):
    a = np.array(axis) / np.linalg.norm(axis)
    R = Rotation.from_rotvec(a * th).as_matrix()
    np.testing.assert_allclose(tf.axis_angle(axis, th)[:3, :3], R, atol=1e-12)


@given(direction, angle, vec3)
def test_axis_angle_fixes_the_line(axis, th, p):
    T = tf.axis_angle(axis, th, point=p)
    on_line = np.array(p) + 2.5 * np.array(axis)
    np.testing.assert_allclose(tf.apply(T, on_line), on_line, atol=1e-9 * (1 + np.abs(on_line).max()))


def test_batched_shapes(rng):
    ang = rng.uniform(-3, 3, size=(5, 7))
    assert tf.rot_x(ang).shape == (5, 7, 4, 4)
    axes = rng.normal(size=(5, 7, 3))
    T = tf.axis_angle(axes, ang, point=rng.normal(size=(7, 3)))
    assert T.shape == (5, 7, 4, 4)
    pts = rng.normal(size=(5, 7, 3))
    out = tf.apply(T, pts)
    ref = np.einsum("...ij,...j->...i", T[..., :3, :3], pts) + T[..., :3, 3]
    np.testing.assert_allclose(out, ref, atol=1e-12)
    assert tf.translation(rng.normal(size=(4, 3))).shape == (4, 4, 4)
    assert tf.scaling(2.0).shape == (4, 4)


@given(direction, angle, vec3)
def test_invert_rigid(axis, th, t):
    T = tf.translation(t) @ tf.axis_angle(axis, th)
    np.testing.assert_allclose(tf.invert(T) @ T, np.eye(4), atol=1e-10)


def test_invert_general_and_left_handed(rng):
    S = tf.scaling([2, 3, 0.5], fixed_point=[1, 2, 3])
    np.testing.assert_allclose(tf.invert(S) @ S, np.eye(4), atol=1e-14)
    M = np.diag([1.0, 1.0, -1.0, 1.0])
    M[:3, 3] = [1, 2, 3]
    np.testing.assert_allclose(tf.invert(M) @ M, np.eye(4), atol=1e-15)
    with pytest.raises(InvalidTransformError, match="singular"):
        tf.invert(np.zeros((4, 4)))


def test_apply_perspective_divide():
    P = np.eye(4)
    P[3, 2], P[3, 3] = 1.0, 0.0  # w = z: a pinhole projection onto z = 1
    np.testing.assert_allclose(tf.apply(P, [2.0, 4.0, 2.0]), [1.0, 2.0, 1.0])
    with pytest.raises(InvalidTransformError, match="infinity"):
        tf.apply(P, [1.0, 1.0, 0.0])


def test_apply_many_points_one_transform(rng):
    T = tf.translation([1, 2, 3]) @ tf.rot_z(0.5)
    pts = rng.normal(size=(1000, 3))
    ref = (T @ np.c_[pts, np.ones(1000)].T).T[:, :3]
    np.testing.assert_allclose(tf.apply(T, pts), ref, atol=1e-13)


@pytest.mark.parametrize(
    "bad, msg",
    [
        (([0, 0, 0], 1.0), "zero-length"),
        (([np.nan, 0, 1], 1.0), "NaN"),
        (([1, 0], 1.0), "shape"),
        (([1, 0, 0], np.inf), "NaN or infinity"),
    ],
)
def test_axis_angle_errors(bad, msg):
    with pytest.raises(InvalidTransformError, match=msg):
        tf.axis_angle(*bad)


def test_other_errors():
    with pytest.raises(InvalidTransformError, match="distinct"):
        tf.rotation_about_line([1, 1, 1], [1, 1, 1], 0.3)
    with pytest.raises(InvalidTransformError, match="not orthonormal"):
        tf.coordinate_change([0, 0, 0], [1, 0, 0], [1, 1e-3, 0], [0, 0, 1])
    with pytest.raises(InvalidTransformError, match="contain 0"):
        tf.scaling([1, 0, 1])
    with pytest.raises(InvalidTransformError, match=r"\(\.\.\., 4, 4\)"):
        tf.invert(np.eye(3))


def test_non_unit_axis_is_normalized():
    np.testing.assert_allclose(tf.axis_angle([0, 0, 5], 0.7), tf.rot_z(0.7), atol=1e-15)


def test_batched_entry_equals_single(rng):
    ang = rng.uniform(-3, 3, size=(5, 7))
    axes = rng.normal(size=(5, 7, 3))
    pts = rng.normal(size=(7, 3))
    T = tf.axis_angle(axes, ang, point=pts)
    np.testing.assert_allclose(T[2, 3], tf.axis_angle(axes[2, 3], ang[2, 3], point=pts[3]), atol=1e-15)
