"""The everyday conversions against independent references: scipy's Rotation and Slerp,
pinocchio's exp6/log6, and values worked by hand (gimbal lock, angle π)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from frames import InvalidTransformError, TransformBuffer, interpolate, rot_z, transform, translation
from frames.rotations import (
    euler_to_matrix,
    exp_se3,
    exp_so3,
    log_se3,
    log_so3,
    matrix_to_euler,
    matrix_to_pq,
    pq_to_matrix,
)

SEQS = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
ALL = SEQS + [s.upper() for s in SEQS]


def test_there_are_scipys_24_sequences():
    assert len(ALL) == 24


@pytest.mark.parametrize("seq", ALL)
def test_euler_against_scipy(seq):
    rng = np.random.default_rng(abs(hash(seq)) % 2**32)
    ang = rng.uniform(-np.pi, np.pi, (2000, 3))
    R = euler_to_matrix(ang, seq)
    np.testing.assert_allclose(R, Rotation.from_euler(seq, ang).as_matrix(), atol=1e-14)
    back = matrix_to_euler(R, seq)
    np.testing.assert_allclose(back, Rotation.from_matrix(R).as_euler(seq), atol=1e-12)
    np.testing.assert_allclose(euler_to_matrix(back, seq), R, atol=1e-14)


@pytest.mark.parametrize("seq", ["XYZ", "zyx", "ZYZ", "xzx"])
def test_gimbal_lock_by_hand(seq):
    proper = seq[0].lower() == seq[2].lower()
    b = 0.0 if proper else np.pi / 2  # the middle angle where the outer two share one axis
    R = euler_to_matrix([0.3, b, 0.5], seq)
    ang = matrix_to_euler(R, seq)
    assert ang[2] == 0.0  # the third angle as written is set to 0 (scipy's choice)
    with pytest.warns(UserWarning, match="Gimbal lock"):
        np.testing.assert_allclose(ang, Rotation.from_matrix(R).as_euler(seq), atol=1e-12)
    np.testing.assert_allclose(euler_to_matrix(ang, seq), R, atol=1e-14)  # the same rotation


def test_euler_refuses_bad_sequences_and_reflections():
    for bad in ("xyy", "xYz", "abc", "xy", 3):
        with pytest.raises(InvalidTransformError, match="Euler sequence"):
            euler_to_matrix([0, 0, 0], bad)
    with pytest.raises(InvalidTransformError, match="reflection"):
        matrix_to_euler(np.diag([1.0, 1.0, -1.0]), "xyz")


def test_exp_and_log_against_pinocchio():
    pin = pytest.importorskip("pinocchio", reason="pin is in the test extra")
    rng = np.random.default_rng(1)
    twists = rng.normal(size=(300, 6))
    twists[:20, 3:] *= 1e-7  # near the identity
    twists[20:40, 3:] = twists[20:40, 3:] / np.linalg.norm(twists[20:40, 3:], axis=1)[:, None] * (np.pi - 1e-9)
    T = exp_se3(twists)
    for k in range(len(twists)):
        ref = pin.exp6(pin.Motion(twists[k, :3], twists[k, 3:])).homogeneous
        np.testing.assert_allclose(T[k], ref, atol=1e-14)
    back = log_se3(T)
    for k in range(len(twists)):
        np.testing.assert_allclose(back[k], pin.log6(pin.SE3(T[k])).vector, atol=1e-9)
    np.testing.assert_allclose(exp_se3(back), T, atol=1e-13)  # log then exp returns the pose


def test_so3_pair_and_hand_values():
    np.testing.assert_allclose(exp_so3([0, 0, np.pi / 2]), rot_z(np.pi / 2)[:3, :3], atol=1e-16)
    np.testing.assert_allclose(log_so3(rot_z(np.pi)[:3, :3]), [0, 0, np.pi], atol=1e-15)
    # a pure translation: the twist is the translation itself; a quarter turn about z through (1, 0, 0)
    np.testing.assert_allclose(log_se3(translation([1, 2, 3])), [1, 2, 3, 0, 0, 0], atol=0)
    T = translation([1, 0, 0]) @ rot_z(np.pi / 2) @ translation([-1, 0, 0])
    v_expected = -np.cross([0, 0, np.pi / 2], [1, 0, 0])  # v = −ω × q for a point q on the axis
    np.testing.assert_allclose(log_se3(T), np.r_[v_expected, 0, 0, np.pi / 2], atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=6, max_size=6))
def test_exp_log_round_trip(x):
    x = np.array(x)
    if np.linalg.norm(x[3:]) >= np.pi - 1e-6:
        return  # the log takes the angle in [0, π]
    np.testing.assert_allclose(log_se3(exp_se3(x)), x, atol=1e-9)


def test_transform_and_pq():
    rng = np.random.default_rng(2)
    R = Rotation.random(50, random_state=rng)
    p = rng.normal(size=(50, 3))
    T = transform(R.as_matrix(), p)
    assert T.shape == (50, 4, 4) and np.all(T[:, 3] == [0, 0, 0, 1])
    np.testing.assert_array_equal(T[:, :3, 3], p)
    pq = np.c_[p, R.as_quat()]  # scipy's quaternions are (x, y, z, w) too
    np.testing.assert_allclose(pq_to_matrix(pq), T, atol=1e-15)
    back = matrix_to_pq(T)
    np.testing.assert_allclose(back[:, :3], p, atol=0)
    same = np.sign(back[:, 6:7]) == np.sign(pq[:, 6:7])
    np.testing.assert_allclose(np.where(same, back[:, 3:], -back[:, 3:]), pq[:, 3:], atol=1e-15)
    np.testing.assert_array_equal(transform(p=[1, 2, 3]), translation([1, 2, 3]))  # R defaults to I
    assert transform(R.as_matrix()[0], p).shape == (50, 4, 4)  # broadcast
    with pytest.raises(InvalidTransformError, match="orthonormal"):
        transform(np.diag([1.0, 2.0, 1.0]))
    with pytest.raises(ValueError):
        translation([1, 0, 0]) @ np.eye(3)  # why transform exists: a 3x3 does not compose with a 4x4


def test_interpolate_is_lerp_and_slerp_and_the_buffers_rule():
    rng = np.random.default_rng(3)
    R = Rotation.random(2, random_state=rng)
    T0, T1 = transform(R[0].as_matrix(), [0, 0, 0]), transform(R[1].as_matrix(), [1, 2, 3])
    s = np.linspace(0, 1, 11)
    M = interpolate(T0, T1, s)
    np.testing.assert_allclose(M[:, :3, :3], Slerp([0, 1], R)(s).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(M[:, :3, 3], s[:, None] * [1, 2, 3], atol=1e-15)
    buf = TransformBuffer()
    buf.set_transform("a", "b", T0, 0.0)
    buf.set_transform("a", "b", T1, 1.0)
    np.testing.assert_allclose(buf.lookup("a", "b", s), M, atol=1e-15)
    assert interpolate(T0, T1, 0.5).shape == (4, 4)
    with pytest.raises(InvalidTransformError, match="finite"):
        interpolate(T0, T1, np.nan)


def test_the_frames_page_example_runs():
    import pathlib
    import re

    page = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "frames.md").read_text()
    code = re.search(r"## Everyday conversions.*?```python\n(.*?)```", page, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "docs/frames.md", "exec"), ns)
    np.testing.assert_allclose(ns["r"].exp_se3(ns["twist"]), ns["T"], atol=1e-14)
