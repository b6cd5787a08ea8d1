"""Trajectories against closed forms worked by hand (durations, peak speeds, phase boundaries),
scipy's Slerp, and the straight line of move_l to 1e-9 m."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from kinematics import KinematicsError, ur
from kinematics import trajectory as tr


def test_trapezoid_phases_by_hand():
    # D = 1 rad, v = 1.05 rad/s, a = 1.4 rad/s² (UR's movej defaults): v²/a = 0.7875 < D: a trapezoid
    ta, tc, vp = tr.trapezoid_profile(1.0, 1.05, 1.4)
    assert ta == pytest.approx(0.75) and tc == pytest.approx(1 / 1.05 - 0.75) and vp == 1.05
    m = tr.move_j(np.zeros(6), [1.0, 0.5, 0, 0, 0, -0.25], rate=1000)
    assert m.duration == pytest.approx(1.5 + 1 / 1.05 - 0.75, abs=1e-12)
    np.testing.assert_allclose(m.qd.max(0), [1.05, 0.525, 0, 0, 0, 0], atol=1e-12)  # the others scaled
    np.testing.assert_allclose(m.q[-1], [1.0, 0.5, 0, 0, 0, -0.25], atol=1e-15)
    k = np.searchsorted(m.t, 0.75)  # the end of the acceleration: s = ½·a·ta² = 0.39375
    assert m.t[k] == pytest.approx(0.75) and m.q[k, 0] == pytest.approx(0.39375, abs=1e-12)
    assert m.qd[0, 0] == 0.0 and m.qd[-1, 0] == 0.0 and np.all(np.abs(m.qdd[:, 0]) <= 1.4 + 1e-12)


def test_triangle_when_the_top_speed_is_not_reached():
    # D = 0.1, v = 1, a = 1: v²/a = 1 > D: peak √(D·a) = √0.1 at t = √0.1, duration 2√0.1
    ta, tc, vp = tr.trapezoid_profile(0.1, 1.0, 1.0)
    assert tc == 0.0 and vp == pytest.approx(np.sqrt(0.1)) and ta == pytest.approx(np.sqrt(0.1))
    m = tr.trapezoid(0.0, 0.1, 1.0, 1.0, rate=10_000)
    assert m.duration == pytest.approx(2 * np.sqrt(0.1))
    assert m.qd.max() == pytest.approx(np.sqrt(0.1), abs=1e-3)
    np.testing.assert_allclose(np.trapezoid(m.qd[:, 0], m.t), 0.1, atol=1e-7)  # speed integrates to the way


def test_jtraj_quintic_by_hand():
    m = tr.jtraj([0.0, 1.0], [2.0, -1.0], 2.0, rate=1000)
    mid = np.searchsorted(m.t, 1.0)
    np.testing.assert_allclose(m.q[mid], [1.0, 0.0], atol=1e-12)  # s(½) = ½
    np.testing.assert_allclose(m.qd[mid], [1.875 * 2 / 2, 1.875 * -2 / 2], atol=1e-12)  # s'(½) = 15/8
    np.testing.assert_allclose(m.qd[[0, -1]], 0, atol=1e-12)
    np.testing.assert_allclose(m.qdd[[0, -1]], 0, atol=1e-12)


def test_ctraj_line_and_slerp_against_scipy():
    R0, R1 = Rotation.random(random_state=3), Rotation.random(random_state=4)
    A, B = np.eye(4), np.eye(4)
    A[:3, :3], B[:3, :3] = R0.as_matrix(), R1.as_matrix()
    A[:3, 3], B[:3, 3] = [0, 0, 0], [1, 2, 3]
    c = tr.ctraj(A, B, 1.0, rate=200)
    s = c.q[:, 0]
    np.testing.assert_allclose(c.T[:, :3, 3], s[:, None] * [1, 2, 3], atol=1e-14)
    ref = Slerp([0, 1], Rotation.concatenate([R0, R1]))(s).as_matrix()
    np.testing.assert_allclose(c.T[:, :3, :3], ref, atol=1e-12)


def test_move_l_stays_on_the_line():
    r = ur.model("ur5e")
    q0 = np.array([0.2, -1.4, 1.6, -1.8, -1.5, 0.3])
    A = r.fk(q0)
    B = A.copy()
    B[:3, 3] += [0.05, -0.03, -0.1]
    B[:3, :3] = B[:3, :3] @ Rotation.from_rotvec([0.1, 0.0, 0.2]).as_matrix()
    m = tr.move_l(r, q0, B, v=0.25, a=1.2, rate=250)
    d = np.linalg.norm([0.05, -0.03, -0.1])
    ta, tc, _ = tr.trapezoid_profile(d, 0.25, 1.2)
    assert m.duration == pytest.approx(2 * ta + tc)
    tcp = r.fk(m.q)[:, :3, 3]  # the TCP the joints put there, by FK
    u = (B[:3, 3] - A[:3, 3]) / d
    off = (tcp - A[:3, 3]) - ((tcp - A[:3, 3]) @ u)[:, None] * u
    assert np.linalg.norm(off, axis=1).max() < 1e-9
    np.testing.assert_allclose(r.fk(m.q[-1]), B, atol=1e-9)
    ref = Slerp([0, 1], Rotation.from_matrix([A[:3, :3], B[:3, :3]]))(
        np.clip((tcp - A[:3, 3]) @ u / d, 0, 1)
    ).as_matrix()
    np.testing.assert_allclose(r.fk(m.q)[:, :3, :3], ref, atol=1e-8)


def test_move_l_out_of_reach_is_refused():
    r = ur.model("ur3e")
    q0 = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
    B = r.fk(q0)
    B[0, 3] += 2.0  # 2 m further: beyond a UR3e's reach
    with pytest.raises(KinematicsError, match="leaves the workspace"):
        tr.move_l(r, q0, B, rate=50)


def test_path_j_stops_or_blends():
    W = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    stop = tr.path_j(W, v=1.0, a=2.0)
    at = [np.argmin(np.abs(stop.q - w).sum(1)) for w in W]
    np.testing.assert_allclose(stop.qd[at], 0, atol=1e-12)  # without blends the arm stops at each waypoint
    b = tr.path_j(W, v=1.0, a=2.0, blend=0.2, rate=1000)
    np.testing.assert_allclose(b.q[[0, -1]], [W[0], W[-1]], atol=1e-12)
    np.testing.assert_allclose(b.qd[[0, -1]], 0, atol=1e-12)
    assert np.abs(np.diff(b.qd, axis=0)).max() < 1e-2  # the speed is continuous through the corner
    corner = b.q[np.argmin(np.abs(b.t - 1.2))]  # the middle of the blend cuts the corner (1, 0)
    np.testing.assert_allclose(corner, [0.95, 0.05], atol=1e-3)
    assert b.duration < stop.duration


@pytest.mark.parametrize("bad", [dict(v=0), dict(a=-1), dict(rate=np.nan)])
def test_bad_parameters(bad):
    kw = dict(v=1.0, a=1.0, rate=100.0) | bad
    with pytest.raises(KinematicsError):
        tr.trapezoid(0.0, 1.0, **kw)


def test_trapezoid_at_phase_boundaries_by_hand():
    # d = 1, v = 1.05, a = 1.4: ta = 0.75, s(ta) = 0.39375, cruise to 1 − 0.39375, end at 1
    ta, tc, _ = tr.trapezoid_profile(1.0, 1.05, 1.4)
    s, sd, sdd = tr.trapezoid_at([0.0, ta, ta + tc, 2 * ta + tc, 10.0], 1.0, 1.05, 1.4)
    np.testing.assert_allclose(s, [0, 0.39375, 1 - 0.39375, 1, 1], atol=1e-12)
    np.testing.assert_allclose(sd, [0, 1.05, 1.05, 0, 0], atol=1e-12)


def test_sample_and_concatenate():
    m = tr.move_j(np.zeros(2), [1.0, 0.5], rate=100)
    q, qd = tr.sample(m, [0.0, m.t[3], 0.5 * (m.t[3] + m.t[4]), 99.0])
    np.testing.assert_allclose(q[1], m.q[3])
    np.testing.assert_allclose(q[2], 0.5 * (m.q[3] + m.q[4]))  # linear between samples
    np.testing.assert_allclose(q[3], m.q[-1])  # held at the end
    both = tr.concatenate([m, tr.move_j([1.0, 0.5], [0.0, 0.0], rate=100)])
    assert both.duration == pytest.approx(2 * m.duration)  # the way back is as long
    assert len(both.t) == 2 * len(m.t) - 1 and np.all(np.diff(both.t) >= 0)  # the shared sample once
    still = tr.move_j(np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(tr.sample(still, [0.0, 1.0])[0], 0.0)  # a zero-length move has no 0/0


def test_path_l_stops_at_corners_or_blends_them():
    r = ur.model("ur5e")
    q0 = np.array([0.2, -1.4, 1.6, -1.8, -1.5, 0.3])
    A = r.fk(q0)
    B, C = A.copy(), A.copy()
    B[:3, 3] += [0.1, 0, 0]
    C[:3, 3] += [0.1, 0.1, 0]
    stop = tr.path_l(r, q0, [B, C], v=0.2, a=1.0, blend=0.0, rate=500)
    tcp = r.fk(stop.q)[:, :3, 3]
    k = int(np.argmin(np.linalg.norm(tcp - B[:3, 3], axis=1)))
    assert np.linalg.norm(tcp[k] - B[:3, 3]) < 1e-9  # on the corner ...
    near = np.linalg.norm(tcp[k - 1 : k + 2] - B[:3, 3], axis=1)
    assert near.max() <= 0.5 * 1.0 * 0.002**2 * (1 + 1e-6)  # ... at rest: a step from it is ½·a·dt²
    bl = tr.path_l(r, q0, [B, C], v=0.2, a=1.0, blend=0.02, rate=500)
    tcp = r.fk(bl.q)[:, :3, 3]
    assert np.linalg.norm(tcp - B[:3, 3], axis=1).min() > 0.005  # the corner is cut ...
    first = tcp[np.linalg.norm(tcp - A[:3, 3], axis=1) < 0.1 - 0.02 - 1e-6]  # ... not before r from it
    assert np.abs(first[:, 1:] - A[1:3, 3]).max() < 1e-9  # on the first line there
    np.testing.assert_allclose(r.fk(bl.q[-1]), C, atol=1e-9)
    assert bl.duration < stop.duration


def test_ik_nearest_picks_the_branch_next_to_the_reference():
    r = ur.model("ur5e")
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        T = r.fk(q)
        got = ur.ik_nearest(r, T, q + rng.normal(0, 0.01, 6))
        np.testing.assert_allclose(got, q, atol=1e-8)  # the same branch, the same turn of each joint
        shifted = q.copy()
        shifted[0] += 2 * np.pi if q[0] < 0 else -2 * np.pi  # a whole turn away: that turn is kept
        np.testing.assert_allclose(ur.ik_nearest(r, T, shifted), shifted, atol=1e-8)
    far = r.fk(np.zeros(6))
    far[0, 3] = 3.0
    assert ur.ik_nearest(r, far, np.zeros(6)) is None


def test_check_limits_names_the_joint_time_and_value():
    m = tr.move_j(np.zeros(2), [1.0, 0.5], v=1.05, a=1.4, rate=1000)
    tr.check_limits(m, v_max=1.05, a_max=1.4, q_limits=[[-1, 1], [-1, 1]])  # exactly at the limits: fine
    # by hand: a = 1.4 passes 1.0 rad/s at t = 1.0/1.4 = 0.7143 s, the first sample above is 0.715
    with pytest.raises(KinematicsError, match=r"joint 0 speed 1.001 rad/s at t = 0.7150 s exceeds 1 rad/s"):
        tr.check_limits(m, v_max=[1.0, 1.0])
    with pytest.raises(KinematicsError, match="joint 1 acceleration 0.7 rad/s² at t = 0.0000 s exceeds 0.5"):
        tr.check_limits(m, v_max=None, a_max=[2.0, 0.5])
    with pytest.raises(KinematicsError, match=r"joint 0 = 0.9\d* rad at t = .* outside \[-1, 0.9\]"):
        tr.check_limits(m, v_max=None, q_limits=[[-1, 0.9], [-1, 1]])
