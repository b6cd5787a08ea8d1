"""FK against UR's published DH tables, hand-worked values and an independent DH product."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from published import ALPHA, PUBLISHED, dh_std, reference_fk  # noqa: F401  (UR's table, multiplied by hand)

from frames import FrameTree
from frames.rotations import matrix_to_rotvec, pose_to_matrix
from kinematics import Prismatic, Revolute, Robot, ur
from kinematics.errors import JointValueError


def test_ur5e_zero_pose_published_value():
    T = ur.model("ur5e").fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-12)
    np.testing.assert_allclose(matrix_to_rotvec(T), [np.pi / 2, 0, 0], atol=1e-12)


@pytest.mark.parametrize("name", list(PUBLISHED))
def test_every_model_zero_pose_closed_form(name):
    d1, a2, a3, d4, d5, d6 = PUBLISHED[name]
    T = ur.model(name).fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [a2 + a3, -(d4 + d6), d1 - d5], atol=1e-12)


def test_hand_worked_ur5e_configurations():
    r = ur.model("ur5e")
    d1, a2, a3, d4, d5, d6 = PUBLISHED["ur5e"]
    # Upright arm: shoulder −π/2 turns the upper arm up; wrist 1 −π/2 adds another −π/2 about the
    # same (parallel) axis, so the d5 link that hung down at q = 0 now points up.
    T = r.fk([0, -np.pi / 2, 0, -np.pi / 2, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [0, -(d4 + d6), d1 - a2 - a3 + d5], atol=1e-12)
    # Base turned by π/2 rotates the zero-pose position about z.
    T = r.fk([np.pi / 2, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [d4 + d6, a2 + a3, d1 - d5], atol=1e-12)


@pytest.mark.parametrize("name", list(PUBLISHED))
def test_random_configurations_match_dh_product(name, rng):
    r = ur.model(name)
    q = rng.uniform(-2 * np.pi, 2 * np.pi, size=(50, 6))
    ref = np.stack([reference_fk(name, x) for x in q])
    np.testing.assert_allclose(r.fk(q), ref, atol=1e-13)
    np.testing.assert_allclose(r.fk(q[7]), ref[7], atol=1e-13)
    assert r.fk(q.reshape(5, 10, 6)).shape == (5, 10, 4, 4)


def test_frames_of_the_catalog():
    r = ur.model("ur5e")
    q = np.array([0.3, -1.0, 1.2, -0.4, 0.9, 2.0])
    # base_link is base turned by π about z.
    Tb = r.fk(q, frame="tool0", base="base_link")
    Rz = np.diag([-1.0, -1.0, 1.0, 1.0])
    np.testing.assert_allclose(Tb, Rz @ r.fk(q), atol=1e-14)
    # flange: tool0 = flange · rpy(π/2, 0, π/2); the flange's x is tool0's z (UR's ROS description).
    Tf = r.fk(q, frame="flange")
    np.testing.assert_allclose(Tf[:3, 0], r.fk(q)[:3, 2], atol=1e-14)
    np.testing.assert_allclose(Tf[:3, 3], r.fk(q)[:3, 3], atol=1e-14)
    np.testing.assert_allclose(r.fk(q, frame="link6"), r.fk(q), atol=1e-15)


def test_tcp_offset():
    off = [0.0, 0.0, 0.15, 0.0, 0.0, 0.0]
    r = ur.model("ur5e", tcp_offset=off)
    assert r.tool == "tcp"
    T0 = ur.model("ur5e").fk(np.zeros(6))
    np.testing.assert_allclose(r.fk(np.zeros(6)), T0 @ pose_to_matrix(off), atol=1e-15)


def test_joint_value_errors():
    r = ur.model("ur5e")
    with pytest.raises(JointValueError, match=r"shape \(5,\), expected \(\.\.\., 6\)"):
        r.fk(np.zeros(5))
    with pytest.raises(JointValueError, match="NaN"):
        r.fk([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(KeyError, match="ur5f"):
        ur.model("ur5f")
    assert r.within_limits(np.zeros(6)) and not r.within_limits([7, 0, 0, 0, 0, 0])
    # fk evaluates out-of-limit values as given: nothing is clipped.
    np.testing.assert_allclose(r.fk([7, 0, 0, 0, 0, 0]), reference_fk("ur5e", [7, 0, 0, 0, 0, 0]), atol=1e-13)


def test_modified_dh_against_hand_product(rng):
    rows = [(0.3, 0.0, 0.0, 0.1), (0.0, 0.2, np.pi / 2, -0.3), (0.1, 0.4, -np.pi / 2, 0.0)]
    r = Robot.from_dh(rows, modified=True)

    def T(al, a, th, d):  # Craig: Rx(α)·Tx(a)·Rz(θ)·Tz(d), written out
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        return np.array(
            [[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]]
        )

    for q in rng.uniform(-3, 3, size=(10, 3)):
        ref = np.eye(4)
        for (d, a, al, off), th in zip(rows, q):
            ref = ref @ T(al, a, th + off, d)
        np.testing.assert_allclose(r.fk(q), ref, atol=1e-14)


def test_branches_prismatic_and_mimic():
    # A gripper: a prismatic finger and a mimic finger moving opposite.
    t = FrameTree("base")
    t.add_frame("palm", "base", pose_to_matrix([0, 0, 0.1, 0, 0, 0]))
    t.add_frame("left", "palm", joint=Prismatic("finger", [0, 1, 0], limits=(0, 0.04)))
    t.add_frame("right", "palm", joint=Prismatic("finger_mimic", [0, 1, 0], mimic=("finger", -1.0, 0.0)))
    t.add_frame("spin", "palm", joint=Revolute("wrist", [0, 0, 1], point=[0.1, 0, 0]))
    r = Robot(t, "base", "left")
    assert r.joint_names == ["finger", "wrist"]
    q = np.array([[0.02, 0.0], [0.03, np.pi]])
    np.testing.assert_allclose(r.fk(q)[:, :3, 3], [[0, 0.02, 0.1], [0, 0.03, 0.1]], atol=1e-15)
    np.testing.assert_allclose(r.fk(q, frame="right")[:, :3, 3], [[0, -0.02, 0.1], [0, -0.03, 0.1]], atol=1e-15)
    # Rotation by π about the vertical line through x = 0.1 sends the origin to x = 0.2.
    np.testing.assert_allclose(r.fk(q, frame="spin")[1, :3, 3], [0.2, 0, 0.1], atol=1e-15)
    # Between two branches: left finger seen from the right finger.
    np.testing.assert_allclose(r.fk(q, frame="left", base="right")[:, :3, 3], [[0, 0.04, 0], [0, 0.06, 0]], atol=1e-15)
    # The same through the generic tree lookup.
    np.testing.assert_allclose(
        t.lookup("right", "left", joints={"finger": q[:, 0], "wrist": q[:, 1]}),
        r.fk(q, frame="left", base="right"),
        atol=1e-15,
    )


def test_large_batch_chunked(rng):
    r = ur.model("ur10e")
    q = rng.uniform(-3, 3, size=(20000, 6))
    T = r.fk(q)
    idx = rng.integers(0, 20000, size=20)
    np.testing.assert_allclose(T[idx], np.stack([reference_fk("ur10e", q[i]) for i in idx]), atol=1e-13)


@settings(max_examples=30)
@given(st.lists(st.floats(-7, 7, allow_nan=False), min_size=6, max_size=6))
def test_fk_against_dh_property(q):
    np.testing.assert_allclose(ur.model("ur3e").fk(q), reference_fk("ur3e", q), atol=1e-13)


def test_fk_all_matches_fk_per_frame(rng):
    r = ur.model("ur5e", tcp_offset=[0, 0, 0.1, 0, 0, 0])
    q = rng.uniform(-3, 3, size=(4, 6))
    allp = r.fk_all(q)
    assert set(allp) == set(r.tree.names)
    np.testing.assert_allclose(allp["tcp"], r.fk(q), atol=1e-15)
    np.testing.assert_allclose(allp["link3"][1], reference_fk_partial("ur5e", q[1], 3), atol=1e-13)
    np.testing.assert_allclose(allp["base_link"][:, :3, 3], 0, atol=1e-15)


def reference_fk_partial(name, q, k):
    d1, a2, a3, d4, d5, d6 = PUBLISHED[name]
    rows = [(d1, 0), (0, a2), (0, a3), (d4, 0), (d5, 0), (d6, 0)][:k]
    T = np.eye(4)
    for (d, a), al, th in zip(rows, ALPHA, q):
        T = T @ dh_std(d, a, al, th)
    return T


def test_tree_with_joints_saved_and_loaded(tmp_path, rng):
    r = ur.model("ur5e")
    t = FrameTree("base")
    t.add_frame(
        "a",
        "base",
        pose_to_matrix([0.1, 0, 0.2, 0, 0.3, 0]),
        joint=Revolute("j1", [0, 1, 1], [0.1, 0, 0], limits=(-1, 1)),
    )
    t.add_frame("b", "a", joint=Prismatic("j2", [1, 0, 0], limits=(0, 0.5)))
    t.add_frame("c", "a", joint=Prismatic("j3", [1, 0, 0], mimic=("j2", -2.0, 0.01)))
    r.tree.save(tmp_path / "ur.json")
    t.save(tmp_path / "t.json")
    back = FrameTree.load(tmp_path / "t.json")
    rb, rt = Robot(back, "base", "c"), Robot(t, "base", "c")
    q = rng.uniform(-1, 1, size=(20, 2))
    assert np.array_equal(rb.fk(q), rt.fk(q))  # bit-identical
    assert back.joint("a").limits == (-1.0, 1.0) and back.joint("c").mimic == ("j2", -2.0, 0.01)
    ur_back = Robot(FrameTree.load(tmp_path / "ur.json"), "base", "tool0")
    assert np.array_equal(ur_back.fk(q.repeat(3, 1)), r.fk(q.repeat(3, 1)))


def test_half_angle_cos_sin_within_a_few_ulp():
    from kinematics.trig import half_angle_cos_sin as _cos_sin

    v = np.concatenate(
        [
            np.random.default_rng(0).uniform(-100, 100, 200000),
            [0.0, 1e-300, -1e-12, np.pi, -np.pi, np.pi / 2, np.pi - 1e-9, 3 * np.pi, 2 * np.pi],
        ]
    )
    c, s = _cos_sin(v)
    assert np.abs(c - np.cos(v)).max() < 4.5e-16 and np.abs(s - np.sin(v)).max() < 4.5e-16
    assert np.all(c**2 + s**2 - 1 < 1e-15)


def test_editing_the_tree_recompiles_chains():
    r = ur.model("ur5e")
    before = r.fk(np.zeros(6))
    r.tree.set_pose("tool0", pose_to_matrix([0, 0, 0.1, 0, 0, 0]))  # e.g. a tool mounted later
    after = r.fk(np.zeros(6))
    np.testing.assert_allclose(after, before @ pose_to_matrix([0, 0, 0.1, 0, 0, 0]), atol=1e-15)


def test_joint_transforms_batched_against_hand_values():
    from kinematics import Fixed

    j = Revolute("j", [0, 0, 2], point=[1, 0, 0])
    T = j.transform(np.array([[0.0, np.pi / 2], [np.pi, -np.pi / 2]]))
    assert T.shape == (2, 2, 4, 4)
    # A quarter turn about the vertical line through (1, 0, 0) takes the origin to (1, -1, 0).
    np.testing.assert_allclose(T[0, 1] @ [0, 0, 0, 1], [1, -1, 0, 1], atol=1e-15)
    np.testing.assert_allclose(T[1, 0] @ [0, 0, 0, 1], [2, 0, 0, 1], atol=1e-15)
    P = Prismatic("p", [0, 3, 4]).transform([0.5, 1.0])
    np.testing.assert_allclose(P[:, :3, 3], [[0, 0.3, 0.4], [0, 0.6, 0.8]], atol=1e-15)
    np.testing.assert_array_equal(Fixed().transform(np.zeros(3)), np.broadcast_to(np.eye(4), (3, 4, 4)))
