"""Rotation representations: rotation vectors, quaternions (x, y, z, w), RPY, UR pose vectors.

All functions are batched over leading dimensions. Matrices may be given as
``(..., 3, 3)`` or ``(..., 4, 4)`` (the rotation block is used). Converting a
reflection (det −1, a left-handed frame) to a rotation representation raises
:class:`~frames.errors.InvalidTransformError`: no rotation describes it.
"""

from __future__ import annotations

import math

import numpy as np

from frames.checks import as_array, check_rigid, check_rotation, orthonormal_columns, scaled_norm
from frames.errors import InvalidTransformError
from frames.transforms import identity, skew

__all__ = [
    "rotvec_to_matrix",
    "matrix_to_rotvec",
    "quat_to_matrix",
    "matrix_to_quat",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "pose_to_matrix",
    "matrix_to_pose",
    "pose_error",
    "quat_to_rotvec",
    "rotvec_to_quat",
    "rotation_angle",
    "euler_to_matrix",
    "matrix_to_euler",
    "exp_so3",
    "log_so3",
    "exp_se3",
    "log_se3",
    "pq_to_matrix",
    "matrix_to_pq",
]

_SMALL = 1e-4  # below this angle the Taylor series are exact to double precision


def _rotation_block(R, what: str) -> np.ndarray:
    R = np.asarray(R, dtype=np.float64)
    return check_rotation(R[..., :3, :3] if R.shape[-2:] == (4, 4) else R, what)


def _sinc_terms(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sinθ/θ`` and ``(1 − cosθ)/θ²``, with series near 0."""
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    a = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, (1.0 - np.cos(t)) / (t * t))
    return a, b


def rotvec_to_matrix(rotvec) -> np.ndarray:
    """Rotation vector (axis × angle) to a 3×3 matrix: ``I + (sinθ/θ)K + ((1−cosθ)/θ²)K²``.

    This is the seed's 7.2.3 ``M = Â + cosθ(I − Â) + sinθ·A*`` with ``K = θ·A*``.

    Parameters
    ----------
    rotvec : array_like, shape (..., 3)
        Axis times angle (rad). Any length; huge vectors keep their direction.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    v = as_array(rotvec, (3,), "rotation vector")
    flat = v.reshape(-1, 3)
    out = np.empty((len(flat), 3, 3))
    for s in range(0, len(flat), _CHUNK):  # chunks keep the temporaries small at any batch size
        out[s : s + _CHUNK] = _rotvec_to_matrix(flat[s : s + _CHUNK])
    return out.reshape(v.shape[:-1] + (3, 3))


_CHUNK = 16384


def _rotvec_to_matrix(v: np.ndarray) -> np.ndarray:
    # The angle only matters modulo 2π; a huge vector keeps its direction and loses nothing here.
    theta = scaled_norm(v)
    big = theta > 1e6
    if big.any():  # reduce the angle first so that θ² and K² stay finite
        axis = v[big] / theta[big, None]
        th = np.mod(theta[big], 2 * np.pi)
        v = v.copy()
        v[big] = axis * th[:, None]
        theta = theta.copy()
        theta[big] = th
    a, b = _sinc_terms(theta)
    K = skew(v)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def matrix_to_quat(R) -> np.ndarray:
    """Rotation matrix to a unit quaternion ``(x, y, z, w)`` with ``w ≥ 0``.

    Shepperd's method: the largest of ``w, x, y, z`` is taken from the diagonal,
    the rest from off-diagonal sums, so it is accurate at every angle including π.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3) or (..., 4, 4)
        Rotation matrices (the 3×3 block of a 4×4 is used); a reflection raises.

    Returns
    -------
    ndarray, shape (..., 4)
        ``(x, y, z, w)`` with ``w ≥ 0``.
    """
    R = _rotation_block(R, "matrix_to_quat")
    return _matrix_to_quat(R)


def _matrix_to_quat(R: np.ndarray) -> np.ndarray:
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    cand = np.stack([tr, m00, m11, m22], -1)
    k = np.argmax(cand, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s01, s02, s12 = R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        rw = np.sqrt(np.maximum(1.0 + tr, 0.0)) * 2  # 4w
        rx = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 0.0)) * 2
        ry = np.sqrt(np.maximum(1.0 - m00 + m11 - m22, 0.0)) * 2
        rz = np.sqrt(np.maximum(1.0 - m00 - m11 + m22, 0.0)) * 2
        options = [
            np.stack([d21 / rw, d02 / rw, d10 / rw, rw / 4], -1),
            np.stack([rx / 4, s01 / rx, s02 / rx, d21 / rx], -1),
            np.stack([s01 / ry, ry / 4, s12 / ry, d02 / ry], -1),
            np.stack([s02 / rz, s12 / rz, rz / 4, d10 / rz], -1),
        ]
    for i, opt in enumerate(options):
        sel = k == i
        q[sel] = opt[sel]
    q *= np.where(q[..., 3:] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _unit_quat(quat) -> np.ndarray:
    q = as_array(quat, (4,), "quaternion (x, y, z, w)")
    n = scaled_norm(q)[..., None]
    if np.any(n < 1e-12):
        raise InvalidTransformError("quaternion: zero norm, expected (x, y, z, w) with |q| = 1")
    return q / n


def quat_to_matrix(quat) -> np.ndarray:
    """Quaternion ``(x, y, z, w)`` (normalized here) to a 3×3 rotation matrix.

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        ``(x, y, z, w)``, scalar last; normalized here (zero norm raises).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = _unit_quat(quat)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def quat_to_rotvec(quat) -> np.ndarray:
    """Quaternion ``(x, y, z, w)`` to a rotation vector with angle in ``[0, π]``.

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        ``(x, y, z, w)``.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    return _quat_to_rotvec(_unit_quat(quat))


def _quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    q = q * np.where(q[..., 3:] < 0, -1.0, 1.0)
    v, w = q[..., :3], q[..., 3]
    s = np.linalg.norm(v, axis=-1)
    theta = 2.0 * np.arctan2(s, w)
    small = s < 1e-8
    # θ/s → 2/w·(1 + s²/(3w²)) as s → 0
    factor = np.where(small, 2.0 / np.where(w == 0, 1.0, w) * (1 - s * s / 3.0), theta / np.where(small, 1.0, s))
    return v * factor[..., None]


def rotvec_to_quat(rotvec) -> np.ndarray:
    """Rotation vector to quaternion ``(x, y, z, w)``, ``w ≥ 0``.

    Parameters
    ----------
    rotvec : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 4)
    """
    v = as_array(rotvec, (3,), "rotation vector")
    theta = scaled_norm(v)
    big = theta > 1e6
    if np.any(big):  # the angle modulo 4π (a quaternion's period), direction kept
        v = np.where(big[..., None], v / np.where(big, theta, 1.0)[..., None] * np.mod(theta, 4 * np.pi)[..., None], v)
        theta = np.where(big, np.mod(theta, 4 * np.pi), theta)
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    half = np.where(small, 0.5 - theta * theta / 48.0, np.sin(t / 2) / t)
    q = np.concatenate([v * half[..., None], np.cos(theta / 2)[..., None]], -1)
    return q * np.where(q[..., 3:] < 0, -1.0, 1.0)


def matrix_to_rotvec(R) -> np.ndarray:
    """Rotation matrix to rotation vector ``axis × angle``, angle in ``[0, π]``.

    At exactly π both ``±axis·π`` describe the same rotation; the one returned
    comes from the quaternion with ``w = 0`` chosen by Shepperd's method.
    Compare poses by matrix (:func:`pose_error`), never by raw rotation vector.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3) or (..., 4, 4)
        Rotation matrices (the 3×3 block of a 4×4 is used); a reflection raises.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    return _quat_to_rotvec(_matrix_to_quat(_rotation_block(R, "matrix_to_rotvec")))


def rpy_to_matrix(rpy) -> np.ndarray:
    """Roll, pitch, yaw to ``R = Rz(yaw)·Ry(pitch)·Rx(roll)`` (UR's and ROS's convention).

    Parameters
    ----------
    rpy : array_like, shape (..., 3)
        Roll, pitch, yaw (rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    a = as_array(rpy, (3,), "rpy")
    cr, cp, cy = np.cos(a[..., 0]), np.cos(a[..., 1]), np.cos(a[..., 2])
    sr, sp, sy = np.sin(a[..., 0]), np.sin(a[..., 1]), np.sin(a[..., 2])
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
            np.stack([-sp, cp * sr, cp * cr], -1),
        ],
        -2,
    )


def matrix_to_rpy(R) -> np.ndarray:
    """Rotation matrix to ``(roll, pitch, yaw)``, pitch in ``[−π/2, π/2]``.

    At gimbal lock (pitch = ±π/2) roll is set to 0 and yaw carries the rest.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3) or (..., 4, 4)
        Rotation matrices (the 3×3 block of a 4×4 is used); a reflection raises.

    Returns
    -------
    ndarray, shape (..., 3)
        Roll, pitch, yaw (rad).
    """
    R = _rotation_block(R, "matrix_to_rpy")
    pitch = np.arctan2(-R[..., 2, 0], np.hypot(R[..., 0, 0], R[..., 1, 0]))
    lock = np.hypot(R[..., 0, 0], R[..., 1, 0]) < 1e-12
    roll = np.where(lock, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    yaw = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack([roll, pitch, yaw], -1)


def pose_to_matrix(pose) -> np.ndarray:
    """UR pose vector ``[x, y, z, rx, ry, rz]`` (position + rotation vector) to a 4×4.

    Parameters
    ----------
    pose : array_like, shape (..., 6)
        ``[x, y, z, rx, ry, rz]``: metres and a rotation vector (rad).

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    p = as_array(pose, (6,), "UR pose [x, y, z, rx, ry, rz]")
    T = identity(p.shape[:-1])
    T[..., :3, :3] = rotvec_to_matrix(p[..., 3:])
    T[..., :3, 3] = p[..., :3]
    return T


def matrix_to_pose(T) -> np.ndarray:
    """4×4 to a UR pose vector ``[x, y, z, rx, ry, rz]`` (angle in ``[0, π]``).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Rigid transforms (a reflection raises).

    Returns
    -------
    ndarray, shape (..., 6)
    """
    if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
        pose = _pose_one(T)  # the latency path of one pose (a simulator's 500 Hz stream)
        if pose is not None:
            return pose
    T = as_array(T, (4, 4), "matrix_to_pose")
    return np.concatenate([T[..., :3, 3], matrix_to_rotvec(T)], -1)


def _pose_one(T: np.ndarray) -> np.ndarray | None:
    """:func:`matrix_to_pose` of one finite rotation in scalar arithmetic (the same Shepperd branch and
    signs as the batched path); None where the general path must decide (not a rotation, NaN)."""
    (a, b, c, x), (d, e, f, y), (g, h, i, z) = T[:3].tolist()
    q = _quat_one(a, b, c, d, e, f, g, h, i)
    if q is None:
        return None
    vx, vy, vz, w = q
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    f = 2.0 / (w if w != 0 else 1.0) * (1 - s * s / 3.0) if s < 1e-8 else 2.0 * math.atan2(s, w) / s
    return np.array([x, y, z, vx * f, vy * f, vz * f])


def _quat_one(a, b, c, d, e, f, g, h, i) -> tuple[float, float, float, float] | None:
    """The unit quaternion ``(x, y, z, w)``, ``w >= 0``, of the rotation with rows ``(a b c)(d e f)(g h i)``
    by Shepperd's method exactly as :func:`matrix_to_quat` (the first of equal candidates, as numpy's
    argmax); None when it is no rotation within ``ORTHONORMAL_TOL`` (or not finite, or a reflection)."""
    if not orthonormal_columns(a, d, g, b, e, h, c, f, i):
        return None
    if a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) < 0:
        return None  # a reflection: the general path says so
    tr = a + e + i
    k, best = 0, tr
    for kk, cand in ((1, a), (2, e), (3, i)):
        if cand > best:
            k, best = kk, cand
    if k == 0:
        r = math.sqrt(max(1.0 + tr, 0.0)) * 2
        q = ((h - f) / r, (c - g) / r, (d - b) / r, r / 4)
    elif k == 1:
        r = math.sqrt(max(1.0 + a - e - i, 0.0)) * 2
        q = (r / 4, (b + d) / r, (c + g) / r, (h - f) / r)
    elif k == 2:
        r = math.sqrt(max(1.0 - a + e - i, 0.0)) * 2
        q = ((b + d) / r, r / 4, (f + h) / r, (c - g) / r)
    else:
        r = math.sqrt(max(1.0 - a - e + i, 0.0)) * 2
        q = ((c + g) / r, (f + h) / r, r / 4, (d - b) / r)
    sign = -1.0 if q[3] < 0 else 1.0
    n = sign * math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q[0] / n, q[1] / n, q[2] / n, q[3] / n


def rotation_angle(R) -> np.ndarray:
    """Angle in ``[0, π]`` of rotation matrices, accurate at 0 and π (atan2 of sin and cos parts).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (...)
    """
    R = np.asarray(R, dtype=np.float64)
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = 0.5 * np.linalg.norm(v, axis=-1)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    return np.arctan2(s, c)


def pose_error(T_a, T_b) -> tuple[np.ndarray, np.ndarray]:
    """Distance between poses: position error (m) and rotation angle (rad) of ``R_aᵀ R_b``.

    Compares matrices, so the two spellings of a rotation vector at π agree.

    Parameters
    ----------
    T_a, T_b : array_like, shape (..., 4, 4)
        Poses in the same frame; broadcast together.

    Returns
    -------
    position : ndarray, shape (...)
        ``|p_a − p_b|`` (m).
    angle : ndarray, shape (...)
        Rotation angle of ``R_aᵀ R_b`` (rad), in ``[0, π]``.
    """
    T_a = as_array(T_a, (4, 4), "pose_error T_a")
    T_b = as_array(T_b, (4, 4), "pose_error T_b")
    dp = np.linalg.norm(T_a[..., :3, 3] - T_b[..., :3, 3], axis=-1)
    rel = np.swapaxes(T_a[..., :3, :3], -1, -2) @ T_b[..., :3, :3]
    return dp, rotation_angle(rel)


# ---------------------------------------------------------------- SO(3) and SE(3): exp and log
# A twist is (v, ω), linear part first, as pinocchio's Motion (exp6 / log6): exp_se3 moves along
# the screw for unit time, T = [exp(ω̂), V·v; 0, 1], V = I + (1 − cosθ)/θ²·ω̂ + (θ − sinθ)/θ³·ω̂²;
# log_se3 inverts it with V⁻¹ = I − ½ω̂ + (1/θ²)(1 − θ·sinθ / (2(1 − cosθ)))·ω̂² (series near 0).


def exp_so3(omega) -> np.ndarray:
    """``exp(ω̂)``: rotation matrices ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` (Rodrigues).

    Parameters
    ----------
    omega : array_like, shape (..., 3)

    Returns
    -------
    ndarray
    """
    return rotvec_to_matrix(omega)


def log_so3(R) -> np.ndarray:
    """The rotation vectors ``(..., 3)`` (angle in [0, π]) of rotation matrices ``(..., 3, 3)``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray
    """
    return matrix_to_rotvec(R)


def _cubic_term(theta: np.ndarray) -> np.ndarray:
    """``(θ − sinθ)/θ³``, with its series near 0 (V's third term; the second is :func:`_sinc_terms`')."""
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    return np.where(small, 1.0 / 6.0 - theta * theta / 120.0, (t - np.sin(t)) / (t * t * t))


def exp_se3(twist) -> np.ndarray:
    """Rigid motions ``(..., 4, 4)`` of twists ``(..., 6)`` = ``(v, ω)`` (linear first, as pinocchio's exp6).

    Parameters
    ----------
    twist : array_like, shape (..., 6)

    Returns
    -------
    ndarray
    """
    x = as_array(twist, (6,), "twist (v, ω)")
    v, w = x[..., :3], x[..., 3:]
    theta = np.linalg.norm(w, axis=-1)
    b, c = _sinc_terms(theta)[1], _cubic_term(theta)
    W = skew(w)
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

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transforms.

    Returns
    -------
    ndarray
    """
    T = check_rigid(T, "log_se3", allow_reflection=False)
    w = log_so3(T[..., :3, :3])
    theta = np.linalg.norm(w, axis=-1)
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)
    # (1/θ²)(1 − θ sinθ / (2(1 − cosθ))) → 1/12 + θ²/720 at 0
    d = np.where(small, 1.0 / 12.0 + theta * theta / 720.0, (1.0 - t * np.sin(t) / (2.0 * (1.0 - np.cos(t)))) / (t * t))
    W = skew(w)
    Vinv = np.eye(3) - 0.5 * W + d[..., None, None] * (W @ W)
    out = np.empty(T.shape[:-2] + (6,))
    out[..., :3] = np.einsum("...ij,...j->...i", Vinv, T[..., :3, 3])
    out[..., 3:] = w
    if not np.all(np.isfinite(out)):
        raise InvalidTransformError("log_se3: a pose gave a non-finite twist")
    return out


# ---------------------------------------------------------------- position + quaternion


def pq_to_matrix(pq) -> np.ndarray:
    """Poses ``(..., 4, 4)`` from ``pq (..., 7)`` = ``(x, y, z, qx, qy, qz, qw)`` (ROS's, scalar last).

    Parameters
    ----------
    pq : array_like, shape (..., 7)

    Returns
    -------
    ndarray
    """
    a = as_array(pq, (7,), "pq (x, y, z, qx, qy, qz, qw)")
    T = np.zeros(a.shape[:-1] + (4, 4))
    T[..., :3, :3] = quat_to_matrix(a[..., 3:])
    T[..., :3, 3] = a[..., :3]
    T[..., 3, 3] = 1.0
    return T


def matrix_to_pq(T) -> np.ndarray:
    """``(x, y, z, qx, qy, qz, qw)`` of poses ``(..., 4, 4)`` (the quaternion with ``qw ≥ 0``).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transforms.

    Returns
    -------
    ndarray
    """
    T = as_array(T, (4, 4), "matrix_to_pq")
    out = np.empty(T.shape[:-2] + (7,))
    out[..., :3] = T[..., :3, 3]
    out[..., 3:] = matrix_to_quat(T[..., :3, :3])
    return out


from frames.euler import euler_to_matrix, matrix_to_euler  # noqa: E402  (its own module; no import back)
