"""The packed form of a :class:`~kinematics.chain.Chain` that the compiled kernels read.

One float array, so that a kernel call passes few arguments: the chain ``C0·Z1(v1)·C1 ···
Zm(vm)·Cm`` (see :mod:`kinematics.chain`) with each constant's rotation split into a signed
permutation (free in the batch kernel: it renames and re-signs columns) and, when that is not
all of it, three turns about coordinate axes. Read by both kernels of :mod:`._chain_kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from ._sincos_kernels import SINCOS

__all__ = ["HEAD", "K_SINCOS", "REC", "pack"]

REC = 29  # floats per joint record in the packed chain (see pack)
K_SINCOS = 14  # where the sine's constants start in the packed chain (after m, REC and C0's top 3×4)
HEAD = K_SINCOS + len(SINCOS)
_SNAP = 1e-15  # rotation entries this close to 0 or ±1 are taken as exact (cos(π/2) is 6e-17)


def _signed_permutation(R: np.ndarray):
    """``(p, σ)`` with column j of ``R`` equal to ``σ[j]·e_{p[j]}``, or None when R is not of that form."""
    p, sg = np.empty(3), np.empty(3)
    for j in range(3):
        big = np.abs(R[:, j]) > _SNAP
        if big.sum() != 1 or abs(abs(R[big, j][0]) - 1.0) > _SNAP:
            return None
        i = int(np.argmax(big))
        p[j], sg[j] = i, np.sign(R[i, j])
    return (p, sg) if sorted(p.tolist()) == [0.0, 1.0, 2.0] else None


def pack(ch) -> np.ndarray:
    """One float array: ``m``, ``REC``, C0's top 3×4, the constants of the batch kernel's sine
    (:data:`~._sincos_kernels.SINCOS`: read at run time they stay in registers), then per joint k
    a record of REC floats:
    revolute, index, mult, offset, whether C_{k+1}'s rotation R is ``Q`` alone, ``Q`` as p (3) and
    σ (3), C_{k+1}'s translation (3), R (9, row-major, for :func:`one`) and, when ``R = Q·R'`` with
    ``R' ≠ I``, the :func:`_zxz_factors` of ``R'`` (6)."""
    m = len(ch.revolute)
    P = np.zeros(HEAD + REC * m)
    P[0], P[1] = m, REC
    P[2:K_SINCOS] = ch.consts[0, :3, :].reshape(-1)
    P[K_SINCOS:HEAD] = SINCOS
    for k in range(m):
        o = HEAD + REC * k
        C = ch.consts[k + 1]
        P[o : o + 4] = ch.revolute[k], ch.index[k], ch.mult[k], ch.offset[k]
        R = C[:3, :3]
        perm = _signed_permutation(R)
        if perm is None:  # R = Q·R' with Q a cyclic permutation that keeps R' clear of gimbal lock
            shift = int(np.argmin(np.abs(R[[2, 0, 1], 2])))
            p = (np.arange(3) + shift) % 3
            perm = (p.astype(float), np.ones(3))
            P[o + 23 : o + 29] = _zxz_factors(R[p, :])  # Qᵀ·R: row j of R' is row p_j of R
        else:
            P[o + 4] = 1.0
        P[o + 5 : o + 8], P[o + 8 : o + 11] = perm
        P[o + 11 : o + 14] = C[:3, 3]
        P[o + 14 : o + 23] = R.reshape(-1)
    return P


def _zxz_factors(R: np.ndarray) -> np.ndarray:
    """``(cos a, sin a, cos b, sin b, cos c, sin c)`` with ``R = Rz(a)·Rx(b)·Rz(c)``, from R's entries
    (``sin b`` is at least 0.8 here: see :func:`pack`)."""
    sb = math.hypot(R[0, 2], R[1, 2])
    return np.array([-R[1, 2] / sb, R[0, 2] / sb, R[2, 2], sb, R[2, 1] / sb, R[2, 0] / sb])
