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

from frames.backend import core, kernel_array, threads
from frames.checks import as_array
from frames.rotations import matrix_to_quat, quat_to_rotvec

__all__ = ["IKResult", "solve", "newton_refine"]


class IKResult(NamedTuple):
    q: np.ndarray  #: (..., dof) best joint values found
    success: np.ndarray  #: (...) bool: both errors within tolerance
    position_error: np.ndarray  #: (...) metres
    rotation_error: np.ndarray  #: (...) radians
    iterations: np.ndarray  #: (...) steps taken (over all restarts)
    free: np.ndarray | None = None  #: (...) bool: successful and collision-free (only with ``scene=``)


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
            e[far, 3:] = quat_to_rotvec(matrix_to_quat(dR[far]))
    return e


def _sample(robot, n: int, rng) -> np.ndarray:
    return rng.uniform(*robot.sampling_limits(), size=(n, robot.dof))


def newton_refine(chain, q: np.ndarray, target: np.ndarray, tol: float = 1e-10, iterations: int = 30) -> np.ndarray:
    """Gauss–Newton steps for seeds already close to a solution, each row until it converges.

    ``chain`` is a compiled :class:`~kinematics.chain.Chain`; ``q (n, dof)``, ``target (n, 4, 4)``.
    A row stops once both errors are within ``tol / 4``, once its squared error exceeds 1
    (hopeless: left for a damped solver) or after ``iterations`` steps.

    Parameters
    ----------
    chain : Chain
    q : ndarray, shape (n, dof)
        Seeds.
    target : ndarray, shape (n, 4, 4)
    tol : float
    iterations : int

    Returns
    -------
    ndarray, shape (n, dof)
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


def lm_step(J: np.ndarray, e: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """One Levenberg–Marquardt step per run: ``(JᵀJ + λ·diag(JᵀJ) + μI)·Δq = Jᵀe``.

    ``J (n, 6, dof)``, ``e (n, 6)``, ``lam (n,)`` → ``Δq (n, dof)``; ``μ = 1e-12`` keeps
    the system solvable at singular configurations.
    """
    d = J.shape[-1]
    A = np.einsum("nki,nkj->nij", J, J)
    diag = A.reshape(len(A), -1)[:, :: d + 1]
    diag *= (1.0 + lam)[:, None]
    diag += 1e-12  # diag is a view of A's diagonal
    return np.linalg.solve(A, np.einsum("nki,nk->ni", J, e)[..., None])[..., 0]


def lm_update(cost: np.ndarray, new_cost: np.ndarray, lam: np.ndarray, factor: float) -> tuple[np.ndarray, np.ndarray]:
    """Accept the steps that lower the cost; λ shrinks by ``factor`` after those, grows after the others."""
    better = new_cost < cost
    return better, np.where(better, np.maximum(lam / factor, 1e-9), lam * factor)


class _Runs(NamedTuple):
    q: np.ndarray  # (m, dof) final iterate of each run
    cost: np.ndarray  # (m,) |e|²
    converged: np.ndarray  # (m,) bool
    steps: np.ndarray  # (m,) int


def _lm_runs(
    ch,
    targets: np.ndarray,
    q: np.ndarray,
    lo,
    hi,
    tol2: np.ndarray,
    max_iter: int,
    lam0: float,
    factor: float,
    respect_limits: bool,
    group: np.ndarray | None = None,
    solved=None,
    w: np.ndarray | None = None,
) -> _Runs:
    """Independent LM runs side by side, one per row of ``q``; each stops when it converges,
    when its λ reaches 1e6 (stuck), or after ``max_iter`` steps. With ``group`` (the target of
    each run) and ``solved``, the runs of a target stop as soon as one of them converges."""
    m = len(q)
    out_q, out_cost = q.copy(), np.full(m, np.inf)
    out_conv, out_steps = np.zeros(m, bool), np.zeros(m, int)
    act = np.arange(m)
    T = np.empty((m, 4, 4))
    J = ch.jacobian(q, pose_out=T)
    e = _error(T, targets)
    _weigh(J, e, w)
    cost = np.einsum("ij,ij->i", e, e)
    lam = np.full(m, lam0)
    q = q.copy()
    for step in range(max_iter + 1):
        sq = np.einsum("nij,nij->ni", e.reshape(-1, 2, 3), e.reshape(-1, 2, 3))
        conv = (sq <= tol2).all(1)
        stop = conv | (lam >= 1e6) | (step == max_iter)
        if group is not None and solved is not None and conv.any():
            solved[group[act[conv]]] = True
            stop |= solved[group[act]]
        if stop.any():  # record the runs that end here; carry on with the others
            done = act[stop]
            out_q[done], out_cost[done], out_conv[done], out_steps[done] = q[stop], cost[stop], conv[stop], step
            keep = ~stop
            act, q, J, e, cost, lam, targets = (
                act[keep],
                q[keep],
                J[keep],
                e[keep],
                cost[keep],
                lam[keep],
                targets[keep],
            )
            if not len(act):
                break
        qn = q + lm_step(J, e, lam)
        if respect_limits:
            np.minimum(np.maximum(qn, lo, out=qn), hi, out=qn)
        Tn = np.empty((len(qn), 4, 4))
        Jn = ch.jacobian(qn, pose_out=Tn)
        en = _error(Tn, targets)
        _weigh(Jn, en, w)
        cn = np.einsum("ij,ij->i", en, en)
        better, lam = lm_update(cost, cn, lam, factor)
        q[better], J[better], e[better], cost[better] = qn[better], Jn[better], en[better], cn[better]
    return _Runs(out_q, out_cost, out_conv, out_steps)


def _weights(mask) -> np.ndarray | None:
    """The IK mask as six weights (None for all ones); a clear error for anything else."""
    if mask is None:
        return None
    w = np.asarray(mask, dtype=float)
    if w.shape != (6,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        from kinematics.errors import KinematicsError

        raise KinematicsError(
            f"IK mask must be six finite weights >= 0, not all zero, for (x, y, z, rx, ry, rz); got {mask!r}"
        )
    return None if np.all(w == 1.0) else np.ascontiguousarray(w)


def _weigh(J: np.ndarray, e: np.ndarray, w: np.ndarray | None) -> None:
    """Scale the error's components and the Jacobian's rows by the mask's weights, in place."""
    if w is not None:
        e *= w
        J *= w[:, None]


def _run_options(tol2, max_iter, lam0, factor, respect, w) -> tuple:
    """The compiled runs' options in their order (``core/module.cpp``: ``lm_options``)."""
    return (tol2[0], tol2[1], max_iter, lam0, factor, respect, _NO_WEIGHTS if w is None else w)


def _lm_runs_compiled(ch, targets, q, lo, hi, tol2, max_iter, lam0, factor, respect, w=None) -> _Runs:
    """:func:`_lm_runs` through the compiled core (``core/lm.cpp``), the runs side by side on every core."""
    c = core()
    q = np.array(q, dtype=np.float64, order="C")
    targets = kernel_array(targets)
    lo, hi = kernel_array(np.asarray(lo, dtype=float)), kernel_array(np.asarray(hi, dtype=float))
    m = len(q)
    cost, conv, steps = np.empty(m), np.empty(m, np.bool_), np.empty(m, np.int64)
    c.lm_runs(  # type: ignore[union-attr]
        ch.packed,
        targets,
        q,
        lo,
        hi,
        *_run_options(tol2, max_iter, lam0, factor, respect, w),
        cost,
        conv,
        steps,
        threads() if m > 1 else 1,
    )
    return _Runs(q, cost, conv, steps)


def _solve_one_compiled(
    robot, chain, target, q0, shape, tol2, max_iter, lam0, factor, respect, w=None
) -> tuple[_Runs, float, float]:
    """One target: start, run and errors in one call of the compiled core (``lm_solve_one``): the
    run, and the position and rotation errors of its answer."""
    dof = robot.dof
    start = _NO_START if q0 is None else np.broadcast_to(robot.check_q(q0), shape + (dof,)).reshape(dof)
    q = np.empty(dof)
    lim = np.ascontiguousarray(robot.limits, dtype=float)
    c, ok, st, pe, re = core().lm_solve_one(  # type: ignore[union-attr]
        chain.packed,
        target,
        kernel_array(start),
        lim,
        q,
        *_run_options(tol2, max_iter, lam0, factor, respect, w),
    )
    return _Runs(q[None], np.array([c]), np.array([ok]), np.array([st])), pe, re


def _one_result(run: _Runs, pe: float, re: float, shape: tuple[int, ...]) -> IKResult:
    """The :class:`IKResult` of a converged latency-path run."""
    return IKResult(
        run.q[0].reshape(shape + (len(run.q[0]),)),
        np.asarray(True).reshape(shape),
        np.asarray(pe).reshape(shape),
        np.asarray(re).reshape(shape),
        np.asarray(run.steps[0]).reshape(shape),
    )


_NO_START = np.empty(0)  # lm_solve_one's q0 when the caller gave none
_NO_WEIGHTS = np.empty(0)  # the compiled runs' weights when there is no mask


# The run from the caller's start gets this many times max_iter: it is the likeliest to converge
# (a 7-dof arm's TCP often needs 60-120 steps from q = 0, where restarting at 60 cost 3x the time),
# and on an unreachable target it adds one run to the ~20 random ones.
FIRST_RUN = 2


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
    mask=None,
) -> IKResult:
    """Joint values putting ``frame`` (default the tool) at ``T_target (..., 4, 4)`` in the base.

    Parameters
    ----------
    robot : Robot
    T_target : array_like (..., 4, 4)
        ``T_base_frame`` to reach.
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
        Default: 4 for a handful of targets, 1 for large batches (4 from the third restart on,
        when only the hard targets are left).
    restarts : int
        Rounds of fresh random starts for targets not yet solved.
    mask : array_like (6,), optional
        Weights of the error's components ``(x, y, z, rx, ry, rz)`` in the base frame: the solver
        minimises the weighted error and the tolerances hold for the weighted components, so a
        weight 0 leaves that component free. Position only: ``[1, 1, 1, 0, 0, 0]``; a weight 0.1
        on the rotation trades 1 rad against 0.1 m. Default: all ones.

    Returns
    -------
    IKResult
        ``q (..., dof)``, ``success (...)``, position and rotation errors (unweighted: what the
        answer misses by), steps taken.
    """
    target = as_array(T_target, (4, 4), "IK target")
    shape = target.shape[:-2]
    targets = kernel_array(target.reshape(-1, 4, 4))  # the compiled paths' layout
    n, dof = len(targets), robot.dof
    chain = robot.chain(frame)
    w = _weights(mask)
    tol2 = np.array([tol_position**2, tol_rotation**2])
    first_run = None
    if n == 1 and core() is not None:  # the latency path: start, one run and its check in one compiled call
        first_run, pe1, re1 = _solve_one_compiled(
            robot, chain, targets[0], q0, shape, tol2, FIRST_RUN * max_iter, lam0, factor, respect_limits, w
        )
        if first_run.converged[0]:
            return _one_result(first_run, pe1, re1, shape)
    per_target = seeds if seeds is not None else (4 if n <= 4 else 1)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    finite = np.isfinite(lo) & np.isfinite(hi)  # continuous joints (±inf) start at 0
    mid = np.where(finite, (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)) / 2, 0.0)
    start = (
        np.broadcast_to(mid, (n, dof))
        if q0 is None
        else np.broadcast_to(robot.check_q(q0), shape + (dof,)).reshape(n, dof)
    )
    if respect_limits:
        start = np.clip(start, lo, hi)  # the starting guess only; user targets are never altered
    best_q, best_cost = start.copy(), np.full(n, np.inf)
    solved = np.zeros(n, bool)
    iterations = np.zeros(n, int)
    rng = None
    first = 0
    if first_run is not None:  # the latency path's run from q0 did not converge: restarts follow
        iterations += first_run.steps
        _keep_best(np.zeros(1, int), first_run.q, first_run.cost, first_run.converged, best_q, best_cost, solved)
        first = 1
    for attempt in range(first, restarts + 1):
        todo = np.flatnonzero(~solved)
        if not len(todo):
            break
        # first q0 alone (usually enough), then random starts; the few targets still unsolved after
        # two rounds (a limit-bound arm's hard poses) get four starts a round
        runs_each = 1 if attempt == 0 else (per_target if attempt <= 2 else max(per_target, 4))
        group = np.repeat(todo, runs_each)  # the target of each run
        if attempt and rng is None:
            rng = np.random.default_rng(seed)  # made only when needed: it costs tens of microseconds
        q = start[todo].copy() if attempt == 0 else _sample(robot, len(group), rng)
        steps = FIRST_RUN * max_iter if attempt == 0 else max_iter
        if core() is not None:
            runs = _lm_runs_compiled(chain, targets[group], q, lo, hi, tol2, steps, lam0, factor, respect_limits, w)
        else:
            runs = _lm_runs(
                chain, targets[group], q, lo, hi, tol2, steps, lam0, factor, respect_limits, group, solved.copy(), w
            )
        iterations += np.bincount(group, weights=runs.steps, minlength=n).astype(int)
        _keep_best(group, runs.q, runs.cost, runs.converged, best_q, best_cost, solved)
    T_best = chain.fk(best_q)
    e_best = _error(T_best, targets)
    pe, re = np.linalg.norm(e_best[:, :3], axis=1), np.linalg.norm(e_best[:, 3:], axis=1)
    ew = e_best if w is None else e_best * w  # success: the weighted components within the tolerances
    ok = (np.linalg.norm(ew[:, :3], axis=1) <= tol_position) & (np.linalg.norm(ew[:, 3:], axis=1) <= tol_rotation)
    if respect_limits:
        ok &= np.all((best_q >= lo) & (best_q <= hi), axis=1)
    return IKResult(
        best_q.reshape(shape + (dof,)),
        ok.reshape(shape),
        pe.reshape(shape),
        re.reshape(shape),
        iterations.reshape(shape),
    )
