"""Euler angles in all 24 of scipy's sequences: lower case extrinsic, upper case intrinsic.

Intrinsic ``"XYZ"`` with angles ``(a, b, c)`` is ``R = Rx(a)·Ry(b)·Rz(c)`` (each turn about the
axes as the previous turns left them); extrinsic ``"xyz"`` turns about the fixed axes, x first:
``R = Rz(c)·Ry(b)·Rx(a)``, which is intrinsic ``"ZYX"`` with the angles reversed. Tait–Bryan
sequences (three different axes) give the middle angle in [−π/2, π/2], proper Euler sequences
(first axis = last) in [0, π]; the others in (−π, π]. At gimbal lock (the middle angle at ±π/2,
resp. 0 or π) only the sum or difference of the outer angles is defined: the third angle
of the sequence as written is set to 0 and the first takes the whole turn, as scipy does.
"""

from __future__ import annotations

import numpy as np

from frames.checks import check_rotation
from frames.errors import InvalidTransformError
from frames.transforms import rot_x, rot_y, rot_z

__all__ = ["euler_to_matrix", "matrix_to_euler"]

_AXIS = {"x": 0, "y": 1, "z": 2}
_TURN = (rot_x, rot_y, rot_z)
_LOCK = 1e-12  # cos of the middle angle (Tait–Bryan), sin (proper Euler) below this: gimbal lock


def _parse(seq: str) -> tuple[list[int], bool]:
    if not isinstance(seq, str) or len(seq) != 3 or not (seq.islower() or seq.isupper()):
        raise InvalidTransformError(
            f"Euler sequence {seq!r}: three axes, all lower case (extrinsic, e.g. 'xyz') or all upper case "
            "(intrinsic, e.g. 'ZYX')"
        )
    axes = [_AXIS.get(c) for c in seq.lower()]
    if None in axes or axes[0] == axes[1] or axes[1] == axes[2]:
        raise InvalidTransformError(f"Euler sequence {seq!r}: axes from x, y, z, no two neighbours equal")
    return [int(a) for a in axes if a is not None], seq.isupper()


def euler_to_matrix(angles, seq: str) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` from Euler ``angles (..., 3)`` (rad) in sequence ``seq``.

    Parameters
    ----------
    angles : array_like (..., 3)
    seq : str
        One of scipy's 24: ``"xyz"``, ``"zyx"``, ``"zxz"``, ... (extrinsic) or ``"XYZ"``, ``"ZYZ"``, ... (intrinsic).
    """
    axes, intrinsic = _parse(seq)
    a = np.asarray(angles, dtype=float)
    if a.shape[-1:] != (3,) or not np.all(np.isfinite(a)):
        raise InvalidTransformError(f"Euler angles for {seq!r}: expected finite (..., 3), got shape {a.shape}")
    Rs = [_TURN[ax](a[..., k])[..., :3, :3] for k, ax in enumerate(axes)]  # seed 7.2.1's rotations
    return Rs[0] @ Rs[1] @ Rs[2] if intrinsic else Rs[2] @ Rs[1] @ Rs[0]


def matrix_to_euler(R, seq: str) -> np.ndarray:  # noqa: C901 - two families, two lock cases
    """Euler angles ``(..., 3)`` of rotation matrices ``R (..., 3, 3)`` (or poses) in sequence ``seq``.

    A reflection (a left-handed frame) has no Euler angles: :class:`InvalidTransformError`.
    See the module docstring for the ranges and gimbal lock.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3) or (..., 4, 4)
    seq : str
        One of scipy's 24 spellings (``"xyz"`` extrinsic, ``"XYZ"`` intrinsic, ...).

    Returns
    -------
    ndarray, shape (..., 3)
        Radians.
    """
    axes, intrinsic = _parse(seq)
    R = np.asarray(R, dtype=float)
    R = check_rotation(R[..., :3, :3] if R.shape[-2:] == (4, 4) else R, f"matrix_to_euler({seq!r})")
    if not intrinsic:  # extrinsic abc = intrinsic in reverse order with the angles reversed
        return _intrinsic(R, axes[::-1], lock_first=True)[..., ::-1]
    return _intrinsic(R, axes, lock_first=False)


def _intrinsic(R: np.ndarray, axes: list[int], lock_first: bool) -> np.ndarray:
    """Intrinsic angles; at gimbal lock the last angle is 0 (or the first, for ``lock_first``)."""
    i, j, k = axes
    out = np.empty(R.shape[:-2] + (3,))
    if i != k:  # Tait–Bryan
        e = 1.0 if (j - i) % 3 == 1 else -1.0  # +1 for a cyclic order of the axes
        cb = np.hypot(R[..., i, i], R[..., i, j])
        out[..., 1] = np.arctan2(e * R[..., i, k], cb)
        lock = cb < _LOCK
        a = np.arctan2(-e * R[..., j, k], R[..., k, k])
        c = np.arctan2(-e * R[..., i, j], R[..., i, i])
        if lock_first:  # R = R_j(b)·R_k(c)
            out[..., 0], out[..., 2] = (
                np.where(lock, 0.0, a),
                np.where(lock, np.arctan2(e * R[..., j, i], R[..., j, j]), c),
            )
        else:  # R = R_i(a)·R_j(b)
            out[..., 0], out[..., 2] = (
                np.where(lock, np.arctan2(e * R[..., k, j], R[..., j, j]), a),
                np.where(lock, 0.0, c),
            )
    else:  # proper Euler: R_i(a)·R_j(b)·R_i(c), m the third axis
        m = 3 - i - j
        e = 1.0 if (j - i) % 3 == 1 else -1.0
        sb = np.hypot(R[..., i, j], R[..., i, m])
        out[..., 1] = np.arctan2(sb, R[..., i, i])
        lock = sb < _LOCK
        a = np.arctan2(R[..., j, i], -e * R[..., m, i])
        c = np.arctan2(R[..., i, j], e * R[..., i, m])
        if lock_first:  # R = R_j(b)·R_i(c)
            out[..., 0], out[..., 2] = (
                np.where(lock, 0.0, a),
                np.where(lock, np.arctan2(-e * R[..., j, m], R[..., j, j]), c),
            )
        else:  # R = R_i(a)·R_j(b)
            out[..., 0], out[..., 2] = (
                np.where(lock, np.arctan2(e * R[..., m, j], R[..., j, j]), a),
                np.where(lock, 0.0, c),
            )
    return out
