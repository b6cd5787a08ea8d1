"""The exponential and logarithm of rotations and rigid motions (SO(3), SE(3)), batched.

A twist is ``(v, ω)``, linear part first, as pinocchio's ``Motion`` (``exp6`` / ``log6``):
``exp_se3`` moves along the screw for unit time, ``T = [exp(ω̂), V·v; 0, 1]`` with
``V = I + (1 − cosθ)/θ²·ω̂ + (θ − sinθ)/θ³·ω̂²`` (θ = |ω|); ``log_se3`` inverts it
(``V⁻¹ = I − ½ω̂ + (1/θ²)(1 − θ·sinθ / (2(1 − cosθ)))·ω̂²``). Series below θ = 1e-4 keep both
exact at and near 0. ``exp_so3`` / ``log_so3`` are the rotation parts (rotation vectors).
"""

from __future__ import annotations

import numpy as np

from frames.checks import as_array, check_rigid
from frames.errors import InvalidTransformError

__all__ = ["exp_se3", "exp_so3", "log_se3", "log_so3"]

_SMALL = 1e-4


def _hat(w: np.ndarray) -> np.ndarray:
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1], W[..., 0, 2] = -w[..., 2], w[..., 1]
    W[..., 1, 0], W[..., 1, 2] = w[..., 2], -w[..., 0]
    W[..., 2, 0], W[..., 2, 1] = -w[..., 1], w[..., 0]
    return W


def exp_so3(omega) -> np.ndarray:
    """``exp(ω̂)``: rotation matrices ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` (Rodrigues)."""
    from frames.rotations import rotvec_to_matrix

    return rotvec_to_matrix(omega)


def log_so3(R) -> np.ndarray:
    """The rotation vectors ``(..., 3)`` (angle in [0, π]) of rotation matrices ``(..., 3, 3)``."""
    from frames.rotations import matrix_to_rotvec

    return matrix_to_rotvec(R)


def _v_terms(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(1 − cosθ)/θ²`` and ``(θ − sinθ)/θ³``, with series near 0."""
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(t)) / (t * t))
    c = np.where(small, 1.0 / 6.0 - t2 / 120.0, (t - np.sin(t)) / (t * t * t))
    return b, c


def exp_se3(twist) -> np.ndarray:
    """Rigid motions ``(..., 4, 4)`` of twists ``(..., 6)`` = ``(v, ω)`` (linear first, as pinocchio's exp6)."""
    x = as_array(twist, (6,), "twist (v, ω)")
    v, w = x[..., :3], x[..., 3:]
    theta = np.linalg.norm(w, axis=-1)
    b, c = _v_terms(theta)
    W = _hat(w)
    W2 = W @ W
    V = np.eye(3) + b[..., None, None] * W + c[..., None, None] * W2
    T = np.zeros(x.shape[:-1] + (4, 4))
    T[..., :3, :3] = exp_so3(w)
    T[..., :3, 3] = np.einsum("...ij,...j->...i", V, v)
    T[..., 3, 3] = 1.0
    return T


def log_se3(T) -> np.ndarray:
    """Twists ``(..., 6)`` = ``(v, ω)`` of rigid motions ``(..., 4, 4)``: the inverse of :func:`exp_se3`.

    The rotation angle is taken in [0, π]; a reflection (a left-handed frame) has no logarithm.
    """
    T = check_rigid(T, "log_se3", allow_reflection=False)
    w = log_so3(T[..., :3, :3])
    theta = np.linalg.norm(w, axis=-1)
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    # (1/θ²)(1 − θ sinθ / (2(1 − cosθ))) → 1/12 + θ²/720 at 0
    d = np.where(small, 1.0 / 12.0 + theta * theta / 720.0, (1.0 - t * np.sin(t) / (2.0 * (1.0 - np.cos(t)))) / (t * t))
    W = _hat(w)
    Vinv = np.eye(3) - 0.5 * W + d[..., None, None] * (W @ W)
    out = np.empty(T.shape[:-2] + (6,))
    out[..., :3] = np.einsum("...ij,...j->...i", Vinv, T[..., :3, 3])
    out[..., 3:] = w
    if not np.all(np.isfinite(out)):
        raise InvalidTransformError("log_se3: a pose gave a non-finite twist")
    return out
