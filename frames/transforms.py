"""Homogeneous 4×4 transforms of the seed chapter, in column-vector form.

Every matrix here is the transpose of the chapter's printed row-vector matrix
(``M_seed == T.T``; see :mod:`frames.textbook` for the printed forms).
All functions accept leading batch dimensions and return the same leading shape.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from frames.checks import ORTHONORMAL_TOL, as_array, as_finite_array, orthonormal_error, unit
from frames.errors import InvalidTransformError

__all__ = [
    "identity",
    "translation",
    "scaling",
    "rot_x",
    "rot_y",
    "rot_z",
    "axis_angle",
    "rotation_about_line",
    "align_z",
    "coordinate_change",
    "invert",
    "apply",
    "blocks",
    "Blocks",
    "skew",
    "rodrigues",
    "rigid_inverse",
]


def identity(shape: tuple[int, ...] = ()) -> np.ndarray:
    """Identity transforms of shape ``shape + (4, 4)``.

    Parameters
    ----------
    shape : tuple of int
        Leading batch shape.

    Returns
    -------
    ndarray, shape shape + (4, 4)
    """
    out = np.zeros(shape + (4, 4))
    out[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    return out


def translation(t) -> np.ndarray:
    """Translation ``T(tx, ty, tz)`` (seed 7.2.1 (1)): ``p' = p + t``.

    Parameters
    ----------
    t : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    t = as_array(t, (3,), "translation")
    T = identity(t.shape[:-1])
    T[..., :3, 3] = t
    return T


def scaling(s, fixed_point=None) -> np.ndarray:
    """Scaling ``S(sx, sy, sz)`` about the origin or about ``fixed_point`` (seed 7.2.1 (2)).

    About a fixed point the chapter's product ``T(−xf,−yf,−zf)·S·T(xf,yf,zf)``
    gives translation ``(1 − s)·f``.

    Parameters
    ----------
    s : float or array_like, shape (..., 3)
        Scale factors (a scalar scales uniformly). Zero would collapse space and is rejected.
    fixed_point : array_like, shape (..., 3), optional

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    s = as_finite_array(s, "scale factors")
    if s.ndim == 0 or s.shape[-1] != 3:
        s = np.repeat(s[..., None], 3, axis=-1)
    if np.any(s == 0):
        raise InvalidTransformError(f"scaling: scale factors {s.tolist()} contain 0, expected non-zero")
    f = np.zeros(3) if fixed_point is None else as_array(fixed_point, (3,), "fixed_point")
    shape = np.broadcast_shapes(s.shape, f.shape)[:-1]
    T = identity(shape)
    T[..., [0, 1, 2], [0, 1, 2]] = s
    T[..., :3, 3] = (1.0 - s) * f
    return T


def _axis_rotation(angle, i: int, j: int) -> np.ndarray:
    # Rotation in the (i, j) plane, positive by the right-hand rule (seed 7.2.1 (3)).
    a = as_finite_array(angle, "angle")
    c, s = np.cos(a), np.sin(a)
    T = identity(a.shape)
    T[..., i, i] = c
    T[..., i, j] = -s
    T[..., j, i] = s
    T[..., j, j] = c
    return T


def rot_x(alpha) -> np.ndarray:
    """Rotation ``Rx(α)`` about x: ``y' = y cosα − z sinα``, ``z' = y sinα + z cosα``.

    Parameters
    ----------
    alpha : float or array_like, shape (...)
        The angle α (rad), positive by the right-hand rule (seed 7.2.1 (3)).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    return _axis_rotation(alpha, 1, 2)


def rot_y(beta) -> np.ndarray:
    """Rotation ``Ry(β)`` about y: ``z' = z cosβ − x sinβ``, ``x' = z sinβ + x cosβ``.

    Parameters
    ----------
    beta : float or array_like, shape (...)
        The angle β (rad), positive by the right-hand rule (seed 7.2.1 (3)).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    return _axis_rotation(beta, 2, 0)


def rot_z(gamma) -> np.ndarray:
    """Rotation ``Rz(γ)`` about z: ``x' = x cosγ − y sinγ``, ``y' = x sinγ + y cosγ``.

    Parameters
    ----------
    gamma : float or array_like, shape (...)
        The angle γ (rad), positive by the right-hand rule (seed 7.2.1 (3)).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    return _axis_rotation(gamma, 0, 1)


def skew(a: np.ndarray) -> np.ndarray:
    """The chapter's ``A*`` (7.2.3): the cross-product matrix, ``A* v = a × v``.

    Parameters
    ----------
    a : ndarray, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    z = np.zeros(a.shape[:-1])
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    return np.stack([np.stack([z, -az, ay], -1), np.stack([az, z, -ax], -1), np.stack([-ay, ax, z], -1)], -2)


def rodrigues(a: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``M = Â + cosθ·(I − Â) + sinθ·A*`` (7.2.3) for unit axes ``a`` (no checks; hot path).

    Parameters
    ----------
    a : ndarray, shape (..., 3)
        Unit axes.
    angle : ndarray, shape (...)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    c = np.cos(angle)[..., None, None]
    s = np.sin(angle)[..., None, None]
    outer = a[..., :, None] * a[..., None, :]
    return outer + c * (np.eye(3) - outer) + s * skew(a)


def axis_angle(axis, angle, point=None) -> np.ndarray:
    """Rotation by ``angle`` about the line through ``point`` along ``axis`` (seed 7.2.3).

    ``M = Â + cosθ(I − Â) + sinθ·A*`` and, about a line through ``P1``,
    ``R(θ) = T·Mᵀ·T⁻¹`` in the chapter's row form, i.e. ``T(P1) · M · T(−P1)`` here.

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Direction; normalized here. Zero length raises :class:`InvalidTransformError`.
    angle : float or array_like, shape (...)
    point : array_like, shape (..., 3), optional
        A point on the axis (the origin when omitted).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    a = unit(axis, "axis_angle axis")
    th = as_finite_array(angle, "axis_angle angle")
    shape = np.broadcast_shapes(a.shape[:-1], th.shape)
    T = identity(shape)
    M = rodrigues(a, th)
    T[..., :3, :3] = M
    if point is not None:
        p = as_array(point, (3,), "axis_angle point")
        T = T * np.ones(p.shape[:-1] + (1, 1))
        T[..., :3, 3] = p - np.einsum("...ij,...j->...i", M, p)
    return T


def rotation_about_line(p1, p2, angle) -> np.ndarray:
    """Rotation about the line from ``p1`` to ``p2``, axis ``(P2 − P1)/|P2 − P1|`` (7.2.3).

    Parameters
    ----------
    p1, p2 : array_like, shape (..., 3)
        Two distinct points of the axis (the seed's P1, P2).
    angle : float or array_like, shape (...)
        Rotation angle θ (rad).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    p1 = as_array(p1, (3,), "rotation_about_line p1")
    p2 = as_array(p2, (3,), "rotation_about_line p2")
    if np.any(np.all(p2 == p1, axis=-1)):
        raise InvalidTransformError(f"rotation_about_line: P1 == P2 == {p1.tolist()}, expected two distinct points")
    return axis_angle(p2 - p1, angle, point=p1)


def align_z(v) -> np.ndarray:
    """``A_V = Rx(α)·Ry(β)`` of the 7.2.2 example: turns ``V = (a, b, c)`` onto +z.

    ``sinα = b/√(b²+c²)``, ``cosα = c/√(b²+c²)``, ``sinβ = −a/|V|``,
    ``cosβ = √(b²+c²)/|V|``. When ``b = c = 0`` (V along x) the chapter's
    formula divides by zero; any α then leaves V fixed, and α = 0 is used.
    Returned in column form (``align_z(v) @ v`` is ``|V|·ẑ``), i.e. ``Ry(β) @ Rx(α)``.

    Parameters
    ----------
    v : array_like, shape (..., 3)
        The direction V = (a, b, c); zero length raises.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        Column form (the transpose of the chapter's printed matrix).
    """
    v = unit(v, "align_z vector")  # the angles depend on the direction only; scaling first avoids overflow
    n = np.ones(v.shape[:-1])
    a, b, c = v[..., 0], v[..., 1], v[..., 2]
    r = np.hypot(b, c)
    along_x = r < 1e-15 * n
    r_safe = np.where(along_x, 1.0, r)
    sa = np.where(along_x, 0.0, b / r_safe)
    ca = np.where(along_x, 1.0, c / r_safe)
    sb, cb = -a / n, r / n
    T = identity(v.shape[:-1])
    # Column form of Rx(α) then Ry(β): rows of (Rx_row Ry_row)ᵀ.
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2] = cb, sb * sa, sb * ca
    T[..., 1, 0], T[..., 1, 1], T[..., 1, 2] = 0.0, ca, -sa
    T[..., 2, 0], T[..., 2, 1], T[..., 2, 2] = -sb, cb * sa, cb * ca
    return T


def coordinate_change(origin, x_axis, y_axis, z_axis) -> np.ndarray:
    """Coordinate change into a new frame ``o'x'y'z'`` (seed 7.3).

    The new frame has origin ``(x0, y0, z0)`` and unit axes ``u'x, u'y, u'z``
    in old coordinates. The chapter's row-form matrix is ``T(−x0,−y0,−z0)·R``
    with the axes as the columns of ``R``; this returns its transpose
    ``T_new_old`` so that ``p_new = T_new_old @ p_old``. Left-handed frames
    (det −1) are allowed, as the chapter remarks.

    Raises
    ------
    InvalidTransformError
        If the axes are not orthonormal within 1e-9.

    Parameters
    ----------
    origin : array_like, shape (..., 3)
        ``(x0, y0, z0)``, the new origin in old coordinates.
    x_axis, y_axis, z_axis : array_like, shape (..., 3)
        The new unit axes u'x, u'y, u'z in old coordinates.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        ``T_new_old``: ``p_new = T_new_old @ p_old``.
    """
    o = as_array(origin, (3,), "coordinate_change origin")
    U = np.stack(
        [as_array(x_axis, (3,), "x_axis"), as_array(y_axis, (3,), "y_axis"), as_array(z_axis, (3,), "z_axis")], axis=-2
    )  # rows are the new axes
    err = orthonormal_error(np.swapaxes(U, -1, -2))
    if np.any(err > ORTHONORMAL_TOL):
        raise InvalidTransformError(
            f"coordinate_change: axes are not orthonormal (max |UᵀU − I| = {float(np.max(err)):.3g})"
        )
    shape = np.broadcast_shapes(o.shape[:-1], U.shape[:-2])
    T = identity(shape)
    T[..., :3, :3] = U
    T[..., :3, 3] = -np.einsum("...ij,...j->...i", U, o)
    return T


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """``[Rᵀ, −Rᵀt]`` for rigid ``(..., 4, 4)`` (no checks: for callers that know T is rigid).

    Parameters
    ----------
    T : ndarray, shape (..., 4, 4)
        Rigid transforms ``T_a_b``.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        ``T_b_a``.
    """
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ T[..., :3, 3:4])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def invert(T, rigid: bool | None = None) -> np.ndarray:
    """Inverse of ``(..., 4, 4)`` transforms.

    Rigid transforms (orthonormal 3×3, possibly left-handed, last row 0 0 0 1)
    use ``[Rᵀ, −Rᵀt]``; anything else (scaling, perspective) a general inverse.
    ``rigid=True`` skips the test when the caller knows.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
    rigid : bool, optional

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    T = as_array(T, (4, 4), "invert")
    if rigid is None:
        R = T[..., :3, :3]
        rigid = bool(np.all(orthonormal_error(R) < ORTHONORMAL_TOL)) and bool(
            np.all(T[..., 3, :] == (0.0, 0.0, 0.0, 1.0))
        )
    if rigid:
        return rigid_inverse(T)
    det = np.linalg.det(T)
    if np.any(np.abs(det) < 1e-300):
        raise InvalidTransformError("invert: singular matrix (det = 0), expected an invertible transform")
    return np.linalg.inv(T)


def apply(T, points) -> np.ndarray:
    """Map points ``(..., 3)`` by ``T (..., 4, 4)``: ``p' = T p`` with homogeneous divide.

    The divide by ``w = T[3] · (p, 1)`` happens only where the perspective row
    (7.2.4 block (3), (4)) is not ``0 0 0 1``.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ``T_target_source``.
    points : array_like, shape (..., 3)
        Points in the source frame.

    Returns
    -------
    ndarray, shape (..., 3)
        The points in the target frame.
    """
    T = as_array(T, (4, 4), "apply transform")
    p = as_array(points, (3,), "apply points")
    return _apply_unchecked(T, p)


_CHUNK = 8192


def _apply_unchecked(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    R, t = T[..., :3, :3], T[..., :3, 3]
    if T.ndim == 2:
        # One transform, many points: BLAS on cache-sized chunks written into one output.
        flat = p.reshape(-1, 3)
        out = np.empty_like(flat)
        Rt = np.ascontiguousarray(R.T)
        for i in range(0, len(flat), _CHUNK):
            o = out[i : i + _CHUNK]
            np.matmul(flat[i : i + _CHUNK], Rt, out=o)
            o += t
        out = out.reshape(p.shape)
    else:
        out = np.einsum("...ij,...j->...i", R, p) + t
    bottom = T[..., 3, :]
    if np.any(bottom != (0.0, 0.0, 0.0, 1.0)):
        w = np.einsum("...j,...j->...", bottom[..., :3], p) + bottom[..., 3]
        if np.any(w == 0):
            raise InvalidTransformError("apply: a point maps to infinity (w = 0)")
        out = out / w[..., None]
    return out


class Blocks(NamedTuple):
    """The four functional blocks of a 4×4 (seed 7.2.4), in column form."""

    linear: np.ndarray  #: (1) 3×3 linear part: rotation, scaling, shear
    translation: np.ndarray  #: (2) translation, the last column here (last row in the seed)
    perspective: np.ndarray  #: (3) perspective, the last row here (last column in the seed)
    scale: np.ndarray  #: (4) overall scale factor s


def blocks(T) -> Blocks:
    """Split ``(..., 4, 4)`` into the seed's 7.2.4 functional blocks.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)

    Returns
    -------
    Blocks
        ``linear (..., 3, 3)``, ``translation (..., 3)``, ``perspective (..., 3)``, ``scale (...)``.
    """
    T = as_array(T, (4, 4), "blocks")
    return Blocks(T[..., :3, :3].copy(), T[..., :3, 3].copy(), T[..., 3, :3].copy(), T[..., 3, 3].copy())
