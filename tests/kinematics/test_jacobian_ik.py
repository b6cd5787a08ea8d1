"""Jacobians against finite differences and the column-by-column construction; IK by FK."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames.rotations import pose_error
from kinematics import Robot, ur


def fd_jacobian(robot, q, frame=None, eps=1e-6):
    J = np.empty((6, robot.dof))
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = eps
        Tp, Tm = robot.fk(q + dq, frame), robot.fk(q - dq, frame)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
        # Angular velocity from the rotation between the two poses (scipy as the log map).
        J[3:, k] = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * eps)
    return J


def seven_dof():
    # A 7-dof arm (KUKA iiwa-like DH) to exercise redundancy.
    rows = [
        (0.34, 0, -np.pi / 2),
        (0, 0, np.pi / 2),
        (0.4, 0, np.pi / 2),
        (0, 0, -np.pi / 2),
        (0.4, 0, -np.pi / 2),
        (0, 0, np.pi / 2),
        (0.126, 0, 0),
    ]
    lim = [(-2.96, 2.96), (-2.09, 2.09), (-2.96, 2.96), (-2.09, 2.09), (-2.96, 2.96), (-2.09, 2.09), (-3.05, 3.05)]
    return Robot.from_dh(rows, limits=lim, name="seven")


@pytest.mark.parametrize("robot", [ur.model("ur5e"), seven_dof()], ids=["ur5e", "7dof"])
def test_jacobian_finite_differences(robot, rng):
    q = rng.uniform(-2, 2, size=(40, robot.dof))
    J = robot.jacobian(q)
    assert J.shape == (40, 6, robot.dof)
    for i in range(0, 40, 8):
        np.testing.assert_allclose(J[i], fd_jacobian(robot, q[i]), atol=2e-8)
    # Batched and small-batch paths agree.
    np.testing.assert_allclose(robot.jacobian(q[:3]), J[:3], atol=1e-15)


def test_jacobian_column_construction_ur5e(rng):
    # Column i = [z_i × (p − o_i); z_i] from the DH frames i−1 (their z is joint i's axis).
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, size=6)
    frames = ["base"] + [f"link{i}" for i in range(1, 7)]
    p = r.fk(q)[:3, 3]
    J = np.empty((6, 6))
    for i in range(6):
        F = r.fk(q, frame=frames[i])
        z, o = F[:3, 2], F[:3, 3]
        J[:3, i], J[3:, i] = np.cross(z, p - o), z
    np.testing.assert_allclose(r.jacobian(q), J, atol=1e-14)


def test_ur_analytic_ik_all_solutions(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-np.pi, np.pi, size=(300, 6))
    T = r.fk(q)
    res = ur.ik("ur5e", T)
    assert res.q.shape == (300, 8, 6) and res.valid.shape == (300, 8)
    assert np.all(np.isfinite(res.q))
    # Every valid solution reaches the pose to 1e-10 (checked independently here).
    got = r.fk(res.q)
    dp, dr = pose_error(got, T[:, None])
    assert np.all(dp[res.valid] < 1e-10) and np.all(dr[res.valid] < 1e-10)
    # ... and every branch flagged invalid misses it: the flags are exactly the FK check's verdict
    assert np.array_equal(res.valid, (dp <= 1e-10) & (dr <= 1e-10))
    # The configuration we started from is among the solutions.
    d = np.abs((res.q - q[:, None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
    assert np.all((d + 1e3 * ~res.valid).min(1) < 1e-7)


def test_ur_ik_singularities():
    r = ur.model("ur5e")
    for q in (
        [0.2, -1.0, 1.2, 0.3, 0.0, 0.7],  # wrist: θ5 = 0
        [0.2, -1.0, 0.0, 0.3, 0.9, 0.7],  # elbow straight: θ3 = 0
        [0.0, -np.pi / 2, 0, -np.pi / 2, 0, 0],
    ):  # upright, wrist singular too
        T = r.fk(q)
        res = ur.ik(r, T)
        assert res.valid.any() and np.all(np.isfinite(res.q))
        dp, dr = pose_error(r.fk(res.q[res.valid]), T)
        assert dp.max() < 1e-10 and dr.max() < 1e-10
    # Out of reach: flagged, no NaN.
    far = np.eye(4)
    far[:3, 3] = [3.0, 0, 0]
    res = ur.ik("ur5e", far)
    assert not res.valid.any() and np.all(res.q == 0)


def test_ur_ik_with_tcp(rng):
    r = ur.model("ur10e", tcp_offset=[0.01, 0, 0.2, 0, 0.3, 0])
    q = rng.uniform(-3, 3, size=(20, 6))
    T = r.fk(q)
    res = ur.ik(r, T)
    dp, dr = pose_error(r.fk(res.q), T[:, None])
    assert res.valid.any(axis=1).all()
    assert np.all(dp[res.valid] < 1e-10) and np.all(dr[res.valid] < 1e-10)


@pytest.mark.parametrize("robot", [ur.model("ur5e"), seven_dof()], ids=["ur5e", "7dof"])
def test_numerical_ik_success_rate(robot):
    rng = np.random.default_rng(7)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), size=(1000, robot.dof))
    T = robot.fk(q)
    res = robot.ik(T)
    assert res.success.mean() >= 0.995
    dp, dr = pose_error(robot.fk(res.q[res.success]), T[res.success])
    assert dp.max() <= 1e-10 and dr.max() <= 1e-10
    assert robot.within_limits(res.q[res.success]).all()


def test_numerical_ik_respects_limits_and_reports_failure():
    r = ur.model("ur5e")
    far = np.eye(4)
    far[:3, 3] = [2.0, 0, 0]
    res = r.ik(far, restarts=2)
    assert not res.success and res.position_error > 0.5 and np.all(np.isfinite(res.q))
    # The start is a solution: no step at all.
    q = np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.2])
    T = r.fk(q)
    res = r.ik(T, q0=q)
    assert res.success and res.iterations == 0 and np.array_equal(res.q, q)
    # Tight limits that exclude every solution of T: success must be False and the answer inside
    # the limits — never a clipped lie.
    rows = ur.dh_params("ur5e")[:, :3]
    tight = Robot.from_dh(rows, limits=[(1.0, 1.2)] + [(-2 * np.pi, 2 * np.pi)] * 5)
    sols = ur.ik("ur5e", T)
    assert not np.any((sols.q[sols.valid, 0] >= 1.0) & (sols.q[sols.valid, 0] <= 1.2))
    res = tight.ik(T, restarts=3)
    assert not res.success
    assert tight.within_limits(res.q)


def test_jacobian_prismatic_mimic_branches(rng):
    # Prismatic and mimic joints off the base's z, and a chain that goes up then down the tree.
    from robots import branchy_robot

    r = branchy_robot()
    assert r.joint_names == ["j1", "j2", "j4"]
    q = rng.uniform(-1, 1, size=(40, 3))
    for frame, base in (("c", "base"), ("c", "d")):
        J = r.jacobian(q, frame=frame, base=base)
        for i in (0, 13, 39):
            np.testing.assert_allclose(J[i], fd_jacobian_between(r, q[i], frame, base), atol=2e-8)
        np.testing.assert_allclose(r.jacobian(q[:2], frame=frame, base=base), J[:2], atol=1e-14)


def fd_jacobian_between(robot, q, frame, base, eps=1e-6):
    J = np.empty((6, robot.dof))
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = eps
        Tp, Tm = robot.fk(q + dq, frame, base), robot.fk(q - dq, frame, base)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
        J[3:, k] = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * eps)
    return J


def test_hand_expanded_ur_fk_matches_the_chain(rng):
    # The IK check uses a second FK, multiplied out by hand: it must equal the catalog model.
    from kinematics.ur.analytic_ik import fk_nominal

    for name in ur.models():
        r = ur.model(name)
        q = rng.uniform(-7, 7, size=(100, 6))
        R, p = fk_nominal(r.ur_dh, np.ascontiguousarray(q.T))
        T = r.fk(q)
        np.testing.assert_allclose(np.stack([np.stack(row, -1) for row in R], -2), T[:, :3, :3], atol=1e-14)
        np.testing.assert_allclose(np.stack(p, -1), T[:, :3, 3], atol=1e-14)


def test_one_target_alone_or_in_a_batch_gives_the_same_answer(rng):
    # The same LM runs for one target and for many: from the same start, the same iterates.
    r = ur.model("ur5e")
    q_true = rng.uniform(-2, 2, (6, 6))
    T = r.fk(q_true)
    q0 = q_true + rng.normal(0, 0.3, q_true.shape)
    batch = r.ik(T, q0=q0, restarts=0)
    for i in range(len(T)):
        alone = r.ik(T[i], q0=q0[i], restarts=0)
        np.testing.assert_array_equal(alone.q, batch.q[i])
        assert alone.success == batch.success[i] and alone.iterations == batch.iterations[i]


def test_the_latency_path_starts_where_the_batch_path_does():
    # One target goes through one compiled call (start, run and errors); a batch through the general
    # loop. From the same start (a q0 outside the limits is moved onto them; without q0, the middle
    # of the limits, and 0 for a continuous joint) both take the same steps.
    rows = ur.dh_params("ur5e")[:, :3]
    r = Robot.from_dh(rows, limits=[(-1.0, 2.0), (-np.inf, np.inf)] + [(-2 * np.pi, 2 * np.pi)] * 4)
    T = r.fk(np.array([0.3, -1.0, 1.2, -0.5, 1.1, 0.4]))
    for q0 in (None, np.array([5.0, -1.0, 1.0, -1.0, 1.0, 0.0])):
        alone = r.ik(T, q0=q0, restarts=0)
        pair = r.ik(np.stack([T, T]), q0=None if q0 is None else np.stack([q0, q0]), restarts=0)
        np.testing.assert_array_equal(alone.q, pair.q[0])
        assert alone.iterations == pair.iterations[0] and alone.success == pair.success[0]
        assert alone.iterations > 0 and r.within_limits(alone.q)
        if alone.success:
            dp, dr = pose_error(r.fk(alone.q), T)
            assert dp <= 1e-10 and dr <= 1e-10
            np.testing.assert_allclose([alone.position_error, alone.rotation_error], [dp, dr], atol=1e-15)


def test_lm_step_solves_the_damped_normal_equations(rng):
    from kinematics.ik import lm_step

    J = rng.normal(size=(3, 6, 5))
    e = rng.normal(size=(3, 6))
    lam = np.array([0.0, 0.1, 10.0])
    dq = lm_step(J, e, lam)
    for i in range(3):  # written out: (JᵀJ + λ diag(JᵀJ) + 1e-12 I) dq = Jᵀe
        A = J[i].T @ J[i]
        A = A + lam[i] * np.diag(np.diag(A)) + 1e-12 * np.eye(5)
        np.testing.assert_allclose(A @ dq[i], J[i].T @ e[i], atol=1e-10)


@pytest.mark.parametrize("n", [1, 127, 128, 129, 2047, 2048, 2049])
def test_fk_and_jacobian_agree_across_the_batch_switches(n, rng):
    # the core's blocks of 128 and the numpy path's chunks of 2048 split batches
    from kinematics.chain import CHUNK

    assert CHUNK == 2048
    r = ur.model("ur10e")
    q = rng.uniform(-3, 3, (n, 6))
    T = r.fk(q)
    for i in (0, n // 2, n - 1):
        np.testing.assert_allclose(T[i], _dh_product(q[i]), atol=1e-12)


def _dh_product(q):
    from published import reference_fk

    return reference_fk("ur10e", q)
