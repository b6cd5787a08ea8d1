"""Compiled closed-form UR inverse kinematics (numba, extra ``fast``).

The formulas of :func:`kinematics.ur_ik._solve_nominal`, each of the 8 branches (shoulder,
wrist, elbow) checked with the hand-multiplied UR forward kinematics of
:func:`kinematics.ur_ik.fk_nominal`. Poses run in blocks through four stages, one SIMD lane per
pose: no stage's loop body has a branch or a call into the C library (the sine and cosine of
:mod:`._chain_kernels`, the arctangent of :mod:`._atan_kernels`, choices as products with 0.0
or 1.0), so the compiler vectorizes every stage. Batches run on all cores.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

from frames._backend import key_caches_on_sources

from ._atan_kernels import atan2
from ._ir import Emitter
from ._sincos_kernels import SINCOS, sincos
from ._threads import split_run

_PI = math.pi
BLOCK = 64  # poses per block: the scratch (42 rows of 4 × 64) stays in L2, its rows of a stage in L1


@intrinsic
def _wrap(typingctx, a):
    """``a`` into (−π, π]: ``a + 2π·floor(1/2 − a/(2π))`` (rounding half down keeps π; np.round
    rounds half to even). LLVM IR: as inlined Python it was a dozen statements at six call sites."""

    def codegen(context, builder, signature, args):
        e = Emitter(builder)
        two_pi = e.f(2.0 * _PI)
        turns = e.call_intrinsic("llvm.floor", [e.b.fsub(e.f(0.5), e.b.fdiv(args[0], two_pi))])
        return e.b.fadd(args[0], e.b.fmul(two_pi, turns))

    return types.float64(types.float64), codegen


@njit(cache=True, inline="always")
def _reaches(rows, c1, s1, c2, s2, c3, s3, c4, s4, c5, s5, c6, s6, X, tp2, tr2):
    """1.0 when the hand-multiplied UR FK (as :func:`kinematics.ur_ik.fk_nominal`) from the cosines and sines
    of the six joint angles is within tolerance of the pose ``X`` (its 12 top entries,
    row-major), else 0.0.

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
    dp2 = (c1 * p0 + s1 * p2 - X[3]) ** 2 + (s1 * p0 - c1 * p2 - X[7]) ** 2 + (d1 + p1 - X[11]) ** 2
    dr2 = (
        (c1 * r00 + s1 * r20 - X[0]) ** 2
        + (c1 * r01 + s1 * r21 - X[1]) ** 2
        + (c1 * r02 + s1 * r22 - X[2]) ** 2
        + (s1 * r00 - c1 * r20 - X[4]) ** 2
        + (s1 * r01 - c1 * r21 - X[5]) ** 2
        + (s1 * r02 - c1 * r22 - X[6]) ** 2
        + (r10 - X[8]) ** 2
        + (r11 - X[9]) ** 2
        + (r12 - X[10]) ** 2
    )
    return 1.0 * (dp2 <= tp2) * (dr2 <= tr2)  # 1.0 or 0.0: no branch


# The scratch: one flat array, row k of it at k·LANES; a row holds a value per pose
# (index b), per shoulder branch (si·BLOCK + b) or per wrist branch (sw·BLOCK + b, sw = 2·si + wi).
# One array with rows at constant offsets: the compiler sees how far apart the rows are and
# vectorizes the stages' loops without a run-time overlap check per pair of arrays. The _O_
# names are where the rows start (each S[...] is then one addition: numba's compile time grows
# with the statements of a function).
LANES = 4 * BLOCK
_X = 0  # 12 rows: the pose's top 3×4, row-major
_O_X0, _O_X1, _O_X2, _O_X3, _O_X4, _O_X5, _O_X6, _O_X7, _O_X8, _O_X9, _O_X10, _O_X11 = (k * LANES for k in range(12))
_O_W0, _O_W1, _O_W2 = (k * LANES for k in range(12, 15))  # the wrist centre
_O_OK, _O_Q6, _O_CQ6, _O_SQ6 = (k * LANES for k in range(15, 19))
_O_T1, _O_C1, _O_S1, _O_NUM, _O_DEN, _O_H, _O_RR, _O_C5R, _O_A5, _O_SING, _O_T6A = (k * LANES for k in range(19, 30))
_O_T5, _O_C5, _O_S5, _O_C6, _O_S6, _O_T6 = (k * LANES for k in range(30, 36))
_O_T234, _O_C3, _O_S3, _O_A3C, _O_AIM, _O_LEAN = (k * LANES for k in range(36, 42))
_ROWS = 42


def ik_batch(rows, T, q6_ref, tol, Q, V):
    """All 8 branches of every pose ``T (n, 4, 4)`` into ``Q (n, 8, 6)`` and ``V (n, 8)``, on all cores."""
    split_run(ik_serial, len(T), lambda s, e: (rows, T[s:e], q6_ref[s:e], tol, Q[s:e], V[s:e]), BLOCK)


# The stages are functions of their own (three cold compiles each: 6.0-7.3 s, against 6.3-8.3 s
# as one function; and each reads alone). Each is a loop over the poses (one SIMD lane each) with
# a body free of branches and library calls; choices are products with 0.0 or 1.0, which are
# exact. error_model="numpy": a division by zero in a value that such a choice then drops gives
# inf, not an exception.
@njit(cache=True, error_model="numpy")
def _pose_stage(S, T, q6_ref, n0, nb, d4, d6):
    """The block's poses into column form; the wrist centre; θ1 = base ± φ + π/2."""
    for r in range(3):  # the pose's top rows into column form
        for c in range(4):
            o = (_X + 4 * r + c) * LANES
            for b in range(nb):
                S[o + b] = T[n0 + b, r, c]
    for b in range(nb):  # the wrist centre, θ1 = base ± φ + π/2
        w0 = S[_O_X3 + b] - d6 * S[_O_X2 + b]
        w1 = S[_O_X7 + b] - d6 * S[_O_X6 + b]
        w2 = S[_O_X11 + b] - d6 * S[_O_X10 + b]
        S[_O_W0 + b] = w0
        S[_O_W1 + b] = w1
        S[_O_W2 + b] = w2
        rw = math.sqrt(w0 * w0 + w1 * w1)
        S[_O_OK + b] = 1.0 * (rw >= abs(d4) * (1 - 1e-14))
        ratio = min(max(d4 / (rw + 1.0 * (rw == 0.0)), -1.0), 1.0)
        phi = atan2(math.sqrt((1.0 - ratio) * (1.0 + ratio)), ratio)  # acos(ratio)
        base = atan2(w1, w0)
        S[_O_T1 + b] = base + phi + _PI / 2
        S[_O_T1 + BLOCK + b] = base - phi + _PI / 2
        q6 = q6_ref[n0 + b]
        S[_O_Q6 + b] = q6
        cq, sq = sincos(q6, SINCOS, 0)
        S[_O_CQ6 + b] = cq
        S[_O_SQ6 + b] = sq


@njit(cache=True, error_model="numpy")
def _shoulder_stage(S, nb):
    """Per shoulder branch: θ5 = ±atan2(h, c5r) and θ6 = atan2(num, den)."""
    for si in range(2):  # per shoulder branch: θ5 = ±atan2(h, c5r), θ6 = atan2(num, den)
        for b in range(nb):
            k = si * BLOCK + b
            c1, s1 = sincos(S[_O_T1 + k], SINCOS, 0)
            num = S[_O_X5 + b] * c1 - S[_O_X1 + b] * s1
            den = S[_O_X0 + b] * s1 - S[_O_X4 + b] * c1
            c5r = S[_O_X2 + b] * s1 - S[_O_X6 + b] * c1
            h = math.sqrt(num * num + den * den)
            rr = math.sqrt(h * h + c5r * c5r)
            fs = 1.0 * (h < 1e-12 * rr)  # the wrist singularity: θ6 is the reference
            S[_O_C1 + k] = c1
            S[_O_S1 + k] = s1
            S[_O_NUM + k] = num
            S[_O_DEN + k] = den
            S[_O_H + k] = h
            S[_O_RR + k] = rr
            S[_O_C5R + k] = c5r
            S[_O_A5 + k] = atan2(h, c5r)
            S[_O_SING + k] = fs
            S[_O_T6A + k] = fs * S[_O_Q6 + b] + (1.0 - fs) * atan2(num, den)


@njit(cache=True, error_model="numpy")
def _wrist_stage(S, nb, d1, d5, a2, a3):
    """Per wrist branch: θ234 and the planar problem of joints 2-4."""
    for sw in range(4):  # per wrist branch: θ234 and the planar problem of joints 2-4
        so = (sw >> 1) * BLOCK
        wo = sw * BLOCK
        sg = 1.0 - 2.0 * (sw & 1)
        for b in range(nb):
            k = so + b
            c1 = S[_O_C1 + k]
            s1 = S[_O_S1 + k]
            rr = S[_O_RR + k]
            fs = S[_O_SING + k]
            t6a = S[_O_T6A + k]
            hs = S[_O_H + k] + fs  # never 0 (what it divides is dropped at the singularity)
            s5 = sg * (S[_O_H + k] / rr)
            c5 = S[_O_C5R + k] / rr
            # Away from the singularity the second wrist branch negates s5, s6 and c6, and its
            # θ6 is the first's ± π; at it θ6 is the reference for both.
            c6 = fs * S[_O_CQ6 + b] + (1.0 - fs) * (sg * S[_O_DEN + k] / hs)
            s6 = fs * S[_O_SQ6 + b] + (1.0 - fs) * (sg * S[_O_NUM + k] / hs)
            flip = (1.0 - fs) * (sg < 0.0)
            t6 = t6a - flip * _PI * (2.0 * (t6a > 0.0) - 1.0)
            x0 = S[_O_X0 + b]
            x1 = S[_O_X4 + b]
            x2 = S[_O_X8 + b]
            y0 = S[_O_X1 + b]
            y1 = S[_O_X5 + b]
            y2 = S[_O_X9 + b]
            z0 = S[_O_X2 + b]
            z1 = S[_O_X6 + b]
            z2 = S[_O_X10 + b]
            pp0 = S[_O_W0 + b] + d5 * (s6 * x0 + c6 * y0)
            pp1 = S[_O_W1 + b] + d5 * (s6 * x1 + c6 * y1)
            pp2 = S[_O_W2 + b] + d5 * (s6 * x2 + c6 * y2)
            v0 = c5 * (c6 * x0 - s6 * y0) - s5 * z0
            v1 = c5 * (c6 * x1 - s6 * y1) - s5 * z1
            v2 = c5 * (c6 * x2 - s6 * y2) - s5 * z2
            px = c1 * pp0 + s1 * pp1
            py = pp2 - d1
            c3 = min(max((px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3), -1.0), 1.0)
            s3 = math.sqrt((1.0 - c3) * (1.0 + c3))  # both elbow branches: ±θ3, ±s3
            q = wo + b
            S[_O_T5 + q] = sg * S[_O_A5 + k]
            S[_O_C5 + q] = c5
            S[_O_S5 + q] = s5
            S[_O_C6 + q] = c6
            S[_O_S6 + q] = s6
            S[_O_T6 + q] = t6
            S[_O_T234 + q] = atan2(v2, c1 * v0 + s1 * v1)
            S[_O_C3 + q] = c3
            S[_O_S3 + q] = s3
            S[_O_A3C + q] = atan2(s3, c3)  # acos(c3)
            S[_O_AIM + q] = atan2(py, px)
            S[_O_LEAN + q] = atan2(a3 * s3, a2 + a3 * c3)  # odd in its first argument


@njit(cache=True, error_model="numpy")
def _elbow_stage(S, QS, VS, nb, rows, tp2, tr2):
    """Per elbow branch: the angles into ``QS``, and whether FK of them reaches the pose into ``VS``."""
    for br in range(8):  # per elbow branch: the angles, and FK of them against the pose
        so = (br >> 2) * BLOCK
        wo = (br >> 1) * BLOCK
        el = 1.0 - 2.0 * (br & 1)
        oq = 6 * br * BLOCK
        for b in range(nb):
            k = so + b
            q = wo + b
            c1 = S[_O_C1 + k]
            s1 = S[_O_S1 + k]
            t3 = S[_O_A3C + q] * el
            t2 = S[_O_AIM + q] - S[_O_LEAN + q] * el
            t4 = S[_O_T234 + q] - t2 - t3
            QS[oq + b] = _wrap(S[_O_T1 + k])
            QS[oq + BLOCK + b] = _wrap(t2)
            QS[oq + 2 * BLOCK + b] = _wrap(t3)  # in [−π, π] already: −π becomes π
            QS[oq + 3 * BLOCK + b] = _wrap(t4)
            QS[oq + 4 * BLOCK + b] = _wrap(S[_O_T5 + q])
            QS[oq + 5 * BLOCK + b] = _wrap(S[_O_T6 + q])
            # FK of q: cos and sin of t2 and t4 (sums of angles) computed afresh; of t1, t3,
            # t5, t6 the values they were solved from (cos(acos c) = c, sin(atan2(y, x)) = y/r)
            c2, s2 = sincos(t2, SINCOS, 0)
            c4, s4 = sincos(t4, SINCOS, 0)
            X = (
                S[_O_X0 + b], S[_O_X1 + b], S[_O_X2 + b], S[_O_X3 + b],
                S[_O_X4 + b], S[_O_X5 + b], S[_O_X6 + b], S[_O_X7 + b],
                S[_O_X8 + b], S[_O_X9 + b], S[_O_X10 + b], S[_O_X11 + b],
            )  # fmt: skip
            hit = _reaches(
                rows, c1, s1, c2, s2, S[_O_C3 + q], S[_O_S3 + q] * el, c4, s4,
                S[_O_C5 + q], S[_O_S5 + q], S[_O_C6 + q], S[_O_S6 + q], X, tp2, tr2,
            )  # fmt: skip
            VS[br * BLOCK + b] = hit * S[_O_OK + b]


@njit(cache=True, nogil=True, error_model="numpy")
def ik_serial(rows, T, q6_ref, tol, Q, V):
    """:func:`ik_batch` on this thread. The invalid branches of a pose with a valid one read 0; a
    pose with none keeps all eight as they came out (the caller's rescue starts from them).

    Blocks of ``BLOCK`` poses go through four stages: the wrist centre and the two θ1; per
    shoulder branch θ5's and θ6's ingredients; per wrist branch θ234 and the planar two-link
    problem; per elbow branch the angles and the FK check.
    """
    d1, d4, d5, d6 = rows[0, 0], rows[3, 0], rows[4, 0], rows[5, 0]
    a2, a3 = rows[1, 1], rows[2, 1]
    tp2 = tol * tol
    tr2 = 8.0 * math.sin(0.5 * tol) ** 2 if tol < _PI else 8.0  # any rotation is within π
    n = T.shape[0]
    S = np.empty(_ROWS * LANES)
    QS = np.empty(48 * BLOCK)  # the angles: row 6·branch + joint
    VS = np.empty(8 * BLOCK)  # the FK check: 1.0 reached, 0.0 not
    for n0 in range(0, n, BLOCK):
        nb = min(n, n0 + BLOCK) - n0
        _pose_stage(S, T, q6_ref, n0, nb, d4, d6)
        _shoulder_stage(S, nb)
        _wrist_stage(S, nb, d1, d5, a2, a3)
        _elbow_stage(S, QS, VS, nb, rows, tp2, tr2)
        for b in range(nb):
            i = n0 + b
            some = 0.0
            for br in range(8):
                some = max(some, VS[br * BLOCK + b])
            for br in range(8):
                keep = VS[br * BLOCK + b] > 0.5
                V[i, br] = keep
                z = keep or some < 0.5
                for j in range(6):
                    Q[i, br, j] = QS[(6 * br + j) * BLOCK + b] if z else 0.0


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
