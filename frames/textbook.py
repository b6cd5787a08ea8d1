"""The chapter's matrices exactly as printed: row-vector form, ``(x' y' z' 1) = (x y z 1)·M``.

Each function builds its matrix entry by entry from the printed formula,
independently of :mod:`frames.transforms`, so tests can hold one against the
other (``M_seed == T.T``). Scalars in, a 4×4 out (numpy broadcasting works too).
Section numbers refer to the seed chapter "三维变换".
"""

from __future__ import annotations

import numpy as np

from frames.errors import InvalidTransformError


def _m(rows) -> np.ndarray:
    """Stack nested rows of scalars/arrays into ``(..., 4, 4)``."""
    rows = [[np.asarray(e, dtype=float) for e in r] for r in rows]
    shape = np.broadcast_shapes(*(e.shape for r in rows for e in r))
    return np.stack([np.stack([np.broadcast_to(e, shape) for e in r], -1) for r in rows], -2)


def T(tx, ty, tz) -> np.ndarray:
    """7.2.1 (1) translation: the last row is ``tx ty tz 1``.

    Parameters
    ----------
    tx, ty, tz : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return _m([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [tx, ty, tz, 1]])


def S(sx, sy, sz) -> np.ndarray:
    """7.2.1 (2) scaling about the origin.

    Parameters
    ----------
    sx, sy, sz : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return _m([[sx, 0, 0, 0], [0, sy, 0, 0], [0, 0, sz, 0], [0, 0, 0, 1]])


def S_fixed_product(sx, sy, sz, xf, yf, zf) -> np.ndarray:
    """7.2.1 (2) about a fixed point, as the product ``T(−xf,−yf,−zf)·S(sx,sy,sz)·T(xf,yf,zf)``.

    Parameters
    ----------
    sx, sy, sz, xf, yf, zf : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return T(-xf, -yf, -zf) @ S(sx, sy, sz) @ T(xf, yf, zf)


def S_fixed(sx, sy, sz, xf, yf, zf) -> np.ndarray:
    """7.2.1 (2) about a fixed point, the printed closed form: last row ``(1−s)·f``.

    Parameters
    ----------
    sx, sy, sz, xf, yf, zf : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return _m([[sx, 0, 0, 0], [0, sy, 0, 0], [0, 0, sz, 0], [(1 - sx) * xf, (1 - sy) * yf, (1 - sz) * zf, 1]])


def Rx(alpha) -> np.ndarray:
    """7.2.1 (3) rotation about x, as printed.

    Parameters
    ----------
    alpha : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    c, s = np.cos(alpha), np.sin(alpha)
    return _m([[1, 0, 0, 0], [0, c, s, 0], [0, -s, c, 0], [0, 0, 0, 1]])


def Ry(beta) -> np.ndarray:
    """7.2.1 (3) rotation about y, as printed (note the sign pattern differs from Rx, Rz).

    Parameters
    ----------
    beta : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    c, s = np.cos(beta), np.sin(beta)
    return _m([[c, 0, -s, 0], [0, 1, 0, 0], [s, 0, c, 0], [0, 0, 0, 1]])


def Rz(gamma) -> np.ndarray:
    """7.2.1 (3) rotation about z, as printed.

    Parameters
    ----------
    gamma : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    c, s = np.cos(gamma), np.sin(gamma)
    return _m([[c, s, 0, 0], [-s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def R_parallel_x(alpha, y0, z0) -> np.ndarray:
    """7.2.2 item 1: rotation about the line ``y = y0, z = z0`` parallel to x, ``T·Rx(α)·T⁻¹``.

    ``T`` moves the line onto the x axis, ``T = T(0, −y0, −z0)``.

    Parameters
    ----------
    alpha, y0, z0 : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return T(0, -y0, -z0) @ Rx(alpha) @ T(0, y0, z0)


def _v_parts(a, b, c):
    bc = np.sqrt(b * b + c * c)
    n = np.sqrt(a * a + b * b + c * c)
    if np.any(n == 0):
        raise InvalidTransformError("A_V: V = (0, 0, 0) has no direction")
    if np.any(bc == 0):
        raise InvalidTransformError(
            "A_V: V lies on the x axis (b = c = 0), where the printed sin α, cos α divide by zero; "
            "use frames.transforms.align_z, which handles it"
        )
    return bc, n


def Rx_alpha_of_V(a, b, c) -> np.ndarray:
    """7.2.2 example: ``Rx(α)`` with ``sinα = b/√(b²+c²)``, ``cosα = c/√(b²+c²)``, as printed.

    Parameters
    ----------
    a, b, c : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    bc, _ = _v_parts(a, b, c)
    return _m([[1, 0, 0, 0], [0, c / bc, b / bc, 0], [0, -b / bc, c / bc, 0], [0, 0, 0, 1]])


def Ry_beta_of_V(a, b, c) -> np.ndarray:
    """7.2.2 example: ``Ry(β)`` with ``sinβ = −a/|V|``, ``cosβ = √(b²+c²)/|V|``, as printed.

    Parameters
    ----------
    a, b, c : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    bc, n = _v_parts(a, b, c)
    return _m([[bc / n, 0, a / n, 0], [0, 1, 0, 0], [-a / n, 0, bc / n, 0], [0, 0, 0, 1]])


def A_V(a, b, c) -> np.ndarray:
    """7.2.2 example: ``A_V = Rx(α)·Ry(β)`` turning ``V = (a, b, c)`` onto +z.

    Parameters
    ----------
    a, b, c : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return Rx_alpha_of_V(a, b, c) @ Ry_beta_of_V(a, b, c)


def R_arbitrary_composite(p1, p2, theta) -> np.ndarray:
    """7.2.2: ``R(θ) = T·Rx(α)·Ry(β)·Rz(θ)·Ry⁻¹(β)·Rx⁻¹(α)·T⁻¹`` about the line P1→P2.

    ``T = T(−P1)`` takes the axis through the origin; ``Rx(α)Ry(β)`` is ``A_V`` for
    ``V = P2 − P1``. The inverses of the rotations are their transposes.

    Parameters
    ----------
    p1, p2, theta : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    p1 = np.asarray(p1, float)
    v = np.asarray(p2, float) - p1
    rx, ry = Rx_alpha_of_V(*v), Ry_beta_of_V(*v)
    return T(*-p1) @ rx @ ry @ Rz(theta) @ np.swapaxes(ry, -1, -2) @ np.swapaxes(rx, -1, -2) @ T(*p1)


def A_hat(ax, ay, az) -> np.ndarray:
    """7.2.3: ``Â``, the outer product of the unit axis with itself (3×3).

    Parameters
    ----------
    ax, ay, az : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return np.array([[ax * ax, ax * ay, ax * az], [ay * ax, ay * ay, ay * az], [az * ax, az * ay, az * az]])


def A_star(ax, ay, az) -> np.ndarray:
    """7.2.3: ``A*`` as printed (3×3).

    Parameters
    ----------
    ax, ay, az : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return np.array([[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]])


def M_simple(axis, theta) -> np.ndarray:
    """7.2.3: ``M = Â + cosθ·(I − Â) + sinθ·A*`` for a unit axis (3×3); ``P' = P·Mᵀ``.

    Parameters
    ----------
    axis, theta : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    ax, ay, az = axis
    Ah = A_hat(ax, ay, az)
    return Ah + np.cos(theta) * (np.eye(3) - Ah) + np.sin(theta) * A_star(ax, ay, az)


def R_arbitrary_simple(p1, p2, theta) -> np.ndarray:
    """7.2.3: ``R(θ) = T·Mᵀ·T⁻¹`` with axis ``A = (P2 − P1)/|P2 − P1|`` (row form, 4×4).

    Parameters
    ----------
    p1, p2, theta : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    p1 = np.asarray(p1, float)
    v = np.asarray(p2, float) - p1
    n = np.linalg.norm(v)
    if n == 0:
        raise InvalidTransformError("R_arbitrary_simple: P1 == P2, the axis has no direction")
    Mt = np.eye(4)
    Mt[:3, :3] = M_simple(v / n, theta).T
    return T(*-p1) @ Mt @ T(*p1)


def blocks(M) -> dict:
    """7.2.4: the printed partition of a row-form 4×4.

    (1) ``M[:3, :3]`` three-dimensional linear part, (2) ``M[3, :3]`` translation,
    (3) ``M[:3, 3]`` perspective, (4) ``M[3, 3]`` overall scale.

    Parameters
    ----------
    M : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    dict
        The four blocks of 7.2.4 in the chapter's row layout.
    """
    M = np.asarray(M, float)
    return {"linear": M[:3, :3], "translation": M[3, :3], "perspective": M[:3, 3], "scale": M[3, 3]}


def T_translate_to_new_origin(x0, y0, z0) -> np.ndarray:
    """7.3 step 1: ``T(−x0, −y0, −z0)``, as printed.

    Parameters
    ----------
    x0, y0, z0 : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return _m([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [-x0, -y0, -z0, 1]])


def R_axes(ux, uy, uz) -> np.ndarray:
    """7.3 step 2: ``R`` with the new unit axes ``u'x, u'y, u'z`` as its columns.

    Parameters
    ----------
    ux, uy, uz : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    ux, uy, uz = (np.asarray(u, float) for u in (ux, uy, uz))
    R = np.eye(4)
    R[:3, 0], R[:3, 1], R[:3, 2] = ux, uy, uz
    return R


def coordinate_change(origin, ux, uy, uz) -> np.ndarray:
    """7.3: ``T(−x0,−y0,−z0)·R``; ``(x', y', z', 1) = (x, y, z, 1)·T·R``.

    Parameters
    ----------
    origin, ux, uy, uz : float or array_like
        As the chapter names them (lengths in metres, angles in radians).

    Returns
    -------
    ndarray, shape (4, 4)
        Row form, exactly as the chapter prints it (``(x' y' z' 1) = (x y z 1)·M``).
    """
    return T_translate_to_new_origin(*origin) @ R_axes(ux, uy, uz)
