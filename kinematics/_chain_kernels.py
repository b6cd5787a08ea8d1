"""Compiled evaluation of a :class:`~kinematics.chain.Chain` (numba, extra ``fast``).

The chain is ``C0·Z1(v1)·C1 ··· Zm(vm)·Cm`` (see :mod:`kinematics.chain`), packed into one
float array so that a call passes few arguments. Batches run in blocks of configurations
in column form: the sine and cosine are a branch-free polynomial (fdlibm's kernels after a
three-part Cody–Waite reduction, accurate to ~1 ulp for |v| < 1e5) that the compiler turns
into SIMD code, where ``math.sin`` would stay one call per angle. Above a threshold the
blocks run on all cores. The numpy path of :mod:`kinematics.chain` is the fallback and the
cross-check (tested equal to 1e-14).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._threads import split_run

BLOCK = 256  # configurations per block: the columns of one block stay in L1
PARALLEL = 10_000  # below this, one thread (a parallel launch costs more than it saves)

_2_PI = 0.63661977236758134308  # 2/π
_P1 = 1.57079632673412561417e00  # π/2 in three parts (fdlibm): the products with k are exact
_P2 = 6.07710050630396597660e-11
_P3 = 2.02226624879595063154e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
BIG = 1e5  # beyond this the reduction above loses digits: such angles take math.sin/cos


@njit(cache=True, inline="always")
def _sincos(x):
    k = math.floor(x * _2_PI + 0.5)
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cs = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    q = k - 4.0 * math.floor(k * 0.25)  # the quadrant, 0..3
    odd = q == 1.0 or q == 3.0
    s = cs if odd else sn
    c = sn if odd else cs
    if q >= 2.0:
        s = -s
    if q == 1.0 or q == 2.0:
        c = -c
    return c, s


@njit(cache=True)
def sincos_array(v, c, s):
    """cos and sin of ``v`` into ``c`` and ``s`` (any length), the kernels' own method."""
    for i in range(len(v)):
        x = v[i]
        if abs(x) < BIG:
            c[i], s[i] = _sincos(x)
        else:
            c[i], s[i] = math.cos(x), math.sin(x)


def pack(ch) -> np.ndarray:
    """One float array: m, then per joint (revolute, index, mult, offset), then C0..Cm as 3×4 rows."""
    m = len(ch.revolute)
    head = np.empty(1 + 4 * m)
    head[0] = m
    head[1::4] = ch.revolute
    head[2::4] = ch.index
    head[3::4] = ch.mult
    head[4::4] = ch.offset
    return np.ascontiguousarray(np.concatenate([head, ch.consts[:, :3, :].reshape(-1)]))


@njit(cache=True, inline="always")
def _const(P, m, k, r, j):
    return P[1 + 4 * m + 12 * k + 4 * r + j]


@njit(cache=True)
def _block(q, P, n0, n1, out, axes, a0=0):
    """Rows ``n0:n1`` of ``q (n, dof)`` → ``out (n, 4, 4)``; with ``axes`` (not empty) each joint's z axis
    and origin in the chain's first frame (for the Jacobian), row ``n0 + b`` at ``axes[n0 + b - a0]``."""
    m = int(P[0])
    nb = n1 - n0
    T = np.empty((12, nb))
    c = np.empty(nb)
    s = np.empty(nb)
    v = np.empty(nb)
    for r in range(3):
        for j in range(4):
            cv = _const(P, m, 0, r, j)
            for b in range(nb):
                T[4 * r + j, b] = cv
    want_axes = axes.shape[0] > 0
    for k in range(m):
        rev = P[1 + 4 * k] > 0.5
        idx = int(P[2 + 4 * k])
        mult, off = P[3 + 4 * k], P[4 + 4 * k]
        for b in range(nb):
            v[b] = q[n0 + b, idx] * mult + off
        if want_axes:
            for b in range(nb):
                for r in range(3):
                    axes[n0 + b - a0, k, 0, r] = T[4 * r + 2, b]
                    axes[n0 + b - a0, k, 1, r] = T[4 * r + 3, b]
        if rev:
            big = False
            for b in range(nb):
                if abs(v[b]) >= BIG:
                    big = True
            if big:
                for b in range(nb):
                    c[b], s[b] = math.cos(v[b]), math.sin(v[b])
            else:
                for b in range(nb):  # branch-free body: vectorized by the compiler
                    c[b], s[b] = _sincos(v[b])
            for r in range(3):
                for b in range(nb):
                    x, y = T[4 * r, b], T[4 * r + 1, b]
                    T[4 * r, b] = x * c[b] + y * s[b]
                    T[4 * r + 1, b] = y * c[b] - x * s[b]
        else:
            for r in range(3):
                for b in range(nb):
                    T[4 * r + 3, b] += T[4 * r + 2, b] * v[b]
        # T ← T · C_{k+1} (C rigid: its last row is 0 0 0 1)
        c00, c01, c02, c03 = (
            _const(P, m, k + 1, 0, 0),
            _const(P, m, k + 1, 0, 1),
            _const(P, m, k + 1, 0, 2),
            _const(P, m, k + 1, 0, 3),
        )
        c10, c11, c12, c13 = (
            _const(P, m, k + 1, 1, 0),
            _const(P, m, k + 1, 1, 1),
            _const(P, m, k + 1, 1, 2),
            _const(P, m, k + 1, 1, 3),
        )
        c20, c21, c22, c23 = (
            _const(P, m, k + 1, 2, 0),
            _const(P, m, k + 1, 2, 1),
            _const(P, m, k + 1, 2, 2),
            _const(P, m, k + 1, 2, 3),
        )
        for r in range(3):
            for b in range(nb):
                x, y, z, w = T[4 * r, b], T[4 * r + 1, b], T[4 * r + 2, b], T[4 * r + 3, b]
                T[4 * r, b] = x * c00 + y * c10 + z * c20
                T[4 * r + 1, b] = x * c01 + y * c11 + z * c21
                T[4 * r + 2, b] = x * c02 + y * c12 + z * c22
                T[4 * r + 3, b] = x * c03 + y * c13 + z * c23 + w
    for b in range(nb):
        o = out[n0 + b]
        for r in range(3):
            for j in range(4):
                o[r, j] = T[4 * r + j, b]
        o[3, 0] = 0.0
        o[3, 1] = 0.0
        o[3, 2] = 0.0
        o[3, 3] = 1.0


@njit(cache=True)
def _block_jacobian(q, P, n0, n1, T, J, dof):
    """Rows ``n0:n1``: poses into ``T`` and Jacobians into ``J``, the joint axes kept in a block scratch."""
    m = int(P[0])
    nb = n1 - n0
    axes = np.empty((nb, m, 2, 3))  # this block's joint axes only: they stay in cache
    _block(q, P, n0, n1, T, axes, n0)
    for b in range(n0, n1):
        for a in range(6):
            for d in range(dof):
                J[b, a, d] = 0.0
        px, py, pz = T[b, 0, 3], T[b, 1, 3], T[b, 2, 3]
        for k in range(m):
            idx = int(P[2 + 4 * k])
            mult = P[3 + 4 * k]
            zx, zy, zz = axes[b - n0, k, 0, 0], axes[b - n0, k, 0, 1], axes[b - n0, k, 0, 2]
            if P[1 + 4 * k] > 0.5:
                dx, dy, dz = px - axes[b - n0, k, 1, 0], py - axes[b - n0, k, 1, 1], pz - axes[b - n0, k, 1, 2]
                J[b, 0, idx] += mult * (zy * dz - zz * dy)
                J[b, 1, idx] += mult * (zz * dx - zx * dz)
                J[b, 2, idx] += mult * (zx * dy - zy * dx)
                J[b, 3, idx] += mult * zx
                J[b, 4, idx] += mult * zy
                J[b, 5, idx] += mult * zz
            else:
                J[b, 0, idx] += mult * zx
                J[b, 1, idx] += mult * zy
                J[b, 2, idx] += mult * zz
    return nb


def jacobian_parallel(q, P, T, J, dof):
    """:func:`jacobian_serial` on slices of the batch, one per thread."""
    split_run(jacobian_serial, len(q), lambda s, e: (q[s:e], P, T[s:e], J[s:e], dof), BLOCK)


@njit(cache=True, nogil=True)
def jacobian_serial(q, P, T, J, dof):
    n = q.shape[0]
    for n0 in range(0, n, BLOCK):
        _block_jacobian(q, P, n0, min(n, n0 + BLOCK), T, J, dof)


@njit(cache=True, nogil=True)
def fk_serial(q, P, out, axes):
    n = q.shape[0]
    for n0 in range(0, n, BLOCK):
        _block(q, P, n0, min(n, n0 + BLOCK), out, axes, n0)  # an int64 a0 (no axes here): the Jacobian's specialization


def fk_parallel(q, P, out, axes):
    """:func:`fk_serial` on slices of the batch, one per thread (``axes`` must be empty)."""
    split_run(fk_serial, len(q), lambda s, e: (q[s:e], P, out[s:e], axes), BLOCK)


@njit(cache=True)
def fk_one(q, P, out):
    """One configuration ``q (dof,)`` → ``out (4, 4)``; returns False when q holds NaN or infinity."""
    return _one(q, P, out, np.empty((0, 6)))


@njit(cache=True)
def jacobian_one(q, P, dof, J, T):
    """One configuration: the geometric Jacobian ``J (6, dof)`` and the pose ``T (4, 4)``; False on NaN/inf."""
    m = int(P[0])
    axes = np.empty((m, 6))
    if not _one(q, P, T, axes):
        return False
    for a in range(6):
        for d in range(dof):
            J[a, d] = 0.0
    px, py, pz = T[0, 3], T[1, 3], T[2, 3]
    for k in range(m):
        idx = int(P[2 + 4 * k])
        mult = P[3 + 4 * k]
        zx, zy, zz = axes[k, 0], axes[k, 1], axes[k, 2]
        if P[1 + 4 * k] > 0.5:
            dx, dy, dz = px - axes[k, 3], py - axes[k, 4], pz - axes[k, 5]
            J[0, idx] += mult * (zy * dz - zz * dy)
            J[1, idx] += mult * (zz * dx - zx * dz)
            J[2, idx] += mult * (zx * dy - zy * dx)
            J[3, idx] += mult * zx
            J[4, idx] += mult * zy
            J[5, idx] += mult * zz
        else:
            J[0, idx] += mult * zx
            J[1, idx] += mult * zy
            J[2, idx] += mult * zz
    return True


@njit(cache=True)
def _one(q, P, out, axes):
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    m = int(P[0])
    want_axes = axes.shape[0] > 0
    t0, t1, t2, t3 = _const(P, m, 0, 0, 0), _const(P, m, 0, 0, 1), _const(P, m, 0, 0, 2), _const(P, m, 0, 0, 3)
    t4, t5, t6, t7 = _const(P, m, 0, 1, 0), _const(P, m, 0, 1, 1), _const(P, m, 0, 1, 2), _const(P, m, 0, 1, 3)
    t8, t9, t10, t11 = _const(P, m, 0, 2, 0), _const(P, m, 0, 2, 1), _const(P, m, 0, 2, 2), _const(P, m, 0, 2, 3)
    for k in range(m):
        if want_axes:  # the joint's z axis and origin, before its motion
            axes[k, 0], axes[k, 1], axes[k, 2], axes[k, 3], axes[k, 4], axes[k, 5] = t2, t6, t10, t3, t7, t11
        v = q[int(P[2 + 4 * k])] * P[3 + 4 * k] + P[4 + 4 * k]
        if P[1 + 4 * k] > 0.5:
            if abs(v) < BIG:
                c, s = _sincos(v)
            else:
                c, s = math.cos(v), math.sin(v)
            t0, t1 = t0 * c + t1 * s, t1 * c - t0 * s
            t4, t5 = t4 * c + t5 * s, t5 * c - t4 * s
            t8, t9 = t8 * c + t9 * s, t9 * c - t8 * s
        else:
            t3 += t2 * v
            t7 += t6 * v
            t11 += t10 * v
        base = 1 + 4 * m + 12 * (k + 1)
        c00, c01, c02, c03 = P[base], P[base + 1], P[base + 2], P[base + 3]
        c10, c11, c12, c13 = P[base + 4], P[base + 5], P[base + 6], P[base + 7]
        c20, c21, c22, c23 = P[base + 8], P[base + 9], P[base + 10], P[base + 11]
        t0, t1, t2, t3 = (
            t0 * c00 + t1 * c10 + t2 * c20,
            t0 * c01 + t1 * c11 + t2 * c21,
            t0 * c02 + t1 * c12 + t2 * c22,
            t0 * c03 + t1 * c13 + t2 * c23 + t3,
        )
        t4, t5, t6, t7 = (
            t4 * c00 + t5 * c10 + t6 * c20,
            t4 * c01 + t5 * c11 + t6 * c21,
            t4 * c02 + t5 * c12 + t6 * c22,
            t4 * c03 + t5 * c13 + t6 * c23 + t7,
        )
        t8, t9, t10, t11 = (
            t8 * c00 + t9 * c10 + t10 * c20,
            t8 * c01 + t9 * c11 + t10 * c21,
            t8 * c02 + t9 * c12 + t10 * c22,
            t8 * c03 + t9 * c13 + t10 * c23 + t11,
        )
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = t0, t1, t2, t3
    out[1, 0], out[1, 1], out[1, 2], out[1, 3] = t4, t5, t6, t7
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = t8, t9, t10, t11
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0
    return True
