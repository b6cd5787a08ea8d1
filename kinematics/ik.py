"""Numerical inverse kinematics for any robot: batched Levenberg–Marquardt with limits and restarts.

The error of a pose is ``e = [p* − p, log(R*·Rᵀ)]`` in the base frame, which
the geometric Jacobian maps from joint velocities to first order. Each step
solves ``(JᵀJ + λ·diag(JᵀJ) + μI)·Δq = Jᵀe`` for every target at once; λ
shrinks after an improving step and grows after a failing one (the step is
then rejected). Steps are projected onto the joint limits. Targets that have
not converged after ``max_iter`` steps restart from random configurations
within the limits, up to ``restarts`` times.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from frames._checks import as_array
from frames.rotations import _matrix_to_quat, _quat_to_rotvec

__all__ = ["IKResult", "solve", "newton_refine"]


class IKResult(NamedTuple):
    q: np.ndarray  #: (..., dof) best joint values found
    success: np.ndarray  #: (...) bool: both errors within tolerance
    position_error: np.ndarray  #: (...) metres
    rotation_error: np.ndarray  #: (...) radians
    iterations: np.ndarray  #: (...) steps taken (over all restarts)


_I = ([2, 0, 1], [1, 2, 0])
_J = ([1, 2, 0], [2, 0, 1])


def _error(T: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``(n, 6)``: position error, then the rotation vector of ``R*·Rᵀ`` (few numpy calls: hot loop)."""
    e = np.empty(T.shape[:-2] + (6,))
    np.subtract(target[..., :3, 3], T[..., :3, 3], out=e[..., :3])
    dR = np.einsum("...ik,...jk->...ij", target[..., :3, :3], T[..., :3, :3])
    v = 0.5 * (dR[..., _I[0], _I[1]] - dR[..., _J[0], _J[1]])  # sinθ · axis
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    c = 0.5 * (np.einsum("...ii->...", dR) - 1.0)
    f = np.divide(np.arctan2(s, c), s, out=np.ones_like(s), where=s > 0)  # θ / sinθ (→ 1 as θ → 0)
    np.multiply(v, f[..., None], out=e[..., 3:])
    if c.min(initial=1.0) < -0.99:
        far = (c < -0.99) & (s < 0.1)  # near π the axis from sinθ is inaccurate: use the quaternion
        if far.any():
            e[far, 3:] = _quat_to_rotvec(_matrix_to_quat(dR[far]))
    return e


def _sample(robot, n: int, rng) -> np.ndarray:
    return rng.uniform(*robot.sampling_limits(), size=(n, robot.dof))


def newton_refine(chain, q: np.ndarray, target: np.ndarray, tol: float = 1e-10, iterations: int = 30) -> np.ndarray:
    """Gauss–Newton steps for seeds already close to a solution, each row until it converges.

    ``chain`` is a compiled :class:`~kinematics.chain.Chain`; ``q (n, dof)``, ``target (n, 4, 4)``.
    A row stops once both errors are within ``tol / 4``, once its squared error exceeds 1
    (hopeless: left for a damped solver) or after ``iterations`` steps.
    """
    q = q.copy()
    active = np.arange(len(q))
    T = np.empty((len(q), 4, 4))
    tol2 = (0.25 * tol) ** 2
    for it in range(iterations + 1):
        if not len(active):
            break
        J = chain.jacobian(q[active], pose_out=T[: len(active)])
        e = _error(T[: len(active)], target[active])
        sq = np.einsum("nij,nij->ni", e.reshape(-1, 2, 3), e.reshape(-1, 2, 3))
        going = ~(sq <= tol2).all(1) & (sq.sum(1) < 1.0)
        active, J, e = active[going], J[going], e[going]
        if len(active) and it < iterations:  # the last pass only checks the last step
            q[active] += _pinv_step(J, e)
    return q


def _pinv_step(J: np.ndarray, e: np.ndarray, mu: float = 1e-12) -> np.ndarray:
    JT = np.swapaxes(J, -1, -2)
    A = JT @ J + mu * np.eye(J.shape[-1])
    return np.linalg.solve(A, (JT @ e[..., None]))[..., 0]


def _keep_best(group, q, cost, conv, best_q, best_cost, solved) -> None:
    """Per target keep the best run (a converged one first); mark converged targets solved."""
    order = np.lexsort((cost, ~conv, group))
    first = order[np.r_[True, group[order][1:] != group[order][:-1]]]
    g = group[first]
    upd = (cost[first] < best_cost[g]) | conv[first]
    best_q[g[upd]], best_cost[g[upd]] = q[first[upd]], cost[first[upd]]
    solved[g[conv[first]]] = True


def _lm_single(
    ch,
    target: np.ndarray,
    q: np.ndarray,
    lo,
    hi,
    tol2: tuple[float, float],
    max_iter: int,
    lam0: float,
    factor: float,
    respect_limits: bool,
):
    """The same LM for one target and one start, with plain-float bookkeeping (latency path)."""
    tg = target[None]
    T, Tn = np.empty((1, 4, 4)), np.empty((1, 4, 4))
    J = ch.jacobian(q[None], pose_out=T)[0]
    e = _error(T, tg)[0]
    cost = float(e @ e)
    lam, steps = lam0, 0
    d = q.shape[0] + 1
    if float(e[:3] @ e[:3]) <= tol2[0] and float(e[3:] @ e[3:]) <= tol2[1]:
        return q, e, True, 0  # the start already solves it
    for steps in range(1, max_iter + 1):
        A = J.T @ J
        A.flat[::d] *= 1.0 + lam
        A.flat[::d] += 1e-12
        qn = q + np.linalg.solve(A, J.T @ e)
        if respect_limits:
            np.minimum(np.maximum(qn, lo, out=qn), hi, out=qn)
        Jn = ch.jacobian(qn[None], pose_out=Tn)[0]
        en = _error(Tn, tg)[0]
        cn = float(en @ en)
        if cn < cost:
            q, J, e, cost = qn, Jn, en, cn
            lam = max(lam / factor, 1e-9)
            if float(e[:3] @ e[:3]) <= tol2[0] and float(e[3:] @ e[3:]) <= tol2[1]:
                return q, e, True, steps
        else:
            lam *= factor
            if lam >= 1e6:
                break
    return q, e, False, steps


def solve(
    robot,
    T_target,
    q0=None,
    *,
    frame: str | None = None,
    tol_position: float = 1e-10,
    tol_rotation: float = 1e-10,
    max_iter: int = 60,
    restarts: int = 20,
    seed: int = 0,
    respect_limits: bool = True,
    seeds: int | None = None,
    lam0: float = 0.1,
    factor: float = 2.0,
) -> IKResult:
    """Joint values putting ``frame`` (default the tool) at ``T_target (..., 4, 4)`` in the base.

    Parameters
    ----------
    q0 : array_like (..., dof), optional
        Start configuration(s); the middle of the limits when omitted. A start
        outside the limits is moved onto them (it is only a guess; targets and
        results are never clipped).
    respect_limits : bool
        Keep every iterate inside the joint limits (default). A solution is only
        reported successful when it satisfies them.
    seeds : int, optional
        After the first attempt from ``q0``, each restart runs this many random
        starts side by side per target; a target stops as soon as one converges.
        Default: 4 for a handful of targets, 1 for large batches.
    restarts : int
        Rounds of fresh random starts for targets not yet solved.
    """
    target = as_array(T_target, (4, 4), "IK target")
    shape = target.shape[:-2]
    tg = target.reshape(-1, 4, 4)
    n, dof = len(tg), robot.dof
    k = seeds if seeds is not None else (4 if n <= 4 else 1)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    mid = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
    start = (
        np.broadcast_to(mid, (n, dof))
        if q0 is None
        else np.broadcast_to(robot.check_q(q0), shape + (dof,)).reshape(n, dof)
    )
    if respect_limits:
        start = np.clip(start, lo, hi)  # the starting guess only; user targets are never altered
    ch = robot.chain(frame)

    best_q = start.copy()
    best_cost = np.full(n, np.inf)
    solved = np.zeros(n, bool)
    iters = np.zeros(n, int)
    first = 0
    if n == 1:  # one target: the first attempt runs the lean single-run loop
        q1, e1, ok1, st1 = _lm_single(
            ch,
            tg[0],
            start[0].copy(),
            lo,
            hi,
            (tol_position**2, tol_rotation**2),
            max_iter,
            lam0,
            factor,
            respect_limits,
        )
        if ok1:  # iterates stay within the limits, so this is a success as it stands
            return IKResult(
                q1.reshape(shape + (dof,)),
                np.full(shape, True),
                np.full(shape, np.linalg.norm(e1[:3])),
                np.full(shape, np.linalg.norm(e1[3:])),
                np.full(shape, st1),
            )
        best_q[0], best_cost[0], iters[0], first = q1, float(e1 @ e1), st1, 1
    rng = np.random.default_rng(seed)
    for attempt in range(first, restarts + 1):
        todo = np.flatnonzero(~solved)
        if not len(todo):
            break
        kk = 1 if attempt == 0 else k  # first q0 alone (usually enough), then k random starts
        group = np.repeat(todo, kk)  # target of each run
        q = start[todo].copy() if attempt == 0 else _sample(robot, len(group), rng)
        T = np.empty((len(group), 4, 4))
        J = ch.jacobian(q, pose_out=T)
        tgg = tg[group]
        e = _error(T, tgg)
        cost = np.einsum("ij,ij->i", e, e)
        lam = np.full(len(group), lam0)
        tol2 = np.array([tol_position**2, tol_rotation**2])
        steps = 0
        # The loop is written for few numpy calls: with one target it is call overhead, not arithmetic.
        for _ in range(max_iter):
            A = np.einsum("nki,nkj->nij", J, J)
            A.reshape(len(A), -1)[:, :: dof + 1] *= (1.0 + lam)[:, None]  # LM: scale the diagonal by 1 + λ
            A.reshape(len(A), -1)[:, :: dof + 1] += 1e-12
            qn = q + np.linalg.solve(A, np.einsum("nki,nk->ni", J, e)[..., None])[..., 0]
            if respect_limits:
                np.minimum(np.maximum(qn, lo, out=qn), hi, out=qn)
            Tn = np.empty_like(T)
            Jn = ch.jacobian(qn, pose_out=Tn)
            en = _error(Tn, tgg)
            cn = np.einsum("ij,ij->i", en, en)
            better = cn < cost
            if better.all():
                q, J, e, cost = qn, Jn, en, cn
                lam = np.maximum(lam / factor, 1e-9)
            else:
                q[better], J[better], e[better], cost[better] = qn[better], Jn[better], en[better], cn[better]
                lam = np.where(better, np.maximum(lam / factor, 1e-9), lam * factor)
            steps += 1
            sq = np.einsum("nij,nij->ni", e.reshape(-1, 2, 3), e.reshape(-1, 2, 3))
            conv = (sq <= tol2).all(1)
            stuck = lam >= 1e6
            if conv.any() or stuck.any():
                iters += np.bincount(group, weights=np.full(len(group), steps), minlength=n).astype(int)
                steps = 0
                _keep_best(group, q, cost, conv, best_q, best_cost, solved)
                keep = ~solved[group] & ~stuck
                group, q, J, e, cost, lam, T = group[keep], q[keep], J[keep], e[keep], cost[keep], lam[keep], T[keep]
                tgg = tgg[keep]
                if not len(group):
                    break
        if len(group):  # runs that used up max_iter: record their best before restarting
            iters += np.bincount(group, weights=np.full(len(group), steps), minlength=n).astype(int)
            _keep_best(group, q, cost, np.zeros(len(group), bool), best_q, best_cost, solved)
    Tb = ch.fk(best_q)
    eb = _error(Tb, tg)
    pe, re = np.linalg.norm(eb[:, :3], axis=1), np.linalg.norm(eb[:, 3:], axis=1)
    ok = (pe <= tol_position) & (re <= tol_rotation)
    if respect_limits:
        ok &= np.all((best_q >= lo) & (best_q <= hi), axis=1)
    return IKResult(
        best_q.reshape(shape + (dof,)), ok.reshape(shape), pe.reshape(shape), re.reshape(shape), iters.reshape(shape)
    )
