"""Closed-form inverse kinematics of UR arms: all (up to 8) solutions, batched.

The geometry is that of the standard DH table (a1 = a4 = a5 = a6 = 0,
α = π/2, 0, 0, π/2, −π/2, 0): the wrist centre ``p05 = p − d6·z6`` fixes θ1
(shoulder left/right), then θ5 (wrist up/down), θ6, and the planar 2-link
problem of joints 2–4 gives θ3 (elbow up/down), θ2 and θ4. Every candidate is
checked by forward kinematics; ``valid`` says which reach the pose within
``tol``. Unreachable branches are flagged, never NaN: their angles are 0.

For a calibrated arm (deltas break the closed form) the nominal solutions seed
a few Newton steps on the calibrated model.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from frames.backend import core, kernel_array, threads
from frames.checks import as_array
from kinematics.errors import KinematicsError
from kinematics.ik import newton_refine
from kinematics.trig import half_angle_cos_sin
from kinematics.ur.robot import URRobot

__all__ = ["URIKResult", "ik_all"]


class URIKResult(NamedTuple):
    q: np.ndarray  #: (..., 8, 6) joint solutions in (−π, π]; 0 where not valid
    valid: np.ndarray  #: (..., 8) bool
    free: np.ndarray | None = None  #: (..., 8) bool: valid and collision-free (only with ``scene=``)


_CHUNK = 1024  # poses per chunk (8 branches each): measured best on this machine


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles into (−π, π] (rounding half down: ±π give π; np.round's half to even kept −π)."""
    return a + (2 * np.pi) * np.floor(0.5 - a / (2 * np.pi))


def _closed_form_rows(dh: np.ndarray) -> np.ndarray:
    """The nearest rows of the closed form's structure to calibrated ``dh`` (seeds for refinement).

    Joints 2–4 are parallel, so shifts along them add up: ``d4' = d2 + d3 + d4``; the
    lengths keep their calibrated values, the α deltas are dropped (θ offsets are
    subtracted from the solutions by the caller).
    """
    rows = np.zeros((6, 4))
    rows[:, 2] = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
    rows[0, 0], rows[1, 1], rows[2, 1] = dh[0, 0], dh[1, 1], dh[2, 1]
    rows[3, 0] = dh[1, 0] + dh[2, 0] + dh[3, 0]
    rows[4, 0], rows[5, 0] = dh[4, 0], dh[5, 0]
    return rows


def _solve_nominal(rows: np.ndarray, T: np.ndarray, q6_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidates ``(n, 8, 6)`` and a mask of branches where the formulas are defined.

    Branch axes are broadcast: θ1 over axis 1, θ5 over axis 2, θ3 over axis 3.
    Joints 2–4 come from ``T14 = T01⁻¹·T06·(T45·T56)⁻¹`` multiplied out by hand:
    ``p14 = R01ᵀ(p05 + d5(s6·x6 + c6·y6) − d1·z0)`` and the first column of ``R14``
    is ``R01ᵀ(c5(c6·x6 − s6·y6) − s5·z6)``.
    """
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    n = T.shape[0]
    X, Y, Z, p = (T[:, :3, i, None, None, None] for i in range(4))  # (n, 3, 1, 1, 1) columns
    x6 = [X[:, k] for k in range(3)]
    y6 = [Y[:, k] for k in range(3)]
    z6 = [Z[:, k] for k in range(3)]
    p05 = [p[:, k] - d6 * z6[k] for k in range(3)]
    r = np.hypot(p05[0], p05[1])
    ok1 = r >= abs(d4) * (1 - 1e-14)
    phi = np.arccos(np.clip(d4 / np.where(r > 0, r, 1.0), -1, 1))
    t1 = np.arctan2(p05[1], p05[0]) + np.array([1.0, -1.0])[:, None, None] * phi + np.pi / 2  # (n, 2, 1, 1)
    s1, c1 = np.sin(t1), np.cos(t1)
    c5p = (p[:, 0] * s1 - p[:, 1] * c1 - d4) / d6  # cos θ5 from the position
    ok5 = ok1 & (np.abs(c5p) <= 1 + 1e-9)
    # The rotation gives cos θ5 and |sin θ5| directly; atan2 of both stays exact near θ5 = 0,
    # where arccos of the position formula loses half the digits.
    num = -(y6[0] * s1 - y6[1] * c1)
    den = x6[0] * s1 - x6[1] * c1
    c5 = z6[0] * s1 - z6[1] * c1
    # sin and cos of θ5, θ6, θ3 come from the quantities that define them, not from sin()/cos() of
    # the angles: the same numbers, and most of the trigonometry of the solver saved.
    h = np.hypot(num, den)  # |sin θ5|
    rr = np.hypot(h, c5)
    sgn = np.array([1.0, -1.0])[:, None]  # wrist flag over axis 2
    t5 = np.arctan2(h, c5) * sgn  # (n, 2, 2, 1)
    s5, c5 = sgn * (h / rr), c5 / rr
    sing = h < 1e-12 * rr  # wrist singular: θ6 is free, keep the reference
    hs = np.where(sing, 1.0, h)
    t6 = np.where(sing, q6_ref[:, None, None, None], np.arctan2(sgn * num, sgn * den))
    s6 = np.where(sing, np.sin(q6_ref)[:, None, None, None], sgn * num / hs)
    c6 = np.where(sing, np.cos(q6_ref)[:, None, None, None], sgn * den / hs)
    pp = [p05[k] + d5 * (s6 * x6[k] + c6 * y6[k]) for k in range(3)]
    w0 = [c5 * (c6 * x6[k] - s6 * y6[k]) - s5 * z6[k] for k in range(3)]
    px = c1 * pp[0] + s1 * pp[1]
    py = pp[2] - d1
    t234 = np.arctan2(w0[2], c1 * w0[0] + s1 * w0[1])
    c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3)
    ok3 = ok5 & (np.abs(c3) <= 1 + 1e-12)
    c3 = np.clip(c3, -1, 1)
    elbow = np.array([1.0, -1.0])  # elbow flag over axis 3
    t3 = np.arccos(c3) * elbow  # (n, 2, 2, 2)
    s3 = np.sqrt(1.0 - c3 * c3) * elbow
    t2 = np.arctan2(py, px) - np.arctan2(a3 * s3, a2 + a3 * c3)
    t4 = t234 - t2 - t3
    # Joint-major output (6, n·8): what the FK check consumes; all wrapped into (−π, π] (t3, t5
    # and t6 come from arccos/atan2 or the reference, in [−π, π]: −π becomes π).
    Q = np.empty((6, n, 2, 2, 2))
    Q[0], Q[1], Q[2], Q[3], Q[4], Q[5] = _wrap(t1), _wrap(t2), _wrap(t3), _wrap(t4), _wrap(t5), _wrap(t6)
    return Q.reshape(6, n * 8), np.broadcast_to(ok3, (n, 2, 2, 2)).reshape(n, 8)


def fk_nominal(rows: np.ndarray, QT: np.ndarray) -> tuple[list, list]:
    """Forward kinematics of the nominal UR DH chain, multiplied out by hand (joint-major ``QT (6, n)``).

    ``T06 = T01·T14·T46`` with ``R01 = Rz(θ1)Rx(π/2)``, ``R14 = Rz(θ2+θ3+θ4)Rx(π/2)``,
    ``p14 = (a2c2 + a3c23, a2s2 + a3s23, d4)``, ``R46 = Rz(θ5)Rx(−π/2)Rz(θ6)``,
    ``p46 = (−d6s5, d6c5, d5)``. Returns the rows of ``R06`` and ``p06`` as lists of arrays.
    It is a second, independent FK (the catalog model is the compiled chain), used to check
    IK solutions with about half the arithmetic of the generic chain.
    """
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    (c1, c2, c3, c4, c5, c6), (s1, s2, s3, s4, s5, s6) = half_angle_cos_sin(QT)
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
    c234, s234 = c23 * c4 - s23 * s4, s23 * c4 + c23 * s4
    c5c6, c5s6 = c5 * c6, c5 * s6
    R16 = [
        [c234 * c5c6 - s234 * s6, -c234 * c5s6 - s234 * c6, -c234 * s5],
        [s234 * c5c6 + c234 * s6, -s234 * c5s6 + c234 * c6, -s234 * s5],
        [s5 * c6, -s5 * s6, c5],
    ]
    d6s5 = d6 * s5
    p16 = [a2 * c2 + a3 * c23 - d6s5 * c234 + d5 * s234, a2 * s2 + a3 * s23 - d6s5 * s234 - d5 * c234, d4 + d6 * c5]
    R06 = [
        [c1 * R16[0][j] + s1 * R16[2][j] for j in range(3)],
        [s1 * R16[0][j] - c1 * R16[2][j] for j in range(3)],
        R16[1],
    ]
    p06 = [c1 * p16[0] + s1 * p16[2], s1 * p16[0] - c1 * p16[2], d1 + p16[1]]
    return R06, p06


def _residual_nominal(rows: np.ndarray, QT: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error and rotation angle of the 8 branches ``QT (6, n·8)`` against poses ``T (n, 4, 4)``."""
    R, p = fk_nominal(rows, QT.reshape(6, -1, 8))
    dp2 = sum((p[i] - T[:, i, 3, None]) ** 2 for i in range(3))
    dr2 = sum((R[i][j] - T[:, i, j, None]) ** 2 for i in range(3) for j in range(3))
    return np.sqrt(dp2).reshape(-1), 2.0 * np.arcsin(np.minimum(np.sqrt(dr2).reshape(-1) / np.sqrt(8.0), 1.0))


def ik_all(robot: URRobot, T, q_ref=None, tol: float = 1e-10) -> URIKResult:
    """All closed-form solutions for the pose ``T`` of the robot's tool in ``base``.

    Parameters
    ----------
    robot : URRobot
        A robot from :func:`kinematics.ur.model` (its TCP offset and calibration are honoured).
    T : array_like (..., 4, 4)
        ``T_base_tool``: the tool pose to reach.
    q_ref : array_like (..., 6), optional
        Used for θ6 at the wrist singularity (θ6 free); default 0.
    tol : float
        A solution is valid when FK reaches ``T`` within ``tol`` (m and rad): ``valid``
        is this check and nothing else.

    Notes
    -----
    For a calibrated arm the nominal branches seed Gauss–Newton steps on the calibrated
    chain. Where no branch reaches the pose (calibrated arms near a boundary, or the
    wrist singularity, where θ6 is free and the reference may put the elbow out of
    reach) the branches seed the numerical solver :func:`kinematics.ik.solve`.
    """
    if not isinstance(robot, URRobot):
        raise KinematicsError(
            f"robot {getattr(robot, 'name', robot)!r} is not a UR catalog model "
            "(kinematics.ur.model); use robot.ik for numerical IK"
        )
    c = core()
    if c is not None and q_ref is None and robot.tool == "tool0" and robot.is_nominal:
        got = c.ur_ik_one(robot.nominal_dh, T, tol)  # the latency path of one finite pose as the core takes it
        if got is not None and got[2]:  # some branch valid: the others have been set to 0
            return URIKResult(got[0], got[1])
    T = as_array(T, (4, 4), "target pose")
    shape = T.shape[:-2]
    Tf = T.reshape(-1, 4, 4)
    if robot.tool != "tool0":
        Tf = Tf @ robot.fk(np.zeros(6), frame="tool0", base=robot.tool)  # T_base_tool0 = T_base_tcp · T_tcp_tool0
    q6 = (
        np.zeros(len(Tf))
        if q_ref is None
        else _wrap(np.broadcast_to(np.asarray(q_ref, float)[..., 5], shape).reshape(-1))
    )
    nominal = robot.is_nominal
    c = core()
    if nominal and c is not None:
        q = np.empty((len(Tf), 8, 6))
        valid = np.empty((len(Tf), 8), bool)
        par = threads() if len(Tf) >= 256 else 1
        c.ur_ik(kernel_array(robot.nominal_dh), kernel_array(Tf), kernel_array(q6), tol, q, valid, par)
        none = _unsolved(valid)
        if len(none):  # the kernel zeroed the invalid branches of every other pose
            _rescue(robot, Tf[none], q, q[none].copy(), valid, none, tol)
            rescued = q[none]
            rescued[~valid[none]] = 0.0
            q[none] = rescued
        return URIKResult(q.reshape(shape + (8, 6)), valid.reshape(shape + (8,)))
    rows = robot.nominal_dh if nominal else _closed_form_rows(robot.dh)
    offsets = robot.dh[:, 3, None]
    ch = robot.chain("tool0")
    q = np.empty((len(Tf), 8, 6))
    valid = np.empty((len(Tf), 8), bool)
    seeds = q if nominal else np.empty_like(q)  # the unrefined branches, for the rescue
    for s in range(0, len(Tf), _CHUNK):  # chunks keep the ~40 temporaries per branch in cache
        e = min(len(Tf), s + _CHUNK)
        QT, _ = _solve_nominal(rows, Tf[s:e], q6[s:e])
        if nominal:
            dp, dr = _residual_nominal(rows, QT, Tf[s:e])
        else:
            QT -= offsets  # the closed form solves for θ; the joint value is θ − offset
            seeds[s:e] = QT.T.reshape(-1, 8, 6)
            QT = np.ascontiguousarray(_wrap(newton_refine(ch, QT.T.copy(), np.repeat(Tf[s:e], 8, axis=0), tol=tol)).T)
            dp, dr = ch.residual_joint_major(QT, Tf[s:e], repeat=8)
        v = (dp <= tol) & (dr <= tol)
        flat = q[s:e].reshape(-1, 6)
        for j in range(6):  # six long strided writes beat one transposing copy (6-element inner loops)
            flat[:, j] = QT[j]
        valid[s:e] = v.reshape(-1, 8)
    none = _unsolved(valid)
    if len(none):
        _rescue(robot, Tf[none], q, seeds[none], valid, none, tol)
    q[~valid] = 0.0  # invalid branches read 0, never NaN
    return URIKResult(q.reshape(shape + (8, 6)), valid.reshape(shape + (8,)))


def _unsolved(valid: np.ndarray) -> np.ndarray:
    """Rows of ``valid (n, 8)`` (C-contiguous bools) with no branch set: each row's 8 bytes read as one
    integer (``valid.any(axis=1)``, a reduction over 8 values a row, took 2 ms for 100,000 poses)."""
    return np.flatnonzero(valid.view(np.uint64).reshape(-1) == 0)


def _beyond_reach(ch, targets: np.ndarray, tol: float) -> np.ndarray:
    """Poses whose position no configuration of the chain ``ch`` reaches within ``tol``: farther
    from ``t(C0)`` than :meth:`Chain.reach` (it holds for every calibration)."""
    far = np.linalg.norm(targets[:, :3, 3] - ch.consts[0, :3, 3], axis=1)
    return far > ch.reach() * (1 + 1e-12) + tol


def _search(robot: URRobot, targets: np.ndarray, start: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Candidates ``(n, 64, 6)`` for ``targets`` and which of them reach (the search of :func:`_rescue`,
    10-50 ms a pose): the closed form with eight θ6 refined by Gauss–Newton, then the numerical
    solver seeded by ``start`` for what is left."""
    n = len(targets)
    ch = robot.chain("tool0")
    refs = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    rows_cf = _closed_form_rows(robot.dh)
    seeds = np.stack(
        [(_solve_nominal(rows_cf, targets, np.full(n, r))[0] - robot.dh[:, 3, None]).T.reshape(n, 8, 6) for r in refs],
        1,
    ).reshape(n, 64, 6)
    many = np.repeat(targets, 64, axis=0)
    cand = _wrap(newton_refine(ch, seeds.reshape(-1, 6), many, tol=tol))
    dp, dr = ch.residual(cand, targets, repeat=64)
    ok = ((dp <= tol) & (dr <= tol)).reshape(n, 64)
    cand = cand.reshape(n, 64, 6)
    left = ~ok.any(1)
    if left.any():
        from kinematics.ik import solve

        idx = np.flatnonzero(left)
        res = solve(
            robot,
            np.repeat(targets[idx], 8, axis=0),
            q0=start[idx].reshape(-1, 6),
            frame="tool0",
            tol_position=tol,
            tol_rotation=tol,
            restarts=4,
            seeds=2,
            max_iter=400,
        )
        # LM stalls just short of the tolerance where the Jacobian is ill-conditioned; Gauss–Newton
        # from where it stopped finishes the job (it converges there, only slowly)
        polished = newton_refine(ch, res.q, np.repeat(targets[idx], 8, axis=0), tol=tol, iterations=60)
        sol = _wrap(polished).reshape(len(idx), 8, 6)
        dp, dr = ch.residual(sol.reshape(-1, 6), targets[idx], repeat=8)  # wrapping moved nothing: check again
        good = ((dp <= tol) & (dr <= tol)).reshape(len(idx), 8)
        cand[idx, :8] = sol
        ok[idx, :8] = good
    return cand, ok


def _rescue(
    robot: URRobot,
    targets: np.ndarray,
    q: np.ndarray,
    start: np.ndarray,
    valid: np.ndarray,
    rows: np.ndarray,
    tol: float,
) -> None:
    """Solve the poses ``rows`` that no branch reached, in place.

    Poses beyond the chain's reach (:func:`_beyond_reach`) stay unsolved. For the others, the
    closed form again with eight values of θ6 (at the wrist singularity θ6 is free on the
    nominal arm, and the calibrated solution lies near one of them), each refined by
    Gauss–Newton; what is left goes to the numerical solver seeded by the branches.
    """
    near = ~_beyond_reach(robot.chain("tool0"), targets, tol)  # the others stay unsolved
    if not near.all():
        targets, start, rows = targets[near], start[near], rows[near]
    if len(rows) == 0:
        return
    cand, ok = _search(robot, targets, start, tol)
    for i, r in enumerate(rows):  # few poses: place up to 8 distinct solutions in the branch slots
        found = cand[i][ok[i]]
        if len(found):
            found = found[np.unique(np.round(found, 9), axis=0, return_index=True)[1]][:8]
            q[r, : len(found)] = found
            valid[r, : len(found)] = True
