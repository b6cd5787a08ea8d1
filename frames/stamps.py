"""Time stamps of a :class:`~frames.buffer.TransformBuffer`: float seconds checked once, kept as
integer nanoseconds beside them (tf2's ``ros::Time``, a bag's ``sec``/``nanosec``).

The rule, applied once where a stamp enters:

- A float stamp ``t`` (seconds) becomes the nanosecond nearest to its exact binary value:
  ``floor(t)·10⁹ + rint((t − floor(t))·10⁹)``; ``t − floor(t)`` is exact in binary floating point,
  so only the last product rounds (far below a nanosecond). Lookups keep using ``t`` itself.
- An integer stamp in nanoseconds (``stamp_ns=``, a bag) is kept as it is; its float seconds are
  ``sec + rem / 10⁹`` with ``sec, rem = divmod(ns, 10⁹)``.
- A stamp must be a real number (not a bool) within what int64 nanoseconds hold, about ±292
  years around 1970 (``|t| ≤ 9.2e9 s``); anything else is an :class:`InvalidTimeError`.

One formula per direction, used by the single-sample and the batched paths alike (plain Python
floats and numpy float64 do the same IEEE operations), so both give the same bits.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from frames.errors import InvalidTimeError

__all__ = [
    "MAX_SECONDS",
    "check_time",
    "check_times",
    "check_ns",
    "seconds_to_ns",
    "seconds_to_ns_array",
    "ns_to_seconds",
    "ns_to_seconds_array",
]

MAX_SECONDS = 9.2e9  # int64 nanoseconds reach ±9.22e9 s
_NS = 10**9
_MAX_NS = 2**63 - 1


def check_time(t: Any, what: str) -> float:
    """``t`` as a float of seconds within ``±MAX_SECONDS``; :class:`InvalidTimeError` naming ``what``
    otherwise (a bool, a string, NaN, an infinity, ``10**400``).

    Parameters
    ----------
    t : float
    what : str
        Named in the error.

    Returns
    -------
    float
    """
    if isinstance(t, (bool, np.bool_)) or not isinstance(t, numbers.Real):
        raise InvalidTimeError(f"{what} must be a number of seconds, got {t!r}")
    try:
        f = float(t)
    except OverflowError:
        raise InvalidTimeError(f"{what} {t!r} is beyond ±{MAX_SECONDS:.3g} s (what int64 nanoseconds hold)") from None
    if not math.isfinite(f):
        raise InvalidTimeError(f"{what} must be finite, got {t!r}")
    if abs(f) > MAX_SECONDS:
        raise InvalidTimeError(f"{what} {t!r} is beyond ±{MAX_SECONDS:.3g} s (what int64 nanoseconds hold)")
    return f


def check_times(t: Any, what: str) -> np.ndarray:
    """:func:`check_time` for any array-like of times: a float64 array of the same shape.

    Parameters
    ----------
    t : array_like
    what : str

    Returns
    -------
    ndarray
    """
    raw = np.asarray(t)
    if raw.dtype.kind not in "iufO":  # bools, strings, dates: not seconds
        raise InvalidTimeError(f"{what} must be numbers of seconds, got {raw.dtype} values")
    try:
        a = raw.astype(np.float64)
    except (OverflowError, TypeError, ValueError) as exc:
        raise InvalidTimeError(f"{what} must be numbers of seconds within ±{MAX_SECONDS:.3g} s ({exc})") from None
    bad = ~(np.abs(a) <= MAX_SECONDS)  # NaN compares False: caught here too
    if bad.any():
        v = float(a[bad].reshape(-1)[0])
        why = "must be finite" if not math.isfinite(v) else f"is beyond ±{MAX_SECONDS:.3g} s"
        raise InvalidTimeError(f"{what} {why}, got {v!r}")
    return a


def check_ns(ns: Any, what: str) -> np.ndarray:
    """Integer nanoseconds (a Python int, numpy integers, an array of them) as an int64 array; a bool,
    a float or a value beyond int64 is an :class:`InvalidTimeError`.

    Parameters
    ----------
    ns : int or array_like of int
    what : str

    Returns
    -------
    ndarray of int64
    """
    if isinstance(ns, (bool, np.bool_)):
        raise InvalidTimeError(f"{what} must be integer nanoseconds, got {ns!r}")
    if isinstance(ns, int):
        if not -_MAX_NS <= ns <= _MAX_NS:
            raise InvalidTimeError(f"{what} {ns} ns is beyond what int64 nanoseconds hold")
        return np.array([ns], dtype=np.int64)
    a = np.asarray(ns)
    if a.dtype == object:
        vals = a.reshape(-1).tolist()
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
            raise InvalidTimeError(f"{what} must be integer nanoseconds")
        if any(not -_MAX_NS <= v <= _MAX_NS for v in vals):
            raise InvalidTimeError(f"{what}: a value is beyond what int64 nanoseconds hold")
        return np.array(vals, dtype=np.int64).reshape(a.shape)
    if a.dtype.kind not in "iu" or a.dtype == bool:
        raise InvalidTimeError(f"{what} must be integer nanoseconds, got {a.dtype} values")
    if a.dtype == np.uint64 and a.size and int(a.max()) > _MAX_NS:
        raise InvalidTimeError(f"{what}: a value is beyond what int64 nanoseconds hold")
    return a.astype(np.int64)


def seconds_to_ns(t: float) -> int:
    """The nanosecond nearest to float seconds ``t`` (the module's rule).

    Parameters
    ----------
    t : float

    Returns
    -------
    int
    """
    s = math.floor(t)
    return s * _NS + round((t - s) * 1e9)


def seconds_to_ns_array(t: np.ndarray) -> np.ndarray:
    """:func:`seconds_to_ns` for an array (the same operations, int64 results).

    Parameters
    ----------
    t : ndarray

    Returns
    -------
    ndarray of int64
    """
    s = np.floor(t)
    return s.astype(np.int64) * _NS + np.rint((t - s) * 1e9).astype(np.int64)


def ns_to_seconds(ns: int) -> float:
    """Float seconds of integer nanoseconds ``ns`` (the module's rule).

    Parameters
    ----------
    ns : int

    Returns
    -------
    float
    """
    s, r = divmod(ns, _NS)
    return float(s) + r / 1e9


def ns_to_seconds_array(ns: np.ndarray) -> np.ndarray:
    """:func:`ns_to_seconds` for an int64 array (the same operations).

    Parameters
    ----------
    ns : ndarray of int64

    Returns
    -------
    ndarray
    """
    s, r = np.divmod(ns, _NS)
    return s.astype(np.float64) + r.astype(np.float64) / 1e9
