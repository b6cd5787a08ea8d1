"""Trajectories as a UR controller moves: trapezoidal joint moves, straight TCP lines, quintic and
Cartesian interpolation, waypoint paths with blends — sampled at a rate, batched where it helps.

Every function returns a :class:`Trajectory`: times ``t (n,)`` from 0, joint values ``q (n, dof)``,
speeds ``qd`` and accelerations ``qdd`` (and poses ``T (n, 4, 4)`` where the path is Cartesian).

UR's semantics (URScript manual): ``movej`` is a synchronised trapezoidal move — the joint that needs
longest moves at speed ``v`` with acceleration ``a``, the others are scaled to start and finish with
it; ``movel`` moves the TCP on a straight line with a trapezoidal path speed (m/s, m/s²) and the
orientation slerped along with it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from frames.checks import as_array, as_finite_array
from frames.rotations import matrix_to_quat, quat_to_matrix
from kinematics.errors import KinematicsError

__all__ = [
    "Trajectory",
    "trapezoid_profile",
    "trapezoid_at",
    "trapezoid",
    "move_j",
    "move_l",
    "jtraj",
    "ctraj",
    "path_j",
    "path_l",
    "sample",
    "concatenate",
    "check_limits",
]


class Trajectory(NamedTuple):
    t: np.ndarray  #: (n,) seconds from the start
    q: np.ndarray  #: (n, dof) joint values (or (n, 1) path positions for a bare profile)
    qd: np.ndarray  #: (n, dof) speeds
    qdd: np.ndarray  #: (n, dof) accelerations
    T: np.ndarray | None = None  #: (n, 4, 4) tool poses, for Cartesian moves

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


def _positive(x: float, what: str) -> float:
    x = float(x)
    if not (math.isfinite(x) and x > 0):
        raise KinematicsError(f"{what} must be a positive number, got {x!r}")
    return x


def _times(duration: float, rate: float) -> np.ndarray:
    """Samples at ``rate`` Hz from 0, the last one exactly at ``duration``."""
    rate = _positive(rate, "rate")
    n = max(int(math.ceil(duration * rate - 1e-9)), 1)
    t = np.arange(n + 1) / rate
    t[-1] = duration
    return t


def trapezoid_profile(distance: float, v: float, a: float) -> tuple[float, float, float]:
    """The phases of a trapezoidal move over ``distance`` ≥ 0 with top speed ``v`` and acceleration ``a``.

    Returns ``(t_accel, t_cruise, peak_speed)``: accelerate for ``t_accel``, cruise for ``t_cruise``,
    decelerate for ``t_accel``. When ``v²/a > distance`` the top speed is never reached: a triangle
    with peak ``√(distance·a)``.

    Parameters
    ----------
    distance : float
    v : float
        Top speed (rad/s in joint space, m/s for the tool).
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).

    Returns
    -------
    tuple[float, float, float]
    """
    d, v, a = float(distance), _positive(v, "speed v"), _positive(a, "acceleration a")
    if d < 0 or not math.isfinite(d):
        raise KinematicsError(f"distance must be finite and >= 0, got {d!r}")
    if d * a >= v * v:
        return v / a, d / v - v / a, v
    peak = math.sqrt(d * a)
    return peak / a, 0.0, peak


def trapezoid_at(t, distance: float, v: float, a: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, speed and acceleration of the trapezoid of :func:`trapezoid_profile` at times ``t``.

    Closed form per phase: ``s = a·t²/2`` while accelerating, ``s = a·ta²/2 + v·(t − ta)`` while
    cruising, ``s = d − a·r²/2`` with ``r`` the time left while decelerating.

    Parameters
    ----------
    t, distance : float
    v : float
        Top speed (rad/s in joint space, m/s for the tool).
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).

    Returns
    -------
    tuple[ndarray, ndarray, ndarray]
    """
    s, sd, sdd = _profile_samples(np.atleast_1d(np.asarray(t, dtype=float)), distance, v, a)
    return s, sd, sdd


def _profile_samples(t: np.ndarray, distance: float, v: float, a: float) -> tuple[np.ndarray, ...]:
    """Position, speed and acceleration of the trapezoid at times ``t`` (closed form per phase)."""
    ta, tc, vp = trapezoid_profile(distance, v, a)
    total = 2 * ta + tc
    s, sd, sdd = np.empty_like(t), np.empty_like(t), np.empty_like(t)
    acc, dec = t < ta, t > ta + tc
    cru = ~acc & ~dec
    s[acc], sd[acc], sdd[acc] = 0.5 * a * t[acc] ** 2, a * t[acc], a
    s[cru], sd[cru], sdd[cru] = 0.5 * a * ta * ta + vp * (t[cru] - ta), vp, 0.0
    r = np.maximum(total - t[dec], 0.0)
    s[dec], sd[dec], sdd[dec] = distance - 0.5 * a * r * r, a * r, -a
    if tc == 0.0 and len(t):  # a triangle: the peak instant belongs to neither side
        s[t == ta], sd[t == ta], sdd[t == ta] = 0.5 * a * ta * ta, vp, 0.0
    return s, sd, sdd


def trapezoid(q0, q1, v: float, a: float, rate: float = 500.0) -> Trajectory:
    """A synchronised trapezoidal move from ``q0`` to ``q1`` (scalars or ``(dof,)``).

    The coordinate with the longest way (``max |q1 − q0|``) moves with top speed ``v`` and
    acceleration ``a``; the others are scaled to start and finish with it (UR's ``movej``).

    Parameters
    ----------
    q0 : array_like, shape (..., dof)
        Start configuration (rad).
    q1 : array_like, shape (..., dof)
        End configuration (rad).
    v : float
        Top speed (rad/s in joint space, m/s for the tool).
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    p0 = np.atleast_1d(as_finite_array(q0, "q0")).astype(float)
    p1 = np.atleast_1d(as_finite_array(q1, "q1")).astype(float)
    if p0.shape != p1.shape or p0.ndim != 1:
        raise KinematicsError(f"q0 and q1 must have the same shape (dof,), got {p0.shape} and {p1.shape}")
    delta = p1 - p0
    d = float(np.max(np.abs(delta))) if delta.size else 0.0
    ta, tc, _ = trapezoid_profile(d, v, a)
    t = _times(2 * ta + tc, rate)
    if d == 0.0:
        z = np.zeros((len(t), len(p0)))
        return Trajectory(t, np.broadcast_to(p0, z.shape).copy(), z, z.copy())
    s, sd, sdd = _profile_samples(t, d, v, a)
    u = delta / d  # per coordinate: its share of the longest way
    return Trajectory(t, p0 + s[:, None] * u, sd[:, None] * u, sdd[:, None] * u)


def move_j(q0, q1, v: float = 1.05, a: float = 1.4, rate: float = 500.0) -> Trajectory:
    """UR's ``movej(q1, a, v)`` from ``q0``: :func:`trapezoid` with UR's default speed and acceleration
    (1.05 rad/s, 1.4 rad/s²).

    Parameters
    ----------
    q0 : array_like, shape (..., dof)
        Start configuration (rad).
    q1 : array_like, shape (..., dof)
        End configuration (rad).
    v : float, optional
        Top speed (rad/s in joint space, m/s for the tool).
    a : float, optional
        Acceleration (rad/s² in joint space, m/s² for the tool).
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    return trapezoid(q0, q1, v, a, rate)


def _quintic(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``s = 10τ³ − 15τ⁴ + 6τ⁵`` and its first two derivatives in τ (zero speed and acceleration at both ends)."""
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    sd = 30 * tau**2 * (1 - tau) ** 2
    sdd = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, sd, sdd


def jtraj(q0, q1, duration: float, rate: float = 500.0) -> Trajectory:
    """A quintic joint trajectory over ``duration`` s: rest to rest, zero acceleration at both ends.

    Parameters
    ----------
    q0 : array_like, shape (..., dof)
        Start configuration (rad).
    q1 : array_like, shape (..., dof)
        End configuration (rad).
    duration : float
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    p0 = np.atleast_1d(as_finite_array(q0, "q0")).astype(float)
    p1 = np.atleast_1d(as_finite_array(q1, "q1")).astype(float)
    if p0.shape != p1.shape or p0.ndim != 1:
        raise KinematicsError(f"q0 and q1 must have the same shape (dof,), got {p0.shape} and {p1.shape}")
    T = _positive(duration, "duration")
    t = _times(T, rate)
    s, sd, sdd = _quintic(t / T)
    d = p1 - p0
    return Trajectory(t, p0 + s[:, None] * d, sd[:, None] * d / T, sdd[:, None] * d / T**2)


def _slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Shortest-path slerp of unit quaternions at fractions ``s (n,)``: ``(n, 4)``."""
    dot = float(q0 @ q1)
    if dot < 0:
        q1, dot = -q1, -dot
    if dot > 1 - 1e-12:
        q = (1 - s)[:, None] * q0 + s[:, None] * q1
    else:
        th = math.acos(min(dot, 1.0))
        q = (np.sin((1 - s) * th)[:, None] * q0 + np.sin(s * th)[:, None] * q1) / math.sin(th)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _line(T0: np.ndarray, T1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Poses on the straight line from ``T0`` to ``T1`` at fractions ``s``: translation linear, rotation slerp."""
    out = np.zeros((len(s), 4, 4))
    out[:, :3, :3] = quat_to_matrix(_slerp(matrix_to_quat(T0), matrix_to_quat(T1), s))
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    out[:, 3, 3] = 1.0
    return out


def ctraj(T0, T1, duration: float, rate: float = 500.0) -> Trajectory:
    """A Cartesian trajectory: poses from ``T0`` to ``T1`` on a straight line with slerped rotation,
    quintic time scaling. ``q`` holds the path fraction ``s (n, 1)``; the poses are in ``T``.

    Parameters
    ----------
    T0, T1 : array_like, shape (..., 4, 4)
    duration : float
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    A, B = as_array(T0, (4, 4), "T0"), as_array(T1, (4, 4), "T1")
    T = _positive(duration, "duration")
    t = _times(T, rate)
    s, sd, sdd = _quintic(t / T)
    return Trajectory(t, s[:, None], sd[:, None] / T, sdd[:, None] / T**2, _line(A, B, s))


def move_l(
    robot, q0, T1, v: float = 0.25, a: float = 1.2, rate: float = 500.0, max_joint_step: float = 0.2
) -> Trajectory:
    """UR's ``movel``: the tool on a straight line from ``FK(q0)`` to the pose ``T1`` (in the base),
    trapezoidal path speed ``v`` (m/s) and acceleration ``a`` (m/s²), orientation slerped along with
    it (a pure rotation takes ``v``, ``a`` as rad/s, rad/s²). Joint values come from IK at every
    sample, each seeded with the one before.

    Raises
    ------
    KinematicsError
        Where the line leaves the workspace (no IK solution) or a joint would have to jump by more
        than ``max_joint_step`` rad between samples (a singularity needs infinite joint speed).

    Parameters
    ----------
    robot : Robot
        The model (built once).
    q0 : array_like, shape (..., dof)
        Start configuration (rad).
    T1 : array_like, shape (..., 4, 4)
    v : float, optional
        Top speed (rad/s in joint space, m/s for the tool).
    a : float, optional
        Acceleration (rad/s² in joint space, m/s² for the tool).
    rate : float, optional
        Samples per second (Hz).
    max_joint_step : float, optional

    Returns
    -------
    Trajectory
    """
    q_start = robot.check_q(q0)
    A = robot.fk(q_start)
    B = as_array(T1, (4, 4), "target pose")
    dist = float(np.linalg.norm(B[:3, 3] - A[:3, 3]))
    R = A[:3, :3].T @ B[:3, :3]
    angle = float(
        math.atan2(
            0.5 * math.sqrt(max(0.0, (R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2)),
            0.5 * (np.trace(R) - 1),
        )
    )
    length = dist if dist > 1e-12 else angle
    ta, tc, _ = trapezoid_profile(length, v, a)
    t = _times(2 * ta + tc, rate)
    if length == 0.0:
        s = np.zeros_like(t)
    else:
        s = _profile_samples(t, length, v, a)[0] / length
    return _joints_along(robot, q_start, t, _line(A, B, s), max_joint_step)


def _ik_solver(robot):
    """``solve(T, q_prev) -> q or None``, the IK solution next to ``q_prev``: UR's closed form for a
    catalog arm, else the numerical solver (chosen once per trajectory, not per sample)."""
    from kinematics.ur.robot import URRobot

    if isinstance(robot, URRobot):
        from kinematics.ur import ik_nearest

        return lambda T, q_prev: ik_nearest(robot, T, q_prev)

    def numerical(T: np.ndarray, q_prev: np.ndarray) -> np.ndarray | None:
        res = robot.ik(T, q0=q_prev, restarts=0)
        return res.q if res.success else None

    return numerical


def _joints_along(robot, q_start: np.ndarray, t: np.ndarray, poses: np.ndarray, max_joint_step: float) -> Trajectory:
    """Joint values reaching ``poses (n, 4, 4)`` at times ``t``, each IK seeded with the one before."""
    q = np.empty((len(t), robot.dof))
    q[0] = q_start
    solve = _ik_solver(robot)
    if len(t) > 1 and solve(poses[-1], q_start) is None:
        raise KinematicsError(
            f"move_l: the end pose {poses[-1][:3, 3].round(4).tolist()} is out of reach: the line leaves the workspace"
        )
    for k in range(1, len(t)):  # each sample seeds the next: the branch stays the same
        qk = solve(poses[k], q[k - 1])
        if qk is None:
            raise KinematicsError(
                f"move_l: no IK solution at t = {t[k]:.4f} s (pose {k} of {len(t)}): the line leaves the workspace"
            )
        step = float(np.max(np.abs(qk - q[k - 1])))
        if step > max_joint_step:
            raise KinematicsError(
                f"move_l: a joint jumps {step:.3f} rad between samples at t = {t[k]:.4f} s: "
                "the line passes a singularity"
            )
        q[k] = qk
    qd = np.gradient(q, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    qdd = np.gradient(qd, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    return Trajectory(t, q, qd, qdd, poses)


def concatenate(parts: list[Trajectory]) -> Trajectory:
    """Trajectories one after the other in time (each starting where the one before ends), the shared
    sample once.

    Parameters
    ----------
    parts : list[Trajectory]

    Returns
    -------
    Trajectory
    """
    ts, qs, qds, qdds, Ts, t0 = [], [], [], [], [], 0.0
    for i, p in enumerate(parts):
        sl = slice(0 if i == 0 else 1, None)
        ts.append(p.t[sl] + t0)
        qs.append(p.q[sl])
        qds.append(p.qd[sl])
        qdds.append(p.qdd[sl])
        if p.T is not None:
            Ts.append(p.T[sl])
        t0 += p.duration
    T = np.concatenate(Ts) if len(Ts) == len(parts) else None
    return Trajectory(np.concatenate(ts), np.concatenate(qs), np.concatenate(qds), np.concatenate(qdds), T)


def path_j(waypoints, v: float = 1.05, a: float = 1.4, blend: float = 0.0, rate: float = 500.0) -> Trajectory:
    """Synchronised trapezoidal moves through ``waypoints (k, dof)``; with ``blend`` > 0 (seconds) the
    arm does not stop at the interior waypoints: each corner is replaced by a constant-acceleration
    blend of ``2·blend`` seconds between the speeds of the two segments (linear segments with
    parabolic blends). Without blends every segment is a full :func:`move_j`.

    Parameters
    ----------
    waypoints : array_like, shape (n, dof)
    v : float, optional
        Top speed (rad/s in joint space, m/s for the tool).
    a : float, optional
        Acceleration (rad/s² in joint space, m/s² for the tool).
    blend : float, optional
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    W = np.asarray(as_finite_array(waypoints, "waypoints"), float)
    if W.ndim != 2 or len(W) < 2:
        raise KinematicsError(f"waypoints must be (k >= 2, dof), got shape {W.shape}")
    blend = float(blend)
    if blend < 0 or not math.isfinite(blend):
        raise KinematicsError(f"blend must be >= 0 seconds, got {blend!r}")
    if blend == 0.0 or len(W) == 2:
        return concatenate([move_j(W[i], W[i + 1], v, a, rate) for i in range(len(W) - 1)])
    # Linear segments at constant speed (each as long as a synchronised move at speed v would cruise),
    # joined by parabolic blends: the speed changes from one segment's to the next's over 2·blend.
    return _blended(W, v, blend, rate, lambda d: float(np.max(np.abs(d))))


def _blended(W: np.ndarray, v: float, blend: float, rate: float, length) -> Trajectory:
    """Linear segments through ``W`` at speed ``v`` (``length`` measures a segment) with parabolic
    blends of ``2·blend`` s around each waypoint and from and to rest at the ends."""
    durations = np.array([max(length(W[i + 1] - W[i]) / _positive(v, "speed v"), 2 * blend) for i in range(len(W) - 1)])
    vel = (W[1:] - W[:-1]) / durations[:, None]  # (k-1, dof)
    starts = np.concatenate([[0.0], np.cumsum(durations)])  # the waypoints' nominal times
    total = starts[-1] + blend  # the last segment ends in a blend to rest, as does the first begin
    t = _times(total + blend, rate)
    tt = np.clip(t - blend, -blend, starts[-1] + blend)  # nominal time: the first blend starts at −blend
    speeds = np.vstack([np.zeros(W.shape[1]), vel, np.zeros(W.shape[1])])  # before, during, after
    near = np.abs(tt[:, None] - starts[None, :]).argmin(axis=1)  # the nearest waypoint of each sample
    dt = tt - starts[near]
    in_blend = np.abs(dt) <= blend * (1 + 1e-12)  # blends never overlap: every segment lasts >= 2·blend
    v_in, v_out = speeds[near], speeds[near + 1]
    acc = (v_out - v_in) / (2 * blend)
    tau = (dt + blend)[:, None]
    seg = np.clip(np.where(dt > 0, near, near - 1), 0, len(vel) - 1)
    q_lin = W[seg] + vel[seg] * (tt - starts[seg])[:, None]
    q_bl = W[near] - v_in * blend + v_in * tau + 0.5 * acc * tau * tau
    m = in_blend[:, None]
    q = np.where(m, q_bl, q_lin)
    qd = np.where(m, v_in + acc * tau, vel[seg])
    qdd = np.where(m, acc, 0.0)
    return Trajectory(t, q, qd, qdd)


def sample(traj: Trajectory, t) -> tuple[np.ndarray, np.ndarray]:
    """Joint values and speeds of ``traj`` at times ``t`` (any shape), linear between its samples
    and held at the ends.

    Returns
    -------
    q, qd : ndarray (t.shape + (dof,))

    Parameters
    ----------
    traj : Trajectory
    t : float

    Returns
    -------
    tuple[ndarray, ndarray]
    """
    tt = np.clip(np.asarray(t, dtype=float), traj.t[0], traj.t[-1])
    i = np.clip(np.searchsorted(traj.t, tt, side="right") - 1, 0, max(len(traj.t) - 2, 0))
    if len(traj.t) < 2:
        return np.broadcast_to(traj.q[0], tt.shape + traj.q.shape[1:]).copy(), np.zeros(tt.shape + traj.q.shape[1:])
    span = traj.t[i + 1] - traj.t[i]
    w = np.divide(tt - traj.t[i], span, out=np.ones_like(tt), where=span > 0)[..., None]
    return traj.q[i] * (1 - w) + traj.q[i + 1] * w, traj.qd[i] * (1 - w) + traj.qd[i + 1] * w


def path_l(robot, q0, poses, v: float = 0.25, a: float = 1.2, blend: float = 0.0, rate: float = 500.0) -> Trajectory:
    """The tool through the poses ``(k, 4, 4)`` on straight lines, from ``FK(q0)``; joint values by IK.

    With ``blend = 0`` every line is a full :func:`move_l` (the arm stops at each pose). With a blend
    radius ``blend`` (m) the tool keeps speed ``v`` between the poses and leaves each line ``blend``
    before the corner on a parabola (``2·blend/v`` s; acceleration and deceleration at the ends take
    as long), its orientation slerped along each line.

    Raises
    ------
    KinematicsError
        As :func:`move_l`: where a line leaves the workspace or passes a singularity.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    q0 : array_like, shape (..., dof)
        Start configuration (rad).
    poses : array_like, shape (n, 4, 4)
    v : float, optional
        Top speed (rad/s in joint space, m/s for the tool).
    a : float, optional
        Acceleration (rad/s² in joint space, m/s² for the tool).
    blend : float, optional
    rate : float, optional
        Samples per second (Hz).

    Returns
    -------
    Trajectory
    """
    P = np.asarray(poses, dtype=float)
    if P.ndim == 2:
        P = P[None]
    q_start = robot.check_q(q0)
    blend = float(blend)
    if not (math.isfinite(blend) and blend >= 0):
        raise KinematicsError(f"blend must be a radius >= 0 m, got {blend!r}")
    if blend == 0.0 or len(P) == 1:
        parts, q = [], q_start
        for T in P:
            parts.append(move_l(robot, q, T, v, a, rate))
            q = parts[-1].q[-1]
        return concatenate(parts)
    A = robot.fk(q_start)
    W = np.vstack([A[None, :3, 3], P[:, :3, 3]])
    lin = _blended(W, v, blend / _positive(v, "speed v"), rate, lambda d: float(np.linalg.norm(d)))
    # orientation: slerp along the line each sample is nearest to, by its progress on that line
    frames_ = np.concatenate([A[None], P])
    seg_len = np.linalg.norm(np.diff(W, axis=0), axis=1)
    prog = np.zeros(len(lin.t))
    seg = np.zeros(len(lin.t), dtype=int)
    for k, p in enumerate(lin.q):
        d = np.linalg.norm(np.cross(W[1:] - W[:-1], p - W[:-1]), axis=1) / np.maximum(seg_len, 1e-12)
        seg[k] = int(np.argmin(d))
        prog[k] = np.clip(((p - W[seg[k]]) @ (W[seg[k] + 1] - W[seg[k]])) / max(seg_len[seg[k]] ** 2, 1e-24), 0, 1)
    out = np.zeros((len(lin.t), 4, 4))
    for i in range(len(P)):
        m = seg == i
        if m.any():
            out[m] = _line(frames_[i], frames_[i + 1], prog[m])
    out[:, :3, 3] = lin.q
    out[:, 3, 3] = 1.0
    return _joints_along(robot, q_start, lin.t, out, 0.2)


def check_limits(traj: Trajectory, v_max, a_max=None, q_limits=None, tol: float = 1e-9) -> None:
    """Raise where ``traj`` exceeds joint speed ``v_max``, acceleration ``a_max`` or joint limits.

    Parameters
    ----------
    traj : Trajectory
    v_max, a_max : float or array (dof,)
        Largest |q̇| (rad/s) and |q̈| (rad/s²) per joint; None skips the check.
    q_limits : array (dof, 2), optional
        Lower and upper joint limits (e.g. ``robot.limits``).
    tol : float
        Relative slack for the sampled values.

    Raises
    ------
    KinematicsError
        Naming the joint, the time and the value of the first violation.
    """
    checks = [("speed", traj.qd, v_max, "rad/s"), ("acceleration", traj.qdd, a_max, "rad/s²")]
    for what, values, limit, unit in checks:
        if limit is None:
            continue
        lim = np.broadcast_to(np.asarray(limit, dtype=float), values.shape[1:])
        bad = np.abs(values) > lim * (1 + tol)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise KinematicsError(
                f"joint {j} {what} {values[k, j]:.6g} {unit} at t = {traj.t[k]:.4f} s exceeds {lim[j]:.6g} {unit}"
            )
    if q_limits is not None:
        L = np.asarray(q_limits, dtype=float)
        bad = (traj.q < L[:, 0] - tol) | (traj.q > L[:, 1] + tol)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise KinematicsError(
                f"joint {j} = {traj.q[k, j]:.6g} rad at t = {traj.t[k]:.4f} s is outside [{L[j, 0]:.6g}, {L[j, 1]:.6g}]"
            )
