"""Poses from their parts and between two poses: ``transform(R, p)``, position + quaternion
(``pq``), and ``interpolate`` (the TransformBuffer's own rule), all batched.
"""

from __future__ import annotations

import numpy as np

from frames.checks import ORTHONORMAL_TOL, as_array, orthonormal_error
from frames.errors import InvalidTransformError
from frames.rotations import matrix_to_pq, matrix_to_quat, pq_to_matrix, quat_to_matrix
from frames.time_cache import slerp_columns

__all__ = ["interpolate", "matrix_to_pq", "pq_to_matrix", "transform"]


def transform(R=None, p=None) -> np.ndarray:
    """The 4×4 ``[R, p; 0, 1]`` (batched: ``R (..., 3, 3)``, ``p (..., 3)`` broadcast together).

    ``R`` defaults to the identity, ``p`` to 0. ``R`` must be orthonormal (a reflection, a
    left-handed frame, is allowed, as everywhere in frames); otherwise
    :class:`InvalidTransformError` says by how much it is not.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3), optional
    p : array_like, shape (..., 3), optional

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    Rm = np.eye(3) if R is None else as_array(R, (3, 3), "transform: R")
    pv = np.zeros(3) if p is None else as_array(p, (3,), "transform: p")
    err = orthonormal_error(Rm)
    if err.size and float(np.max(err)) > ORTHONORMAL_TOL:
        raise InvalidTransformError(f"transform: R is not orthonormal (max |RᵀR − I| = {float(np.max(err)):.3g})")
    lead = np.broadcast_shapes(Rm.shape[:-2], pv.shape[:-1])
    T = np.zeros(lead + (4, 4))
    T[..., :3, :3] = Rm
    T[..., :3, 3] = pv
    T[..., 3, 3] = 1.0
    return T


def interpolate(T0, T1, s) -> np.ndarray:
    """Poses between ``T0`` and ``T1`` at fractions ``s``: translation linear, rotation by slerp.

    The same rule (and arithmetic) as a :class:`frames.TransformBuffer` lookup between two
    samples: the shortest-path slerp of the two quaternions. ``T0``, ``T1`` ``(..., 4, 4)`` and
    ``s (...)`` broadcast together; ``s`` outside [0, 1] extrapolates along the same screw-free
    path (lerp and slerp continued).

    Parameters
    ----------
    T0, T1 : array_like, shape (..., 4, 4)
    s : float or array_like, shape (...)

    Returns
    -------
    ndarray (..., 4, 4)
    """
    A = as_array(T0, (4, 4), "interpolate: T0")
    B = as_array(T1, (4, 4), "interpolate: T1")
    u = np.asarray(s, dtype=float)
    if not np.all(np.isfinite(u)):
        raise InvalidTransformError(f"interpolate: s must be finite, got {s!r}")
    lead = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], u.shape)
    A, B = np.broadcast_to(A, lead + (4, 4)), np.broadcast_to(B, lead + (4, 4))
    u = np.broadcast_to(u, lead).reshape(-1)
    q0 = matrix_to_quat(A[..., :3, :3]).reshape(-1, 4).T
    q1 = matrix_to_quat(B[..., :3, :3]).reshape(-1, 4).T
    q = slerp_columns(np.ascontiguousarray(q0), np.ascontiguousarray(q1), u).T.reshape(lead + (4,))
    p = (1.0 - u.reshape(lead))[..., None] * A[..., :3, 3] + u.reshape(lead)[..., None] * B[..., :3, 3]
    return transform(quat_to_matrix(q), p)
