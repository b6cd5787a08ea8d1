"""Compiled closed-form UR inverse kinematics (numba, extra ``fast``).

The formulas of :func:`kinematics.ur_ik._solve_nominal` for one pose at a time (8 branches:
shoulder, wrist, elbow), each branch checked with the hand-multiplied UR forward kinematics
of :func:`kinematics.ur_ik.fk_nominal`; batches run on all cores.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._chain_kernels import _sincos
from ._threads import split_run

_PI = math.pi


@njit(cache=True, inline="always")
def _wrap(a):
    return a - 2.0 * _PI * np.round(a / (2.0 * _PI))


@njit(cache=True)
def _one(rows, T, q6_ref, tp2, tr2, Q, V):
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    x0, x1, x2 = T[0, 0], T[1, 0], T[2, 0]
    y0, y1, y2 = T[0, 1], T[1, 1], T[2, 1]
    z0, z1, z2 = T[0, 2], T[1, 2], T[2, 2]
    p0, p1, p2 = T[0, 3], T[1, 3], T[2, 3]
    w0, w1, w2 = p0 - d6 * z0, p1 - d6 * z1, p2 - d6 * z2
    r = math.hypot(w0, w1)
    ok1 = r >= abs(d4) * (1 - 1e-14)
    ratio = d4 / r if r > 0 else d4
    phi = math.acos(min(max(ratio, -1.0), 1.0))
    base = math.atan2(w1, w0)
    b = 0
    for si in range(2):
        t1 = base + (phi if si == 0 else -phi) + _PI / 2
        c1, s1 = _sincos(t1)
        num = -(y0 * s1 - y1 * c1)
        den = x0 * s1 - x1 * c1
        c5r = z0 * s1 - z1 * c1
        h = math.hypot(num, den)
        rr = math.hypot(h, c5r)
        sing = h < 1e-12 * rr
        a5 = math.atan2(h, c5r)  # the two wrist branches are ±a5
        # The second wrist branch negates s5, s6 and c6, so its t6 and t234 are the first's + π
        # (its v below is exactly −v): two atan2 calls fewer per shoulder branch.
        t6 = q6_ref if sing else math.atan2(num, den)
        t234 = 0.0
        for wi in range(2):
            sg = 1.0 if wi == 0 else -1.0
            t5 = a5 * sg
            s5, c5 = sg * (h / rr), c5r / rr
            if sing:
                c6, s6 = _sincos(q6_ref)
            else:
                if wi == 1:
                    t6 = t6 - _PI if t6 > 0 else t6 + _PI
                s6, c6 = sg * num / h, sg * den / h
            pp0 = w0 + d5 * (s6 * x0 + c6 * y0)
            pp1 = w1 + d5 * (s6 * x1 + c6 * y1)
            pp2 = w2 + d5 * (s6 * x2 + c6 * y2)
            v0 = c5 * (c6 * x0 - s6 * y0) - s5 * z0
            v1 = c5 * (c6 * x1 - s6 * y1) - s5 * z1
            v2 = c5 * (c6 * x2 - s6 * y2) - s5 * z2
            px = c1 * pp0 + s1 * pp1
            py = pp2 - d1
            t234 = math.atan2(v2, c1 * v0 + s1 * v1) if wi == 0 or sing else t234 + _PI
            c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3)
            c3 = min(max(c3, -1.0), 1.0)
            # shared by both elbow branches, which differ only in the sign of t3 (and of s3)
            a3c = math.acos(c3)
            s3p = math.sqrt(1.0 - c3 * c3)
            aim = math.atan2(py, px)
            lean = math.atan2(a3 * s3p, a2 + a3 * c3)  # atan2 is odd in its first argument
            for ei in range(2):
                el = 1.0 if ei == 0 else -1.0
                t3 = a3c * el
                t2 = aim - lean * el
                t4 = t234 - t2 - t3
                q = (_wrap(t1), _wrap(t2), t3, _wrap(t4), t5, t6)
                for j in range(6):
                    Q[b, j] = q[j]
                if ok1:
                    # FK of q: cos and sin of t2 and t4 (sums of angles) computed afresh; of t1, t3,
                    # t5, t6 the values they were solved from (cos(acos c) = c, sin(atan2(y, x)) = y/r)
                    c2, s2 = _sincos(t2)
                    c4, s4 = _sincos(t4)
                    V[b] = _reaches(rows, c1, s1, c2, s2, c3, s3p * el, c4, s4, c5, s5, c6, s6, T, tp2, tr2)
                else:
                    V[b] = False
                b += 1


@njit(cache=True, inline="always")
def _reaches(rows, c1, s1, c2, s2, c3, s3, c4, s4, c5, s5, c6, s6, T, tp2, tr2):
    """The hand-multiplied UR FK (as :func:`kinematics.ur_ik.fk_nominal`) from the cosines and sines
    of the six joint angles, within tolerance of ``T``.

    ``tp2 = tol²`` bounds the squared position error and ``tr2 = 8 sin²(tol/2)`` the squared
    Frobenius norm of the rotation difference: ``‖R − R'‖_F = 2√2 sin(θ/2)`` for a rotation by
    θ, so this is ``θ ≤ tol`` without an arcsine or a square root per branch.
    """
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
    c234, s234 = c23 * c4 - s23 * s4, s23 * c4 + c23 * s4
    r00, r01, r02 = c234 * c5 * c6 - s234 * s6, -c234 * c5 * s6 - s234 * c6, -c234 * s5
    r10, r11, r12 = s234 * c5 * c6 + c234 * s6, -s234 * c5 * s6 + c234 * c6, -s234 * s5
    r20, r21, r22 = s5 * c6, -s5 * s6, c5
    p0 = a2 * c2 + a3 * c23 - d6 * s5 * c234 + d5 * s234
    p1 = a2 * s2 + a3 * s23 - d6 * s5 * s234 - d5 * c234
    p2 = d4 + d6 * c5
    R = (
        (c1 * r00 + s1 * r20, c1 * r01 + s1 * r21, c1 * r02 + s1 * r22),
        (s1 * r00 - c1 * r20, s1 * r01 - c1 * r21, s1 * r02 - c1 * r22),
        (r10, r11, r12),
    )
    P = (c1 * p0 + s1 * p2, s1 * p0 - c1 * p2, d1 + p1)
    dp2 = 0.0
    dr2 = 0.0
    for i in range(3):
        dp2 += (P[i] - T[i, 3]) ** 2
        for j in range(3):
            dr2 += (R[i][j] - T[i, j]) ** 2
    return dp2 <= tp2 and dr2 <= tr2


def ik_batch(rows, T, q6_ref, tol, Q, V):
    """All 8 branches of every pose ``T (n, 4, 4)`` into ``Q (n, 8, 6)`` and ``V (n, 8)``, on all cores."""
    split_run(ik_serial, len(T), lambda s, e: (rows, T[s:e], q6_ref[s:e], tol, Q[s:e], V[s:e]), 64)


@njit(cache=True, nogil=True)
def ik_serial(rows, T, q6_ref, tol, Q, V):
    """:func:`ik_batch` on this thread. The invalid branches of a pose with a valid one read 0; a
    pose with none keeps all eight as they came out (the caller's rescue starts from them)."""
    tp2 = tol * tol
    tr2 = 8.0 * math.sin(0.5 * tol) ** 2 if tol < _PI else 8.0  # any rotation is within π
    for i in range(T.shape[0]):
        Vi = V[i]
        Qi = Q[i]
        _one(rows, T[i], q6_ref[i], tp2, tr2, Qi, Vi)
        if Vi[0] or Vi[1] or Vi[2] or Vi[3] or Vi[4] or Vi[5] or Vi[6] or Vi[7]:
            for b in range(8):
                if not Vi[b]:
                    for j in range(6):
                        Qi[b, j] = 0.0
