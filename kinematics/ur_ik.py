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

from frames._checks import as_array
from frames.rotations import pose_error

from .errors import KinematicsError

__all__ = ["URIKResult", "ik_all"]


class URIKResult(NamedTuple):
    q: np.ndarray      #: (..., 8, 6) joint solutions in (−π, π]; 0 where not valid
    valid: np.ndarray  #: (..., 8) bool


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.where(a <= -np.pi, a + 2 * np.pi, np.where(a > np.pi, a - 2 * np.pi, a))


def _nominal(rows: np.ndarray) -> bool:
    d, a, al, off = rows.T
    ref = np.array([np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0])
    return (np.all(np.abs(off) < 1e-15) and np.all(np.abs(al - ref) < 1e-15) and abs(a[0]) + abs(a[3])
            + abs(a[4]) + abs(a[5]) < 1e-15 and abs(d[1]) + abs(d[2]) < 1e-15)


def _solve_nominal(rows: np.ndarray, T: np.ndarray, q6_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidates ``(n, 8, 6)`` and a mask of branches where the formulas are defined."""
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    n = T.shape[0]
    R, p = T[:, :3, :3], T[:, :3, 3]
    p05 = p - d6 * R[:, :, 2]
    r = np.hypot(p05[:, 0], p05[:, 1])
    ok1 = r >= abs(d4) * (1 - 1e-14)
    phi = np.arccos(np.clip(d4 / np.where(r > 0, r, 1.0), -1, 1))
    psi = np.arctan2(p05[:, 1], p05[:, 0])
    q = np.zeros((n, 2, 2, 2, 6))  # [shoulder][wrist][elbow]
    ok = np.zeros((n, 2, 2, 2), bool)
    for i, sgn1 in enumerate((1.0, -1.0)):
        t1 = psi + sgn1 * phi + np.pi / 2
        s1, c1 = np.sin(t1), np.cos(t1)
        c5p = (p[:, 0] * s1 - p[:, 1] * c1 - d4) / d6   # cos θ5 from the position
        ok5 = ok1 & (np.abs(c5p) <= 1 + 1e-9)
        # The rotation gives cos θ5 and |sin θ5| directly; atan2 of both stays exact near θ5 = 0,
        # where arccos of the position formula loses half the digits.
        num = -(R[:, 0, 1] * s1 - R[:, 1, 1] * c1)
        den = R[:, 0, 0] * s1 - R[:, 1, 0] * c1
        c5 = R[:, 0, 2] * s1 - R[:, 1, 2] * c1
        t5a = np.arctan2(np.hypot(num, den), c5)
        for j, sgn5 in enumerate((1.0, -1.0)):
            t5 = sgn5 * t5a
            s5 = np.sin(t5)
            sing = np.abs(s5) < 1e-12  # wrist singular: θ6 is free, keep the reference
            sg = np.where(s5 < 0, -1.0, 1.0)
            t6 = np.where(sing, q6_ref, np.arctan2(sg * num, sg * den))
            # T14 = T01⁻¹ · T06 · T56⁻¹ · T45⁻¹, written out for the planar problem.
            T14 = _t14(T, t1, t5, t6, d1, d5, d6)
            px, py = T14[:, 0, 3], T14[:, 1, 3]
            c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3)
            ok3 = ok5 & (np.abs(c3) <= 1 + 1e-12)
            t3a = np.arccos(np.clip(c3, -1, 1))
            for k, sgn3 in enumerate((1.0, -1.0)):
                t3 = sgn3 * t3a
                t2 = np.arctan2(py, px) - np.arctan2(a3 * np.sin(t3), a2 + a3 * np.cos(t3))
                t234 = np.arctan2(T14[:, 1, 0], T14[:, 0, 0])
                t4 = t234 - t2 - t3
                q[:, i, j, k] = np.stack([t1, t2, t3, t4, t5, t6], -1)
                ok[:, i, j, k] = ok3
    return _wrap(q.reshape(n, 8, 6)), ok.reshape(n, 8)


def _dh(d, a, alpha, theta) -> np.ndarray:
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    n = np.shape(theta)[0]
    T = np.zeros((n, 4, 4))
    T[:, 0] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    T[:, 1] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    T[:, 2, 1], T[:, 2, 2], T[:, 2, 3] = sa, ca, d
    T[:, 3, 3] = 1.0
    return T


def _inv(T: np.ndarray) -> np.ndarray:
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[:, :3, :3], -1, -2)
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -(Rt @ T[:, :3, 3:])[..., 0]
    out[:, 3, 3] = 1
    return out


def _t14(T, t1, t5, t6, d1, d5, d6):
    T01 = _dh(d1, 0.0, np.pi / 2, t1)
    T45 = _dh(d5, 0.0, -np.pi / 2, t5)
    T56 = _dh(d6, 0.0, 0.0, t6)
    return _inv(T01) @ T @ _inv(T56) @ _inv(T45)


def ik_all(name_or_model, T, q_ref=None, tol: float = 1e-10) -> URIKResult:
    """All closed-form solutions for the pose ``T`` of the robot's tool in ``base``.

    Parameters
    ----------
    name_or_model : str or Robot
        A catalog name (``"ur5e"``) or a robot from :func:`kinematics.ur.model`
        (its TCP offset and calibration are honoured).
    T : array_like (..., 4, 4)
    q_ref : array_like (..., 6), optional
        Used for θ6 at the wrist singularity (θ6 free); default 0.
    tol : float
        A solution is valid when FK reaches ``T`` within ``tol`` (m and rad).
    """
    from . import ur
    robot = ur.model(name_or_model) if isinstance(name_or_model, str) else name_or_model
    rows = getattr(robot, "ur_dh", None)
    if rows is None:
        raise KinematicsError(f"robot {robot.name!r} is not a UR catalog model; use robot.ik for numerical IK")
    T = as_array(T, (4, 4), "target pose")
    shape = T.shape[:-2]
    Tf = T.reshape(-1, 4, 4)
    if robot.tool != "tool0":
        Tf = Tf @ robot.fk(np.zeros(6), frame="tool0", base=robot.tool)  # T_base_tool0 = T_base_tcp · T_tcp_tool0
    q6 = np.zeros(len(Tf)) if q_ref is None else np.broadcast_to(
        np.asarray(q_ref, float)[..., 5], shape).reshape(-1)
    nominal = _nominal(rows)
    base_rows = rows if nominal else ur.dh_params(robot.ur_model)
    q, ok = _solve_nominal(base_rows, Tf, q6)
    flatq = q.reshape(-1, 6)
    target = np.repeat(Tf, 8, axis=0)
    if not nominal:
        from .ik import newton_refine
        flatq = newton_refine(robot, flatq, target, frame="tool0", iterations=8)
        flatq = _wrap(flatq)
    got = robot.fk(flatq, frame="tool0")
    dp, dr = pose_error(got, target)
    valid = ok.reshape(-1) & (dp <= tol) & (dr <= tol)
    flatq = np.where(valid[:, None], flatq, 0.0)
    return URIKResult(flatq.reshape(shape + (8, 6)), valid.reshape(shape + (8,)))
