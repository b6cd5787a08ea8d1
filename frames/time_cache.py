"""The samples of one edge of a :class:`~frames.buffer.TransformBuffer` over time (tf2's TimeCache).

Each sample is ``(stamp, parent, translation, quaternion)`` of ``T_parent_child``.
Samples arrive in any order; they are kept sorted by stamp, a repeated stamp (the same
nanosecond, :mod:`frames.stamps`) is ignored (tf2's TF_REPEATED_DATA), and samples older than the newest minus
``cache_time`` are dropped. Between two samples with the same parent the
translation is interpolated linearly and the rotation by slerp; a lookup uses the
parent of the sample at or before the requested time.

Two read paths give the same numbers: :meth:`EdgeCache.at` for one time (plain
floats: the latency path) and :meth:`EdgeCache.at_times` for an array of times
(numpy, no Python loop per time).
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import numpy as np

from frames.errors import ExtrapolationError

__all__ = ["EdgeCache", "SampleBatch", "sample_batch", "slerp_columns", "slerp_floats"]

_LERP_DOT = 0.9995  # above this quaternion dot product slerp's sin(θ) is tiny: normalized lerp is exact enough


def slerp_floats(q0: tuple, q1: tuple, u: float) -> tuple[float, float, float, float]:
    """Shortest-path slerp of unit quaternions ``(x, y, z, w)`` at fraction ``u`` (plain floats).

    Parameters
    ----------
    q0, q1 : tuple of 4 floats
    u : float

    Returns
    -------
    tuple of 4 floats
    """
    dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3]
    s1 = 1.0
    if dot < 0.0:
        dot, s1 = -dot, -1.0
    if dot > _LERP_DOT:
        w0, w1 = 1.0 - u, u * s1
    else:
        th = math.acos(dot)
        sn = math.sin(th)
        w0, w1 = math.sin((1.0 - u) * th) / sn, math.sin(u * th) / sn * s1
    x = w0 * q0[0] + w1 * q1[0]
    y = w0 * q0[1] + w1 * q1[1]
    z = w0 * q0[2] + w1 * q1[2]
    w = w0 * q0[3] + w1 * q1[3]
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return x / n, y / n, z / n, w / n


def slerp_columns(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """:func:`slerp_floats` for quaternion columns ``(4, n)``, ``(4, n)`` and fractions ``(n,)``: the same
    arithmetic, so one time and many times give the same numbers. Sines only where they are needed.

    Parameters
    ----------
    q0, q1 : ndarray, shape (4, n)
        Unit quaternions ``(x, y, z, w)`` as columns.
    u : ndarray, shape (n,)
        Fractions in ``[0, 1]``.

    Returns
    -------
    ndarray, shape (4, n)
    """
    dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3]
    s1 = np.where(dot < 0.0, -1.0, 1.0)
    dot = np.abs(dot)
    w0 = 1.0 - u
    w1 = u * s1
    far = np.flatnonzero(dot <= _LERP_DOT)
    if len(far):
        th = np.arccos(dot[far])
        sn = np.sin(th)
        w0[far] = np.sin((1.0 - u[far]) * th) / sn
        w1[far] = np.sin(u[far] * th) / sn * s1[far]
    q = w0 * q0 + w1 * q1
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q /= n
    return q


class SampleBatch(NamedTuple):
    """Samples sorted by nanosecond, as the plain lists an :class:`EdgeCache` keeps, made before
    the buffer's lock is taken (a long batch then holds the lock only to append them)."""

    stamps: list[float]
    ns: list[int]
    rows: list[tuple]
    strict: bool  # the stamps strictly increase (no repeats inside the batch)


def sample_batch(stamps: np.ndarray, ns: np.ndarray, values: np.ndarray) -> SampleBatch:
    """A :class:`SampleBatch` of float ``stamps (n,)``, ``ns (n,)`` (sorted) and ``values (n, 7)``.

    Parameters
    ----------
    stamps, ns, values : ndarray

    Returns
    -------
    SampleBatch
    """
    return SampleBatch(stamps.tolist(), ns.tolist(), list(map(tuple, values.tolist())), bool(np.all(np.diff(ns) > 0)))


class EdgeCache:
    """Samples of ``T_parent_child`` for one child frame.

    Parameters
    ----------
    child : str
        The child frame (for messages).
    cache_time : float or None
        Seconds of history to keep behind the newest sample (None keeps everything).
    """

    def __init__(self, child: str, cache_time: float | None) -> None:
        self.child = child
        self.cache_time = cache_time
        self.stamps: list[float] = []  # float seconds: what lookups interpolate with
        self.ns: list[int] = []  # the same stamps in integer nanoseconds: order, repeats, bags
        self.parents: list[int] = []
        self.values: list[tuple] = []  # (x, y, z, qx, qy, qz, qw) per sample, plain floats
        self._arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # stamps, parents, values
        self.parent_ids: set[int] = set()  # every parent the child has had
        self._rows: np.ndarray | None = None
        self._view: tuple[np.ndarray, np.ndarray] | None = None  # (stamps, rows) for the compiled core
        self._quiet = 0  # single lookups since the last change

    # ---------------------------------------------------------------- writing
    def insert(self, batch: SampleBatch, parent: int, first: int = 0) -> int:
        """Add the samples ``batch[first:]`` (see :func:`sample_batch`); returns how many were kept.

        Parameters
        ----------
        batch : SampleBatch
        parent : int
            The parent frame's name.
        first : int, optional

        Returns
        -------
        int
        """
        st = self.stamps
        kept = 0
        count = len(batch.ns) - first
        if count <= 0:
            return 0
        in_order = not st or batch.ns[first] > self.ns[-1]
        if in_order and count > 1 and batch.strict:
            st.extend(batch.stamps[first:])  # the common case: a batch newer than everything stored
            self.ns.extend(batch.ns[first:])
            self.parents.extend([parent] * count)
            self.values.extend(batch.rows[first:])
            kept = count
        else:  # out of order or overlapping: one sample at a time, each where it belongs
            for k in range(first, len(batch.ns)):
                kept += self.insert_one(batch.stamps[k], batch.ns[k], parent, batch.rows[k])
        if kept:
            self.parent_ids.add(parent)
            self._prune()
            self._arrays = None
            self._view, self._quiet = None, 0
        return kept

    def insert_one(self, t: float, n: int, parent: int, value: tuple) -> int:
        """Add one sample at float seconds ``t`` and nanoseconds ``n`` (plain floats); returns 1, or 0 for
        a repeated stamp.

        Parameters
        ----------
        t : float
        n : int
        parent : int
            The parent frame's name.
        value : tuple
            A value.

        Returns
        -------
        int
        """
        st, sn = self.stamps, self.ns
        if not sn or n > sn[-1]:
            st.append(t)
            sn.append(n)
            self.parents.append(parent)
            self.values.append(value)
        else:
            i = bisect.bisect_left(sn, n)
            if i < len(sn) and sn[i] == n:
                return 0  # a repeated stamp is ignored, as tf2 does
            st.insert(i, t)
            sn.insert(i, n)
            self.parents.insert(i, parent)
            self.values.insert(i, value)
        self.parent_ids.add(parent)
        if self.cache_time is not None and st[0] < st[-1] - self.cache_time:
            self._prune()
        self._arrays = None
        self._view, self._quiet = None, 0
        return 1

    def _prune(self) -> None:
        if self.cache_time is None:
            return
        oldest = self.stamps[-1] - self.cache_time
        k = bisect.bisect_left(self.stamps, oldest)
        if k:
            del self.stamps[:k], self.ns[:k], self.parents[:k], self.values[:k]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stamps ``(n,)``, parent ids ``(n,)`` and values as columns ``(7, n)`` (made once per change)."""
        if self._arrays is None:
            self._rows = None
            self._arrays = (
                np.array(self.stamps),
                np.array(self.parents, dtype=np.int64),
                np.ascontiguousarray(np.array(self.values).reshape(-1, 7).T),
            )
        return self._arrays

    def rows(self) -> np.ndarray:
        """The samples' values ``(n, 7)``, one row per sample (for the compiled kernel)."""
        if self._rows is None or self._arrays is None:
            self._rows = np.ascontiguousarray(self.arrays()[2].T)
        return self._rows

    def kernel_view(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(stamps, rows)`` for the compiled core's one-time lookup, or None while the edge keeps
        changing: the arrays are built (O(n)) at the second lookup after a change, so a publisher
        that inserts between every two lookups keeps the O(log n) plain-float path."""
        if self._view is None:
            self._quiet += 1
            if self._quiet < 2:
                return None
            self._view = (self.arrays()[0], self.rows())
        return self._view

    # ---------------------------------------------------------------- reading
    @property
    def latest(self) -> float:
        """The newest stamp."""
        return self.stamps[-1]

    @property
    def earliest(self) -> float:
        """The oldest stamp kept."""
        return self.stamps[0]

    def _extrapolation(self, t: float, parent_name: str) -> ExtrapolationError:
        st = self.stamps
        if not st:
            return ExtrapolationError(f"frame {self.child!r} has no data yet (requested time {t:.6f})", "future")
        if len(st) == 1:
            span = f"the only data is at time {st[0]:.6f}"
        else:
            span = f"the data spans {st[0]:.6f} to {st[-1]:.6f}"
        if t > st[-1]:
            return ExtrapolationError(
                f"lookup would require extrapolation into the future: requested time {t:.6f} but {span} "
                f"for frame {self.child!r} (parent {parent_name!r})",
                "future",
            )
        return ExtrapolationError(
            f"lookup would require extrapolation into the past: requested time {t:.6f} but {span} "
            f"for frame {self.child!r} (parent {parent_name!r})",
            "past",
        )

    def parent_at(self, t: float) -> int | None:
        """The parent id at time ``t``, or None where there is no data (extrapolation).

        Parameters
        ----------
        t : float

        Returns
        -------
        int | None
        """
        st = self.stamps
        if not st or t > st[-1] or t < st[0]:
            return None
        i = bisect.bisect_right(st, t) - 1
        return self.parents[i]

    def at(self, t: float) -> tuple[int, tuple] | None:
        """``(parent, (x, y, z, qx, qy, qz, qw))`` at time ``t``; None where there is no data.

        Parameters
        ----------
        t : float

        Returns
        -------
        tuple[int, tuple] | None
        """
        st = self.stamps
        if not st or t > st[-1] or t < st[0]:
            return None
        i = bisect.bisect_right(st, t) - 1
        if st[i] == t or self.parents[i] != self.parents[i + 1]:
            return self.parents[i], self.values[i]  # on a sample, or a change of parent: no interpolation
        a, b = self.values[i], self.values[i + 1]
        u = (t - st[i]) / (st[i + 1] - st[i])
        q = slerp_floats(a[3:], b[3:], u)
        return self.parents[i], (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2])) + q

    def at_times(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorized :meth:`at` for sorted times ``t (n,)``: ``(ok (n,), parent ids (n,), columns (7, n))``;
        ``ok`` False where there is no data.

        Parameters
        ----------
        t : ndarray

        Returns
        -------
        tuple[ndarray, ndarray, ndarray]
        """
        stamps, parents, values = self.arrays()
        n = len(stamps)
        if n == 0:
            return np.zeros(len(t), bool), np.full(len(t), -1), np.zeros((7, len(t)))
        ok = (t >= stamps[0]) & (t <= stamps[-1])
        i = np.searchsorted(stamps, t, side="right") - 1
        np.clip(i, 0, n - 1, out=i)
        j = np.minimum(i + 1, n - 1)
        si, sj = stamps[i], stamps[j]
        exact = (si == t) | (parents[i] != parents[j]) | (i == j)
        u = (t - si) / np.where(exact, 1.0, sj - si)
        u[exact] = 0.0
        a, b = values[:, i], values[:, j]
        out = np.empty((7, len(t)))
        out[:3] = a[:3] + u * (b[:3] - a[:3])
        out[3:] = slerp_columns(a[3:], b[3:], u)
        if exact.any():
            out[:, exact] = a[:, exact]  # on a sample (or across a change of parent): the sample itself
        return ok, parents[i], out
