"""Input checks used once at the public boundary (never inside hot loops)."""
from __future__ import annotations

import numpy as np

from .errors import InvalidTransformError

ORTHONORMAL_TOL = 1e-9


def as_array(x, tail: tuple[int, ...], what: str) -> np.ndarray:
    """Return ``x`` as float64 with trailing shape ``tail``; reject NaN/inf."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidTransformError(f"{what}: not numeric ({exc})") from None
    n = len(tail)
    if a.ndim < n or a.shape[a.ndim - n:] != tail:
        want = "(..., " + ", ".join(map(str, tail)) + ")"
        raise InvalidTransformError(f"{what}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidTransformError(f"{what}: contains NaN or infinity")
    return a


def as_angle(x, what: str = "angle") -> np.ndarray:
    """Return ``x`` as a float64 array of finite angles (any shape)."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidTransformError(f"{what}: not numeric ({exc})") from None
    if not np.all(np.isfinite(a)):
        raise InvalidTransformError(f"{what}: contains NaN or infinity")
    return a


def unit(v, what: str = "axis") -> np.ndarray:
    """Normalize vectors ``(..., 3)``; a zero-length vector is an error."""
    a = as_array(v, (3,), what)
    n = np.linalg.norm(a, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise InvalidTransformError(f"{what}: zero-length vector {a.tolist()}, expected a direction")
    return a / n


def orthonormal_error(R: np.ndarray) -> np.ndarray:
    """Largest entry of ``|Rᵀ R − I|`` over the trailing 3×3 (batched)."""
    g = np.swapaxes(R, -1, -2) @ R
    return np.abs(g - np.eye(3)).max(axis=(-2, -1))


def check_rigid(T, what: str = "pose", allow_reflection: bool = True) -> np.ndarray:
    """Validate ``(..., 4, 4)`` rigid transforms: orthonormal 3×3, last row 0 0 0 1."""
    T = as_array(T, (4, 4), what)
    err = orthonormal_error(T[..., :3, :3])
    worst = float(np.max(err)) if err.size else 0.0
    if worst > ORTHONORMAL_TOL:
        raise InvalidTransformError(
            f"{what}: rotation part is not orthonormal (max |RᵀR − I| = {worst:.3g}, tolerance {ORTHONORMAL_TOL:g})")
    bottom = np.abs(T[..., 3, :] - (0.0, 0.0, 0.0, 1.0)).max() if T.size else 0.0
    if bottom > ORTHONORMAL_TOL:
        raise InvalidTransformError(f"{what}: last row must be [0, 0, 0, 1] (off by {bottom:.3g})")
    if not allow_reflection:
        d = np.linalg.det(T[..., :3, :3])
        if np.any(d < 0):
            raise InvalidTransformError(f"{what}: is a reflection (det = −1), expected a proper rotation")
    return T


def read_text(path, error: type[Exception], what: str) -> str:
    """The text of ``path``, or ``error`` saying which ``what`` file could not be read and why."""
    import os
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except OSError as exc:
        raise error(f"cannot read {what} file {os.fspath(path)!r}: {exc.strerror}") from None
