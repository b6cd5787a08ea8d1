"""The packed form of a :class:`~kinematics.chain.Chain` that the compiled core reads
(``core/chain_kernel.hpp``): one float array, so that a call passes few arguments.

``m``, ``dof``, C0's top 3×4 (row-major), then per joint k a record of :data:`REC` floats:
revolute, index, mult, offset; whether C_{k+1}'s rotation R is a signed permutation (column j of
R is ``σ_j·e_{p_j}``), then p (3) and σ (3); C_{k+1}'s translation (3); R (9, row-major, used when
it is not a signed permutation). A signed permutation costs the kernel no arithmetic: it renames
and re-signs columns, exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HEAD", "REC", "pack"]

HEAD = 14
REC = 23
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
    """The chain ``ch`` as one read-only float array (see the module docstring)."""
    m = len(ch.revolute)
    P = np.zeros(HEAD + REC * m)
    P[0], P[1] = m, ch.dof
    P[2:HEAD] = ch.consts[0, :3, :].reshape(-1)
    for k in range(m):
        o = HEAD + REC * k
        C = ch.consts[k + 1]
        P[o : o + 4] = ch.revolute[k], ch.index[k], ch.mult[k], ch.offset[k]
        R = C[:3, :3]
        perm = _signed_permutation(R)
        if perm is not None:
            P[o + 4] = 1.0
            P[o + 5 : o + 8], P[o + 8 : o + 11] = perm
        P[o + 11 : o + 14] = C[:3, 3]
        P[o + 14 : o + 23] = R.reshape(-1)
    P.setflags(write=False)
    return P
