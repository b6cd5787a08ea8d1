"""Rotation conversions against scipy's Rotation, at 0, π and π − 1e-9, with round trips."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from frames import rotations as rot
from frames.errors import InvalidTransformError

finite = st.floats(-1, 1, allow_nan=False)
quat = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 1e-2)


def _rand_R(rng, n):
    return Rotation.random(n, random_state=int(rng.integers(1 << 31))).as_matrix()


def test_against_scipy_batched(rng):
    R = _rand_R(rng, 500)
    S = Rotation.from_matrix(R)
    np.testing.assert_allclose(rot.matrix_to_rotvec(R), S.as_rotvec(), atol=1e-12)
    q = S.as_quat()
    q *= np.sign(q[:, 3:])
    np.testing.assert_allclose(rot.matrix_to_quat(R), q, atol=1e-12)
    np.testing.assert_allclose(rot.rotvec_to_matrix(S.as_rotvec()), R, atol=1e-12)
    np.testing.assert_allclose(rot.quat_to_matrix(q), R, atol=1e-12)
    rpy = rot.matrix_to_rpy(R)
    np.testing.assert_allclose(rpy, S.as_euler("xyz")[:, :], atol=1e-10)  # extrinsic xyz == Rz Ry Rx
    np.testing.assert_allclose(rot.rpy_to_matrix(rpy), R, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 1e-12, 1e-7, 1e-4, 0.5, np.pi - 1e-9, np.pi])
def test_special_angles(theta, rng):
    for axis in (np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), rng.normal(size=3)):
        a = axis / np.linalg.norm(axis)
        R = Rotation.from_rotvec(a * theta).as_matrix()
        R_ours = rot.rotvec_to_matrix(a * theta)
        np.testing.assert_allclose(R_ours, R, atol=1e-15)
        v = rot.matrix_to_rotvec(R)
        assert np.all(np.isfinite(v))
        assert abs(np.linalg.norm(v) - theta) < 1e-12 * max(1, theta)
        # Compare as matrices: at π both ±axis spell the same rotation.
        np.testing.assert_allclose(rot.rotvec_to_matrix(v), R, atol=1e-14)
        if theta < np.pi:
            np.testing.assert_allclose(v, a * theta, atol=1e-9 if theta > 3 else 1e-15)


def test_identity_is_exact():
    assert rot.matrix_to_rotvec(np.eye(3)).tolist() == [0.0, 0.0, 0.0]
    assert rot.rotvec_to_matrix([0.0, 0.0, 0.0]).tolist() == np.eye(3).tolist()
    assert rot.matrix_to_quat(np.eye(3)).tolist() == [0.0, 0.0, 0.0, 1.0]


@given(quat)
def test_quat_round_trip(q):
    q = np.array(q) / np.linalg.norm(q)
    R = rot.quat_to_matrix(q)
    np.testing.assert_allclose(R, Rotation.from_quat(q).as_matrix(), atol=1e-12)
    q2 = rot.matrix_to_quat(R)
    assert np.allclose(q2, q, atol=1e-12) or np.allclose(q2, -q, atol=1e-12)


@given(st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 3))
def test_rotvec_round_trip(v):
    R = rot.rotvec_to_matrix(v)
    np.testing.assert_allclose(rot.rotvec_to_matrix(rot.matrix_to_rotvec(R)), R, atol=1e-12)
    np.testing.assert_allclose(rot.quat_to_matrix(rot.rotvec_to_quat(v)), R, atol=1e-12)


def test_rpy_gimbal_lock():
    for pitch in (np.pi / 2, -np.pi / 2):
        R = rot.rpy_to_matrix([0.3, pitch, -0.2])
        rpy = rot.matrix_to_rpy(R)
        assert rpy[0] == 0.0
        np.testing.assert_allclose(rot.rpy_to_matrix(rpy), R, atol=1e-12)


def test_ur_pose_vector_round_trip():
    pose = np.array([0.1, -0.2, 0.3, np.pi / 2, 0, 0])
    T = rot.pose_to_matrix(pose)
    # Rotation of π/2 about x turns y onto z (hand value).
    np.testing.assert_allclose(T[:3, 1], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rot.matrix_to_pose(T), pose, atol=1e-15)
    assert rot.pose_to_matrix(np.zeros((2, 3, 6))).shape == (2, 3, 4, 4)


def test_pose_error():
    a = rot.pose_to_matrix([0, 0, 0, 0, 0, np.pi])
    b = rot.pose_to_matrix([0.003, 0.004, 0, 0, 0, -np.pi])  # same rotation, other spelling
    dp, dr = rot.pose_error(a, b)
    assert abs(dp - 0.005) < 1e-15 and dr < 1e-15
    dp, dr = rot.pose_error(a, rot.pose_to_matrix([0, 0, 0, 0, 0, np.pi - 1e-9]))
    assert abs(dr - 1e-9) < 1e-15
    _, dr = rot.pose_error(np.eye(4), rot.pose_to_matrix([0, 1e-12, 0, 0, 0, 0]) @ np.eye(4))
    assert dr == 0.0


def test_reflection_is_an_error():
    M = np.diag([1.0, 1.0, -1.0])
    for f in (rot.matrix_to_rotvec, rot.matrix_to_quat, rot.matrix_to_rpy):
        with pytest.raises(InvalidTransformError, match="reflection"):
            f(M)
    with pytest.raises(InvalidTransformError, match="not a rotation"):
        rot.matrix_to_rotvec(np.diag([1.0, 2.0, 1.0]))
    with pytest.raises(InvalidTransformError, match="zero norm"):
        rot.quat_to_matrix([0, 0, 0, 0])


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31), st.floats(-5, 5))
def test_matrix_to_pose_of_one_matrix_matches_the_batched_path_and_scipy(seed, x):
    from frames.rotations import matrix_to_pose

    rng = np.random.default_rng(seed)
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    T[:3, 3] = [x, rng.normal(), rng.normal()]
    one = matrix_to_pose(T)  # the scalar latency path
    batched = matrix_to_pose(T[None])[0]
    np.testing.assert_allclose(one, batched, atol=1e-15)
    np.testing.assert_allclose(Rotation.from_rotvec(one[3:]).as_matrix(), T[:3, :3], atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-5, np.pi / 2, np.pi - 1e-9, np.pi])
@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
def test_matrix_to_pose_of_one_matrix_at_zero_and_pi(angle, axis):
    from frames.rotations import matrix_to_pose

    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.array(axis) / np.linalg.norm(axis) * angle).as_matrix()
    np.testing.assert_allclose(matrix_to_pose(T), matrix_to_pose(T[None])[0], atol=1e-15)
    bad = T.copy()
    bad[0, :3] *= -1  # a reflection: the general path's error, not a number
    with pytest.raises(InvalidTransformError, match="reflection"):
        matrix_to_pose(bad)
