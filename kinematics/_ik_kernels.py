"""Compiled Levenberg–Marquardt runs for :func:`kinematics.ik.solve` (numba, extra ``fast``).

The same method as the numpy loop of :mod:`kinematics.ik` (one step
``(JᵀJ + λ·diag(JᵀJ) + 1e-12·I)·Δq = Jᵀe``, λ shrinking after a better step and growing
after a worse one, iterates kept inside the limits, the same stopping rules), one run per
start, the runs side by side on all cores.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from frames._backend import key_caches_on_sources

from ._chain_kernels import one
from ._ik_ir import pose_error as _error
from ._ik_ir import solve_spd as _solve_spd
from ._threads import split_run


@njit(cache=True)
def _run(P, dof, G, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect):
    """One LM run from ``q`` (overwritten with the result); returns (cost, converged, steps)."""
    J, T, e = np.empty((6, dof)), np.empty((4, 4)), np.empty(6)
    Jn, Tn, en = np.empty((6, dof)), np.empty((4, 4)), np.empty(6)
    A, g, dq, qn = np.empty((dof, dof)), np.empty(dof), np.empty(dof), np.empty(dof)
    one(q, P, T, J)
    _error(T, G, e)
    cost = 0.0
    for i in range(6):
        cost += e[i] * e[i]
    lam = lam0
    steps = 0
    while True:
        pe = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
        re = e[3] * e[3] + e[4] * e[4] + e[5] * e[5]
        if pe <= tol2p and re <= tol2r:
            return cost, True, steps
        if lam >= 1e6 or steps == max_iter:
            return cost, False, steps
        for i in range(dof):
            gi = 0.0
            for a in range(6):
                gi += J[a, i] * e[a]
            g[i] = gi
            for j in range(dof):
                s = 0.0
                for a in range(6):
                    s += J[a, i] * J[a, j]
                A[i, j] = s
            A[i, i] = A[i, i] * (1.0 + lam) + 1e-12
        if not _solve_spd(A, g, dq):
            return cost, False, steps
        for i in range(dof):
            v = q[i] + dq[i]
            if respect:
                v = min(max(v, lo[i]), hi[i])
            qn[i] = v
        one(qn, P, Tn, Jn)
        _error(Tn, G, en)
        cn = 0.0
        for i in range(6):
            cn += en[i] * en[i]
        steps += 1
        if cn < cost:  # loops: a slice assignment compiles numba's array-copy machinery (seconds)
            for i in range(dof):
                q[i] = qn[i]
                for a in range(6):
                    J[a, i] = Jn[a, i]
            for a in range(6):
                e[a] = en[a]
            cost = cn
            lam = max(lam / factor, 1e-9)
        else:
            lam = lam * factor


@njit(cache=True, nogil=True)
def lm_runs_serial(P, dof, targets, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect, cost, conv, steps):
    """Independent runs, one per row of ``q`` (overwritten)."""
    for r in range(q.shape[0]):
        c, ok, st = _run(P, dof, targets[r], q[r], lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect)
        cost[r], conv[r], steps[r] = c, ok, st


def lm_runs(P, dof, targets, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect, cost, conv, steps):
    """:func:`lm_runs_serial` on slices of the runs, one per thread."""
    split_run(
        lm_runs_serial,
        len(q),
        lambda s, e: (
            P,
            dof,
            targets[s:e],
            q[s:e],
            lo,
            hi,
            tol2p,
            tol2r,
            max_iter,
            lam0,
            factor,
            respect,
            cost[s:e],
            conv[s:e],
            steps[s:e],
        ),
        1,
    )


@njit(cache=True)
def lm_solve_one(P, dof, target, q0, lim, q, tol2p, tol2r, max_iter, lam0, factor, respect):
    """The latency path of one target in one call: the start, one run, the errors of the answer.

    The start is ``q0``, or when ``q0`` is empty the middle of ``lim (dof, 2)`` (0 for a joint
    with an infinite limit), moved onto the limits when ``respect`` (as :func:`kinematics.ik.solve`
    does in numpy). ``q`` receives the answer. Returns (cost, converged, steps, position error,
    rotation error); the errors are those of ``q``'s pose, as :func:`errors` gives them.
    """
    lo, hi = np.empty(dof), np.empty(dof)
    for i in range(dof):
        lo[i], hi[i] = lim[i, 0], lim[i, 1]
        if q0.shape[0] > 0:
            v = q0[i]
        elif math.isfinite(lo[i]) and math.isfinite(hi[i]):
            v = 0.5 * (lo[i] + hi[i])
        else:
            v = 0.0
        q[i] = min(max(v, lo[i]), hi[i]) if respect else v
    cost, ok, steps = _run(P, dof, target, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect)
    T = np.empty((4, 4))
    one(q, P, T, np.empty((0, 0)))
    pe, re = errors(T, target)
    return cost, ok, steps, pe, re


@njit(cache=True)
def lm_run_one(P, dof, target, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect):
    """One run without the parallel launch (the latency path of a single target)."""
    return _run(P, dof, target, q, lo, hi, tol2p, tol2r, max_iter, lam0, factor, respect)


@njit(cache=True)
def errors(T, G):
    """Position error (m) and rotation angle (rad) of ``T`` against ``G``, as :func:`kinematics.ik.solve` reports."""
    e = np.empty(6)
    _error(T, G, e)
    return math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
