"""Voxel reachability maps: per voxel the samples that reached it, the best manipulability, and
(optionally) which tool directions reached it.

A direction is the tool's z axis (its approach axis, as UR's and ROS's tool frames have it),
binned to the nearest of ``K`` unit vectors spread evenly on the sphere (a Fibonacci lattice).
The number of bins a voxel reached, divided by ``K``, is Zacharias's reachability index: 1 where
the tool can point every way, near 0 at the edge of the workspace.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinematics.errors import KinematicsError

__all__ = ["SparseCounts", "ReachabilityMap", "direction_bins", "nearest_direction"]

_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def direction_bins(k: int) -> np.ndarray:
    """``k`` unit vectors spread evenly over the sphere (a Fibonacci lattice), ``(k, 3)``.

    Bin ``i`` sits at height ``z = 1 − (2i + 1)/k`` and longitude ``i`` golden angles, so every
    bin covers about the same solid angle ``4π/k``.

    Parameters
    ----------
    k : int
        Number of bins, 1 ≤ k ≤ 4096.

    Returns
    -------
    ndarray, shape (k, 3)
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= 4096:
        raise KinematicsError(f"directions: the number of direction bins must be an int in 1..4096, got {k!r}")
    i = np.arange(int(k), dtype=float)
    z = 1.0 - (2.0 * i + 1.0) / k
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = i * _GOLDEN_ANGLE
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def nearest_direction(directions, bins: np.ndarray) -> np.ndarray:
    """Index of the bin nearest each direction ``(..., 3)`` (largest dot product; need not be unit).

    Parameters
    ----------
    directions : array_like, shape (..., 3)
    bins : ndarray, shape (k, 3)
        From :func:`direction_bins`.

    Returns
    -------
    ndarray of int64, shape (...)
    """
    d = np.asarray(directions, float)
    return np.argmax(d @ bins.T, axis=-1).astype(np.int64)


def _bit_words(k: int) -> int:
    return (k + 63) // 64 if k else 0


def _bits_of(bin_index: np.ndarray, k: int) -> np.ndarray:
    """One row of ``⌈k/64⌉`` uint64 words per sample with the bit of its bin set."""
    bits = np.zeros((len(bin_index), _bit_words(k)), np.uint64)
    bits[np.arange(len(bin_index)), bin_index // 64] = np.left_shift(np.uint64(1), (bin_index % 64).astype(np.uint64))
    return bits


def _popcount(words: np.ndarray) -> np.ndarray:
    """Set bits summed over the last axis (uint64 words)."""
    if hasattr(np, "bitwise_count"):  # numpy ≥ 2.0
        return np.bitwise_count(words).sum(-1, dtype=np.int64)
    as_bytes = np.ascontiguousarray(words).view(np.uint8).reshape(words.shape[:-1] + (-1,))
    return np.unpackbits(as_bytes, axis=-1).sum(-1, dtype=np.int64)


def grid_shape(lower, upper, voxel: float) -> tuple[int, ...]:
    """Voxels along x, y, z of the box ``[lower, upper)`` with edge ``voxel``."""
    return tuple(int(math.ceil(x)) for x in (np.asarray(upper, float) - np.asarray(lower, float)) / voxel)


@dataclass
class SparseCounts:
    """A chunk's contribution to a map: the voxels it hit (flat indices, sorted), their counts and best values.

    A chunk of 1e5 samples touches at most 1e5 voxels, however fine the grid: a 5 mm grid
    around a UR10e has ~1e9 voxels, so a dense grid per chunk would not fit in memory.

    Attributes
    ----------
    index : ndarray
        (k,) int64, sorted, unique
    counts : ndarray
        (k,) int64
    best : ndarray
        (k,) float64
    outside : int
    bits : ndarray, optional
        (k, words) uint64: the direction bins reached, when the map has them
    """

    index: np.ndarray  # (k,) int64, sorted, unique
    counts: np.ndarray  # (k,) int64
    best: np.ndarray  # (k,) float64
    outside: int = 0
    bits: np.ndarray | None = None  # (k, words) uint64: the direction bins reached, when the map has them

    @classmethod
    def of(cls, points, w, lower, voxel: float, shape, bin_index=None, n_directions: int = 0) -> SparseCounts:
        """Voxels hit by ``points (n, 3)`` with values ``w (n,)`` on the grid ``lower + voxel·index``.

        ``bin_index (n,)``: each sample's direction bin (of ``n_directions``), or None.

        Parameters
        ----------
        points : array_like, shape (..., 3)
            Points (m).
        w : object
        lower : array_like, shape (3,)
        voxel : float
        shape : Shape
            A collision shape.
        bin_index : object, optional
        n_directions : int, optional

        Returns
        -------
        SparseCounts
        """
        idx = np.floor((points - lower) / voxel).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        flat = np.ravel_multi_index(idx[inside].T, shape)
        bits = None if bin_index is None else _bits_of(np.asarray(bin_index)[inside], n_directions)
        return cls._reduce(flat, np.ones(len(flat), np.int64), w[inside], int((~inside).sum()), bits)

    @classmethod
    def _reduce(cls, flat, counts, w, outside: int, bits=None) -> SparseCounts:
        order = np.lexsort((-w, flat))  # by voxel, best value first within each voxel
        flat, counts, w = flat[order], counts[order], w[order]
        first = np.r_[True, flat[1:] != flat[:-1]] if len(flat) else np.zeros(0, bool)
        starts = np.flatnonzero(first)
        summed = np.add.reduceat(counts, starts) if len(starts) else counts[:0]
        if bits is not None:
            bits = bits[order]
            bits = np.bitwise_or.reduceat(bits, starts, axis=0) if len(starts) else bits[:0]
        return cls(flat[first], summed, w[first], outside, bits)

    def merge(self, other: SparseCounts) -> SparseCounts:
        """The union of two chunks' voxels (counts added, best values kept, direction bits joined).

        Parameters
        ----------
        other : SparseCounts

        Returns
        -------
        SparseCounts
        """
        bits = None if self.bits is None or other.bits is None else np.concatenate([self.bits, other.bits])
        return SparseCounts._reduce(
            np.concatenate([self.index, other.index]),
            np.concatenate([self.counts, other.counts]),
            np.concatenate([self.best, other.best]),
            self.outside + other.outside,
            bits,
        )


@dataclass
class ReachabilityMap:
    """Counts of samples and best manipulability per voxel of a box ``[lower, upper)``.

    With ``n_directions > 0`` (``reachability(..., directions=K)``), ``directions`` holds per
    voxel a bit set of the tool-direction bins that reached it (see :func:`direction_bins`).

    Attributes
    ----------
    lower : ndarray
    voxel : float
    counts : ndarray
        (nx, ny, nz) int64
    best : ndarray
        (nx, ny, nz) float64, 0 where empty
    outside : int
        Samples whose tool fell outside the box (counted, never clipped)
    directions : ndarray, optional
        (nx, ny, nz, words) uint64 bit sets
    n_directions : int
    """

    lower: np.ndarray
    voxel: float
    counts: np.ndarray  # (nx, ny, nz) int64
    best: np.ndarray  # (nx, ny, nz) float64, 0 where empty
    outside: int = 0  # samples whose tool fell outside the box (counted, never clipped)
    directions: np.ndarray | None = None  # (nx, ny, nz, words) uint64 bit sets
    n_directions: int = 0

    @classmethod
    def empty(cls, lower, upper, voxel: float, directions: int = 0) -> ReachabilityMap:
        """An empty map of the box ``[lower, upper)`` (m) with voxels of edge ``voxel`` (m).

        Parameters
        ----------
        lower, upper : array_like, shape (3,)
        voxel : float
        directions : int
            Number of tool-direction bins to record (0: none).

        Returns
        -------
        ReachabilityMap
        """
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        if not (voxel > 0) or not np.all(upper > lower):
            raise KinematicsError(f"reachability map: voxel {voxel} must be > 0 and bounds {lower}..{upper} non-empty")
        if directions:
            direction_bins(directions)  # checks the count
        shape = grid_shape(lower, upper, voxel)
        bits = np.zeros(shape + (_bit_words(directions),), np.uint64) if directions else None
        return cls(lower, float(voxel), np.zeros(shape, np.int64), np.zeros(shape), 0, bits, int(directions))

    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels along x, y, z."""
        return self.counts.shape

    def bins(self) -> np.ndarray:
        """The map's direction bins ``(K, 3)`` (unit vectors); an error when it records none."""
        if not self.n_directions:
            raise KinematicsError("this reachability map records no tool directions: build it with directions=K")
        return direction_bins(self.n_directions)

    def _voxels_of(self, points, what: str):
        p = np.asarray(points, dtype=float)
        if p.shape[-1:] != (3,) or not np.all(np.isfinite(p)):
            raise KinematicsError(f"{what}: points must be finite (..., 3) positions in metres, got shape {p.shape}")
        idx = np.floor((p - self.lower) / self.voxel).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=-1)
        return p, idx, inside

    def reachable(self, points, direction=None) -> np.ndarray:
        """Whether each point ``(..., 3)`` (m, base) lies in a voxel some sample reached: bool ``(...)``.

        With ``direction`` (``(3,)`` or ``(..., 3)``, the tool z axis wanted; need not be unit),
        the point's voxel must also have been reached with the tool pointing into that
        direction's bin (a map built with ``directions=K``). Points outside the map's box are
        False (nothing was counted there).

        Parameters
        ----------
        points : array_like, shape (..., 3)
            Points (m).
        direction : array_like, shape (3,) or (..., 3), optional

        Returns
        -------
        ndarray of bool, shape (...)
        """
        p, idx, inside = self._voxels_of(points, "reachable")
        out = np.zeros(p.shape[:-1], dtype=bool)
        k = idx[inside]
        out[inside] = self.counts[k[:, 0], k[:, 1], k[:, 2]] > 0
        if direction is None:
            return out
        d = np.asarray(direction, float)
        norm = np.linalg.norm(d, axis=-1)
        if d.shape[-1:] != (3,) or not np.all(np.isfinite(d)) or np.any(norm < 1e-12):
            raise KinematicsError(f"reachable: direction must be finite non-zero (..., 3) vectors, got {d.tolist()}")
        b = np.broadcast_to(nearest_direction(d, self.bins()), p.shape[:-1])[inside]
        assert self.directions is not None
        words = self.directions[k[:, 0], k[:, 1], k[:, 2], b // 64]
        out[inside] &= (np.right_shift(words, (b % 64).astype(np.uint64)) & np.uint64(1)) == 1
        return out

    def direction_counts(self) -> np.ndarray:
        """How many direction bins reached each voxel, ``(nx, ny, nz)`` int (0 where empty)."""
        self.bins()
        assert self.directions is not None
        return _popcount(self.directions)

    def direction_fraction(self) -> np.ndarray:
        """Zacharias's reachability index per voxel: the share of direction bins that reached it, in [0, 1]."""
        return self.direction_counts() / self.n_directions

    def fraction_reachable(self, lower, upper) -> float:
        """The share of the map's voxels inside the box ``[lower, upper]`` (m) that were reached.

        Parameters
        ----------
        lower, upper : array_like, shape (3,)

        Returns
        -------
        float
        """
        lo = np.floor((np.asarray(lower, float) - self.lower) / self.voxel).astype(int)
        hi = np.ceil((np.asarray(upper, float) - self.lower) / self.voxel).astype(int)
        lo, hi = np.clip(lo, 0, self.shape), np.clip(hi, 0, self.shape)
        block = self.counts[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        if block.size == 0:
            raise KinematicsError(f"fraction_reachable: the box {lower}..{upper} holds no voxel of the map")
        return float((block > 0).mean())

    def add(self, points: np.ndarray, w: np.ndarray, tool_z=None) -> ReachabilityMap:
        """Accumulate tool positions ``(n, 3)`` with manipulability ``w (n,)`` (in place).

        ``tool_z (n, 3)``: the tool's z axes, needed when the map records directions.

        Parameters
        ----------
        points : ndarray
            Points (m).
        w : ndarray
        tool_z : array_like, shape (n, 3), optional

        Returns
        -------
        ReachabilityMap
        """
        bin_index = None
        if self.n_directions:
            if tool_z is None:
                raise KinematicsError("ReachabilityMap.add: this map records directions; give tool_z=(n, 3)")
            bin_index = nearest_direction(tool_z, self.bins())
        part = SparseCounts.of(points, w, self.lower, self.voxel, self.shape, bin_index, self.n_directions)
        return self.add_sparse(part)

    def add_sparse(self, part: SparseCounts) -> ReachabilityMap:
        """Add a chunk's voxels (in place): only the voxels it touched are written.

        Parameters
        ----------
        part : SparseCounts

        Returns
        -------
        ReachabilityMap
        """
        self.counts.reshape(-1)[part.index] += part.counts
        b = self.best.reshape(-1)
        b[part.index] = np.maximum(b[part.index], part.best)
        self.outside += part.outside
        if self.directions is not None and part.bits is not None:
            d = self.directions.reshape(-1, self.directions.shape[-1])
            d[part.index] |= part.bits
        return self

    def merge(self, other: ReachabilityMap) -> ReachabilityMap:
        """Combine two maps of the same grid (order-free: exact).

        Parameters
        ----------
        other : ReachabilityMap

        Returns
        -------
        ReachabilityMap
        """
        same = other.shape == self.shape and np.array_equal(other.lower, self.lower) and other.voxel == self.voxel
        if not same or other.n_directions != self.n_directions:
            raise KinematicsError("reachability maps on different grids (or direction bins) cannot be merged")
        bits = None if self.directions is None else self.directions | other.directions
        return ReachabilityMap(
            self.lower,
            self.voxel,
            self.counts + other.counts,
            np.maximum(self.best, other.best),
            self.outside + other.outside,
            bits,
            self.n_directions,
        )

    def centers(self) -> np.ndarray:
        """Centres ``(k, 3)`` of the occupied voxels."""
        idx = np.argwhere(self.counts > 0)
        return self.lower + (idx + 0.5) * self.voxel

    def save(self, path) -> str:
        """Write the map as ``.npz``; returns the name written (numpy adds ``.npz`` when missing).

        Parameters
        ----------
        path : str or path-like
            A file name.

        Returns
        -------
        str
        """
        path = os.fspath(path)
        if not path.endswith(".npz"):
            path += ".npz"
        extra: dict[str, Any] = {} if self.directions is None else {"directions": self.directions}
        np.savez_compressed(
            path,
            lower=self.lower,
            voxel=self.voxel,
            counts=self.counts,
            best=self.best,
            outside=self.outside,
            n_directions=self.n_directions,
            **extra,
        )
        return path

    @classmethod
    def load(cls, path) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Parameters
        ----------
        path : str or path-like
            A file name.

        Returns
        -------
        ReachabilityMap
        """
        with np.load(path) as z:
            k = int(z["n_directions"]) if "n_directions" in z else 0
            bits = z["directions"] if k else None
            return cls(z["lower"], float(z["voxel"]), z["counts"], z["best"], int(z["outside"]), bits, k)

    def plot(self, path=None, **kw):
        """The map cut open in 3D beside slices through the base (pyvista); see
        :func:`kinematics.viz.plot.plot_reachability`.

        Parameters
        ----------
        path : str or path-like, optional
            A file name.
        **kw
        """
        from kinematics.viz.plot import plot_reachability

        return plot_reachability(self, path, **kw)
