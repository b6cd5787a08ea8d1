"""Input checks used once at the public boundary (never inside hot loops).

An internal module shared by the packages: kinematics and drivers call these checks so that every
layer words its errors the same way (documented here; not part of the user-facing API).
"""

from __future__ import annotations

import os
import stat
from typing import TYPE_CHECKING, Any

import numpy as np

from frames.errors import InvalidTransformError

if TYPE_CHECKING:  # numpy.typing costs tens of milliseconds of import time
    import numpy.typing as npt

ORTHONORMAL_TOL = 1e-9
MAX_INPUT_BYTES = 256 * 2**20  # input files larger than this are refused before they are read
MAX_MESH_BYTES = 64 * 2**20  # meshes take ~10× their size in memory once read: 64 MiB is ~0.7 GiB


def mesh_limit() -> int:
    """The largest mesh file read, in bytes: :data:`MAX_MESH_BYTES`, or ``FRAMEKIN_MAX_MESH_MB``
    (mebibytes) from the environment to lift it."""
    raw = os.environ.get("FRAMEKIN_MAX_MESH_MB")
    if not raw:
        return MAX_MESH_BYTES
    try:
        mb = float(raw)
    except ValueError:
        raise ValueError(f"FRAMEKIN_MAX_MESH_MB must be a number of mebibytes, got {raw!r}") from None
    if not mb > 0:
        raise ValueError(f"FRAMEKIN_MAX_MESH_MB must be positive, got {raw!r}")
    return int(min(mb, 2.0**40) * 2**20)


def first_nonfinite_row(a: np.ndarray, chunk: int = 1 << 16) -> int:
    """Index of the first row (along the last axis, leading axes flattened) of ``a`` that holds
    NaN or infinity, or −1. Scans in chunks, so the scratch stays a few hundred KiB at any size
    (``np.isfinite(a).all()`` would allocate a bool per value)."""
    flat = a.reshape(-1)
    for s in range(0, flat.size, chunk):
        ok = np.isfinite(flat[s : s + chunk])
        if not ok.all():
            return (s + int(np.argmin(ok))) // a.shape[-1]
    return -1


def orthonormal_columns(a0, a1, a2, b0, b1, b2, c0, c1, c2, tol: float = ORTHONORMAL_TOL) -> bool:
    """Whether a 3×3 with columns ``(a0 a1 a2)``, ``(b0 b1 b2)``, ``(c0 c1 c2)`` is orthonormal within ``tol``.

    Plain-float arithmetic, about 5x faster than numpy calls on one matrix (the one-pose paths of
    the tree, the rotations and the buffer; compiled as it is by :mod:`frames._root_pose_arrays`). Each
    comparison is written so that NaN fails it: a NaN or infinite entry makes its column's squared
    norm NaN or infinite. A reflection (det −1) passes: the callers decide about it.
    """
    return (
        abs(a0 * a0 + a1 * a1 + a2 * a2 - 1.0) <= tol
        and abs(b0 * b0 + b1 * b1 + b2 * b2 - 1.0) <= tol
        and abs(c0 * c0 + c1 * c1 + c2 * c2 - 1.0) <= tol
        and abs(a0 * b0 + a1 * b1 + a2 * b2) <= tol
        and abs(a0 * c0 + a1 * c1 + a2 * c2) <= tol
        and abs(b0 * c0 + b1 * c1 + b2 * c2) <= tol
    )


def as_float_array(x: Any, what: str, error: type[Exception] = InvalidTransformError) -> np.ndarray:
    """``x`` as a float64 array; complex numbers, strings and non-numbers raise ``error``.

    numpy would silently drop an imaginary part or parse ``"1.5"``; both are mistakes here.
    """
    if isinstance(x, np.ndarray) and x.dtype == np.float64:
        return x
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise error(f"{what}: not an array of numbers ({exc})") from None
    kind = raw.dtype.kind
    if kind == "c":
        raise error(f"{what}: complex values {raw.tolist()!r}, expected real numbers")
    if kind in "USV":
        raise error(f"{what}: {raw.tolist()!r} is text, expected numbers")
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise error(f"{what}: not numeric ({exc})") from None


def as_array(x: Any, tail: tuple[int, ...], what: str) -> np.ndarray:
    """Return ``x`` as float64 with trailing shape ``tail``; reject NaN/inf."""
    a = as_float_array(x, what)
    n = len(tail)
    if a.ndim < n or a.shape[a.ndim - n :] != tail:
        want = "(..., " + ", ".join(map(str, tail)) + ")"
        raise InvalidTransformError(f"{what}: expected shape {want}, got {a.shape}")
    if not np.isfinite(a).all():  # the method: np.all adds a dispatch layer (1.4 µs a call)
        raise InvalidTransformError(f"{what}: contains NaN or infinity")
    return a


def as_finite_array(x: Any, what: str) -> np.ndarray:
    """Return ``x`` as a float64 array of finite numbers (any shape): angles, scale factors."""
    a = as_float_array(x, what)
    if not np.isfinite(a).all():  # the method: np.all adds a dispatch layer (1.4 µs a call)
        raise InvalidTransformError(f"{what}: contains NaN or infinity")
    return a


def scaled_norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis without overflow or underflow (scales by max |a| first).

    ``np.linalg.norm`` squares the entries, so a vector of norm 1e200 gives inf and one of
    norm 1e-200 gives 0.
    """
    m = np.max(np.abs(a), axis=-1, keepdims=True)
    safe = np.where(m > 0, m, 1.0)
    return (m * np.linalg.norm(a / safe, axis=-1, keepdims=True))[..., 0]


def unit(v: Any, what: str = "axis") -> np.ndarray:
    """Normalize vectors ``(..., 3)``; a zero-length vector is an error."""
    a = as_array(v, (3,), what)
    m = np.max(np.abs(a), axis=-1, keepdims=True) if a.size else np.ones(a.shape[:-1] + (1,))
    if np.any(m == 0):
        raise InvalidTransformError(f"{what}: zero-length vector {a.tolist()}, expected a direction")
    s = a / m  # scaled first: the norm of s is in [1, √3], so it neither overflows nor underflows
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def orthonormal_error(R: npt.NDArray[np.float64]) -> np.ndarray:
    """Largest entry of ``|Rᵀ R − I|`` over the trailing 3×3 (batched)."""
    g = np.swapaxes(R, -1, -2) @ R
    return np.abs(g - np.eye(3)).max(axis=(-2, -1))


def check_rotation(R: Any, what: str) -> np.ndarray:
    """Validate ``(..., 3, 3)`` proper rotations: orthonormal and not a reflection (det +1)."""
    R = as_array(R, (3, 3), what)
    err = orthonormal_error(R)
    if err.size and np.any(err > ORTHONORMAL_TOL):
        raise InvalidTransformError(
            f"{what}: not a rotation matrix (max |RᵀR − I| = {float(np.max(err)):.3g}, tolerance {ORTHONORMAL_TOL:g})"
        )
    if R.size and np.any(np.linalg.det(R) < 0):
        raise InvalidTransformError(
            f"{what}: is a reflection (det = −1, a left-handed frame); no rotation vector, "
            "quaternion, RPY or Euler angles describe it"
        )
    return R


def check_rigid(T: Any, what: str = "pose", allow_reflection: bool = True) -> np.ndarray:
    """Validate ``(..., 4, 4)`` rigid transforms: orthonormal 3×3, last row 0 0 0 1."""
    T = as_array(T, (4, 4), what)
    bottom = np.abs(T[..., 3, :] - (0.0, 0.0, 0.0, 1.0)).max() if T.size else 0.0
    if bottom > ORTHONORMAL_TOL:
        raise InvalidTransformError(f"{what}: last row must be [0, 0, 0, 1] (off by {bottom:.3g})")
    err = orthonormal_error(T[..., :3, :3])
    worst = float(np.max(err)) if err.size else 0.0
    if worst > ORTHONORMAL_TOL:
        raise InvalidTransformError(
            f"{what}: rotation part is not orthonormal (max |RᵀR − I| = {worst:.3g}, tolerance {ORTHONORMAL_TOL:g})"
        )
    if not allow_reflection:
        d = np.linalg.det(T[..., :3, :3])
        if np.any(d < 0):
            raise InvalidTransformError(f"{what}: is a reflection (det = −1), expected a proper rotation")
    return T


def check_input_file(path: Any, error: type[Exception], what: str, limit: int = MAX_INPUT_BYTES) -> str:
    """``path`` as a string when it is a regular file of at most ``limit`` bytes, else ``error``.

    Devices, pipes and folders are refused before any read (reading ``/dev/zero`` would never end).
    """
    p = os.fspath(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise error(f"cannot read {what} file {p!r}: {exc.strerror}") from None
    except (TypeError, ValueError) as exc:
        raise error(f"{what} file name {p!r} is not a usable path ({exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} file {p!r} is not a regular file (a folder, device or pipe)")
    if st.st_size > limit:
        lift = " (FRAMEKIN_MAX_MESH_MB lifts it)" if what == "mesh" else ""
        raise error(f"{what} file {p!r} is {st.st_size:,} bytes; the limit is {limit:,}{lift}")
    return p


def read_bytes(path: Any, error: type[Exception], what: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file ``path`` (see :func:`check_input_file`), or ``error`` saying why not."""
    p = check_input_file(path, error, what, limit)
    try:
        with open(p, "rb") as fh:
            return fh.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read {what} file {p!r}: {exc.strerror}") from None


def read_text(path: Any, error: type[Exception], what: str) -> str:
    """The UTF-8 text of ``path``, or ``error`` saying which ``what`` file could not be read and why."""
    data = read_bytes(path, error, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} file {os.fspath(path)!r} is not UTF-8 text (byte {exc.start}: {exc.reason})") from None


def mesh_read_error(path: str, exc: BaseException) -> str:
    """What went wrong reading mesh ``path``, in one line: the reader's own first line (and its
    kind), with the pycollada hint only where a DAE met a missing pycollada."""
    import importlib.util

    first = (str(exc).strip().splitlines() or [""])[0].strip()[:200]
    why = f"{type(exc).__name__}: {first}" if first else type(exc).__name__
    if path.lower().endswith(".dae") and importlib.util.find_spec("collada") is None:
        return f"{why} (DAE needs pycollada: pip install pycollada)"
    if path.lower().endswith(".dae"):
        return f"not a readable COLLADA file ({why})"
    return f"not a readable mesh file ({why})"
