"""Masked (weighted) numerical IK: position only, and weights, on a UR5e and a 7-dof Panda arm;
checked against UR's published DH product (tests/support/published.py) and scipy's least squares."""

from __future__ import annotations

import numpy as np
import pytest
from published import reference_fk

from kinematics import KinematicsError, ur


def test_position_only_reaches_the_point_and_leaves_the_orientation_free():
    r = ur.model("ur5e")
    rng = np.random.default_rng(3)
    q_true = rng.uniform(-2.5, 2.5, size=(200, 6))
    T = r.fk(q_true)
    T_bad = T.copy()
    T_bad[:, :3, :3] = np.eye(3)  # an orientation the arm cannot take at most of these points
    res = r.ik(T_bad, mask=[1, 1, 1, 0, 0, 0])
    assert res.success.mean() >= 0.998
    p = np.array([reference_fk("ur5e", q)[:3, 3] for q in res.q[res.success]])  # UR's DH product, by hand
    np.testing.assert_allclose(p, T[res.success][:, :3, 3], atol=1e-9)
    assert np.median(res.rotation_error) > 0.1  # the true (unweighted) rotation error is reported


def test_weights_trade_position_against_rotation_at_a_stationary_point():
    from scipy.optimize import least_squares

    from frames.rotations import matrix_to_rotvec

    r = ur.model("ur5e")
    q0 = np.array([0.3, -1.2, 1.4, -0.8, 1.1, 0.2])
    target = r.fk(q0)
    target[:3, 3] = [1.3, 0.2, 0.3]  # out of reach (a UR5e reaches 0.85 m): the weights decide the compromise
    w = np.array([1.0, 1.0, 1.0, 0.2, 0.2, 0.2])
    res = r.ik(target, q0=q0, mask=w, restarts=0, max_iter=500, respect_limits=False)
    assert not res.success

    def residual(q):  # the same weighted error, written from its definition and UR's DH table
        T = reference_fk("ur5e", q)
        e = np.r_[target[:3, 3] - T[:3, 3], matrix_to_rotvec(target[:3, :3] @ T[:3, :3].T)]
        return w * e

    def cost(q):
        return float(np.sum(residual(q) ** 2))

    h = 1e-6  # central differences of the weighted cost: zero at the solver's answer
    grad = np.array([(cost(res.q + h * np.eye(6)[i]) - cost(res.q - h * np.eye(6)[i])) / (2 * h) for i in range(6)])
    assert np.abs(grad).max() < 1e-6
    ref = least_squares(residual, res.q, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert cost(res.q) <= 2 * ref.cost * (1 + 1e-9)  # scipy finds nothing lower nearby (its cost is ½|r|²)
    plain = r.ik(target, q0=q0, restarts=0, max_iter=500, respect_limits=False)
    assert np.abs(plain.q - res.q).max() > 1e-3  # the weights changed the compromise


def test_panda_arm_position_only_and_full_pose():
    from robot_data import example_robots

    from kinematics import Robot

    r = Robot.from_urdf(example_robots() / "panda_description/urdf/panda.urdf", tool="panda_hand")
    arm = r.lock({j: 0.0 for j in r.joint_names if "finger" in j})
    rng = np.random.default_rng(0)
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    q = rng.uniform(lo, hi, size=(100, arm.dof))
    T = arm.fk(q)
    full = arm.ik(T)
    assert full.success.all()
    pos = arm.ik(T, mask=[1, 1, 1, 0, 0, 0])
    assert pos.success.mean() >= 0.99
    np.testing.assert_allclose(arm.fk(pos.q[pos.success])[:, :3, 3], T[pos.success][:, :3, 3], atol=1e-9)


@pytest.mark.parametrize("mask", [[1, 1, 1], [0] * 6, [1, 1, 1, -1, 0, 0], [1, 1, 1, np.nan, 0, 0]])
def test_a_bad_mask_is_refused(mask):
    with pytest.raises(KinematicsError, match="IK mask"):
        ur.model("ur5e").ik(np.eye(4), mask=mask)


def test_numpy_and_compiled_masked_ik_agree(monkeypatch):
    from frames import backend

    r = ur.model("ur5e")
    T = r.fk(np.random.default_rng(1).uniform(-2, 2, size=(20, 6)))
    a = r.ik(T, mask=[1, 1, 1, 0.5, 0.5, 0])
    monkeypatch.setattr(backend, "core", lambda: None)
    import kinematics.ik as ik

    monkeypatch.setattr(ik, "core", lambda: None)
    b = r.ik(T, mask=[1, 1, 1, 0.5, 0.5, 0])
    assert a.success.mean() >= 0.95 and b.success.mean() >= 0.95
    both = a.success & b.success
    np.testing.assert_allclose(r.fk(a.q[both])[:, :3, 3], r.fk(b.q[both])[:, :3, 3], atol=1e-9)
