"""Every frame's pose in one compiled pass (numba, extra ``fast``): :meth:`Robot.fk_all`.

The frames are ordered so that each comes after the frame it hangs from on the way from the
base (its *predecessor*, the tree's parent or, going up, its child), and each is its
predecessor's pose times the one-edge chain between them (a constant and at most one joint,
packed as :func:`._packed.pack` packs any chain and evaluated by its single-configuration
kernel ``one``). One pass over a configuration shares every prefix, where a chain per frame
recomputed the path from the base for each. Scalar code, for a few configurations at a time
(:data:`kinematics.robot.FRAMES_PASS`): for large batches the chains' SIMD kernel per frame is
faster.
"""

from __future__ import annotations

import math

from numba import njit

from frames._backend import key_caches_on_sources

from ._chain_kernels import one


@njit(cache=True, nogil=True)
def frames_serial(q, P, I, out, S, J):
    """``q (n, dof)`` → ``out (F, n, 4, 4)``, the frames in computing order k: frame 0 is the base
    (the identity), frame k > 0 is frame ``I[2, k] < k`` times the chain packed in
    ``P[I[0, k]:I[1, k]]``; frame k is written to ``out[I[3, k]]``. ``S (4, 4)`` is scratch, ``J``
    an empty ``(0, 0)`` array (no Jacobian). Returns False, having computed nothing, when q holds
    NaN or infinity."""
    n = q.shape[0]
    F = I.shape[1]
    for i in range(n):
        for d in range(q.shape[1]):
            if not math.isfinite(q[i, d]):
                return False
    for i in range(n):
        qi = q[i]
        B = out[I[3, 0], i]
        for r in range(4):
            for j in range(4):
                B[r, j] = 1.0 if r == j else 0.0
        for k in range(1, F):
            one(qi, P[I[0, k] : I[1, k]], S, J)
            A = out[I[3, I[2, k]], i]
            B = out[I[3, k], i]
            for r in range(3):
                a0 = A[r, 0]
                a1 = A[r, 1]
                a2 = A[r, 2]
                for j in range(4):
                    B[r, j] = a0 * S[0, j] + a1 * S[1, j] + a2 * S[2, j]
                B[r, 3] += A[r, 3]
            B[3, 0] = 0.0
            B[3, 1] = 0.0
            B[3, 2] = 0.0
            B[3, 3] = 1.0
    return True


key_caches_on_sources(globals(), __file__)  # this package's kernels call and inline each other across files
