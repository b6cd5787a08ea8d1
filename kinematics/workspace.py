"""Workspace analysis at scale: joint sampling, manipulability, voxel reachability maps, batch jobs.

Everything streams in chunks, so 1e7 samples never sit in memory at once.
The same functions take a chunked ``dask.array`` instead of a numpy array
(extra ``dask``; imported only then): each chunk becomes a task, the
reachability map is reduced per chunk and the partial maps combined, and the
result stays lazy until computed — locally or on a ``dask.distributed``
cluster. Sample chunk ``i`` is drawn from ``default_rng([seed, i])``, so the
numpy and dask paths give identical maps for the same seed and chunking.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from frames.rotations import matrix_to_pose
from kinematics.errors import KinematicsError

__all__ = [
    "SparseCounts",
    "sample_joints",
    "grid_joints",
    "manipulability",
    "ReachabilityMap",
    "reachability",
    "label",
    "ik_batch",
    "default_bounds",
]

CHUNK = 100_000


def sample_joints(robot, n: int, seed: int = 0, chunk_index: int = 0) -> np.ndarray:
    """``n`` configurations uniform within the limits (continuous joints: ±π), from ``rng([seed, chunk_index])``.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    n : int
    seed, chunk_index : int

    Returns
    -------
    ndarray, shape (n, dof)
    """
    lo, hi = robot.sampling_limits()
    return np.random.default_rng([seed, chunk_index]).uniform(lo, hi, size=(n, robot.dof))


def grid_joints(robot, steps) -> np.ndarray:
    """A regular grid over the limits: ``steps`` values per joint (an int or one per joint).

    Parameters
    ----------
    robot : Robot
        The model (built once).
    steps : int or sequence of int

    Returns
    -------
    ndarray, shape (prod(steps), dof)
    """
    lo, hi = robot.sampling_limits()
    steps = np.broadcast_to(np.asarray(steps, int), (robot.dof,))
    axes = [np.linspace(a, b, int(k)) for a, b, k in zip(lo, hi, steps)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, robot.dof)


def manipulability(J: np.ndarray) -> np.ndarray:
    """Yoshikawa's measure ``√det(J·Jᵀ)`` of Jacobians ``(..., m, n)``: the product of J's singular values.

    ``|det J|`` when square; for an arm with fewer joints than rows (``n < m``) the
    smaller Gram matrix ``JᵀJ`` is used, since ``J·Jᵀ`` is then singular by construction.

    Parameters
    ----------
    J : ndarray, shape (..., m, n)

    Returns
    -------
    ndarray, shape (...)
    """
    m, n = J.shape[-2:]
    if m == n:
        return np.abs(np.linalg.det(J))
    G = J @ np.swapaxes(J, -1, -2) if m < n else np.swapaxes(J, -1, -2) @ J
    return np.sqrt(np.maximum(np.linalg.det(G), 0.0))


def default_bounds(robot) -> tuple[np.ndarray, np.ndarray]:
    """A cube around the base that holds every reachable tool position (sum of link offsets).

    Parameters
    ----------
    robot : Robot
        The model (built once).

    Returns
    -------
    lower, upper : ndarray, shape (3,)
    """
    ch = robot.chain()
    reach = float(np.sum(np.linalg.norm(ch.consts[:, :3, 3], axis=1)))
    return np.full(3, -reach), np.full(3, reach)


@dataclass
class SparseCounts:
    """A chunk's contribution to a map: the voxels it hit (flat indices, sorted), their counts and best values.

    A chunk of 1e5 samples touches at most 1e5 voxels, however fine the grid: a 5 mm grid
    around a UR10e has ~1e9 voxels, so a dense grid per chunk would not fit in memory.
    """

    index: np.ndarray  # (k,) int64, sorted, unique
    counts: np.ndarray  # (k,) int64
    best: np.ndarray  # (k,) float64
    outside: int = 0

    @classmethod
    def of(cls, points: np.ndarray, w: np.ndarray, lower: np.ndarray, voxel: float, shape) -> SparseCounts:
        """Voxels hit by ``points (n, 3)`` with values ``w (n,)`` on the grid ``lower + voxel·index``."""
        idx = np.floor((points - lower) / voxel).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        flat = np.ravel_multi_index(idx[inside].T, shape)
        return cls._reduce(flat, np.ones(len(flat), np.int64), w[inside], int((~inside).sum()))

    @classmethod
    def _reduce(cls, flat: np.ndarray, counts: np.ndarray, w: np.ndarray, outside: int) -> SparseCounts:
        order = np.lexsort((-w, flat))  # by voxel, best value first within each voxel
        flat, counts, w = flat[order], counts[order], w[order]
        first = np.r_[True, flat[1:] != flat[:-1]] if len(flat) else np.zeros(0, bool)
        starts = np.flatnonzero(first)
        return cls(flat[first], np.add.reduceat(counts, starts) if len(starts) else counts[:0], w[first], outside)

    def merge(self, other: SparseCounts) -> SparseCounts:
        """The union of two chunks' voxels (counts added, best values kept)."""
        return SparseCounts._reduce(
            np.concatenate([self.index, other.index]),
            np.concatenate([self.counts, other.counts]),
            np.concatenate([self.best, other.best]),
            self.outside + other.outside,
        )


@dataclass
class ReachabilityMap:
    """Counts of samples and best manipulability per voxel of a box ``[lower, upper)``."""

    lower: np.ndarray
    voxel: float
    counts: np.ndarray  # (nx, ny, nz) int64
    best: np.ndarray  # (nx, ny, nz) float64, 0 where empty
    outside: int = 0  # samples whose tool fell outside the box (counted, never clipped)

    @classmethod
    def empty(cls, lower, upper, voxel: float) -> ReachabilityMap:
        """An empty map of the box ``[lower, upper)`` (m) with voxels of edge ``voxel`` (m)."""
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        if voxel <= 0 or not np.all(upper > lower):
            raise KinematicsError(f"reachability map: voxel {voxel} must be > 0 and bounds {lower}..{upper} non-empty")
        shape = _grid_shape(lower, upper, voxel)
        return cls(lower, float(voxel), np.zeros(shape, np.int64), np.zeros(shape), 0)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels along x, y, z."""
        return self.counts.shape

    def reachable(self, points) -> np.ndarray:
        """Whether each point ``(..., 3)`` (m, base) lies in a voxel some sample reached: bool ``(...)``.

        Points outside the map's box are False (nothing was counted there).
        """
        p = np.asarray(points, dtype=float)
        if p.shape[-1:] != (3,) or not np.all(np.isfinite(p)):
            raise KinematicsError(f"reachable: points must be finite (..., 3) positions in metres, got shape {p.shape}")
        idx = np.floor((p - self.lower) / self.voxel).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=-1)
        out = np.zeros(p.shape[:-1], dtype=bool)
        k = idx[inside]
        out[inside] = self.counts[k[:, 0], k[:, 1], k[:, 2]] > 0
        return out

    def fraction_reachable(self, lower, upper) -> float:
        """The share of the map's voxels inside the box ``[lower, upper]`` (m) that were reached."""
        lo = np.floor((np.asarray(lower, float) - self.lower) / self.voxel).astype(int)
        hi = np.ceil((np.asarray(upper, float) - self.lower) / self.voxel).astype(int)
        lo, hi = np.clip(lo, 0, self.shape), np.clip(hi, 0, self.shape)
        block = self.counts[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        if block.size == 0:
            raise KinematicsError(f"fraction_reachable: the box {lower}..{upper} holds no voxel of the map")
        return float((block > 0).mean())

    def add(self, points: np.ndarray, w: np.ndarray) -> ReachabilityMap:
        """Accumulate tool positions ``(n, 3)`` with manipulability ``w (n,)`` (in place)."""
        return self.add_sparse(SparseCounts.of(points, w, self.lower, self.voxel, self.shape))

    def add_sparse(self, part: SparseCounts) -> ReachabilityMap:
        """Add a chunk's voxels (in place): only the voxels it touched are written."""
        self.counts.reshape(-1)[part.index] += part.counts
        b = self.best.reshape(-1)
        b[part.index] = np.maximum(b[part.index], part.best)
        self.outside += part.outside
        return self

    def merge(self, other: ReachabilityMap) -> ReachabilityMap:
        """Combine two maps of the same grid (order-free: exact)."""
        if other.shape != self.shape or not np.array_equal(other.lower, self.lower) or other.voxel != self.voxel:
            raise KinematicsError("reachability maps on different grids cannot be merged")
        return ReachabilityMap(
            self.lower,
            self.voxel,
            self.counts + other.counts,
            np.maximum(self.best, other.best),
            self.outside + other.outside,
        )

    def centers(self) -> np.ndarray:
        """Centres ``(k, 3)`` of the occupied voxels."""
        idx = np.argwhere(self.counts > 0)
        return self.lower + (idx + 0.5) * self.voxel

    def save(self, path) -> str:
        """Write the map as ``.npz``; returns the name written (numpy adds ``.npz`` when missing)."""
        import os

        path = os.fspath(path)
        if not path.endswith(".npz"):
            path += ".npz"
        np.savez_compressed(
            path, lower=self.lower, voxel=self.voxel, counts=self.counts, best=self.best, outside=self.outside
        )
        return path

    @classmethod
    def load(cls, path) -> ReachabilityMap:
        """Read a map written by :meth:`save`."""
        with np.load(path) as z:
            return cls(z["lower"], float(z["voxel"]), z["counts"], z["best"], int(z["outside"]))

    def plot(self, path=None, **kw):
        """Occupied voxels as points coloured by best manipulability (pyvista); see
        :func:`kinematics.viz.plot.plot_reachability`."""
        from kinematics.viz.plot import plot_reachability

        return plot_reachability(self, path, **kw)


def _grid_shape(lower, upper, voxel: float) -> tuple[int, ...]:
    return tuple(int(math.ceil(x)) for x in (upper - lower) / voxel)


def _chunk_map(robot, q: np.ndarray, lower, upper, voxel: float, scene=None) -> SparseCounts:
    if scene is not None:  # only configurations that collide with nothing in the cell count
        q = q[scene.collision_free(q, robot)]
    T = np.empty((len(q), 4, 4))
    J = robot.chain().jacobian(q, pose_out=T)
    return SparseCounts.of(T[:, :3, 3], manipulability(J), lower, voxel, _grid_shape(lower, upper, voxel))


def _sampled_chunk_map(robot, i: int, n: int, seed: int, lower, upper, voxel: float, scene=None) -> SparseCounts:
    return _chunk_map(robot, sample_joints(robot, n, seed, i), lower, upper, voxel, scene)


def _dense(part: SparseCounts, lower, upper, voxel: float) -> ReachabilityMap:
    return ReachabilityMap.empty(lower, upper, voxel).add_sparse(part)


def _is_dask(x) -> bool:
    return type(x).__module__.startswith("dask")


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="samples", unit_scale=True, file=sys.stderr)


def reachability(
    robot,
    samples: int | None = None,
    voxel: float = 0.05,
    bounds=None,
    seed: int = 0,
    chunk: int = CHUNK,
    q=None,
    use_dask: bool = False,
    progress: bool | None = None,
    scene=None,
):
    """A voxel reachability map of the tool: counts and best manipulability per voxel.

    Give ``samples`` (uniform joint samples, chunk ``i`` from ``rng([seed, i])``) or
    ``q`` (a numpy or dask array ``(n, dof)``). With a dask array, or with
    ``use_dask=True`` for sampling, the result is a lazy ``dask.delayed`` object:
    call ``.compute()`` (on a ``distributed.Client`` if one is active).

    Parameters
    ----------
    robot : Robot
        The model (built once).
    samples : int, optional
    voxel : float
        Voxel edge (m).
    bounds : (lower, upper), optional
    seed, chunk : int
    q : array_like or dask array, shape (n, dof), optional
    use_dask : bool
    progress : bool, optional
    scene : kinematics.collision.Scene, optional
        A cell holding this robot alone: samples that collide (with the cell or the arm itself)
        are left out of the map entirely (neither counted nor ``outside``).

    Returns
    -------
    ReachabilityMap or dask.delayed
    """
    lower, upper = (
        default_bounds(robot) if bounds is None else (np.asarray(bounds[0], float), np.asarray(bounds[1], float))
    )
    if q is None:
        if samples is None:
            raise KinematicsError("reachability: give samples=N or q=array")
        sizes = [min(chunk, samples - s) for s in range(0, int(samples), chunk)]
        if use_dask:
            import dask

            parts = [
                dask.delayed(_sampled_chunk_map)(robot, i, n, seed, lower, upper, voxel, scene)
                for i, n in enumerate(sizes)
            ]
            return dask.delayed(_dense)(_tree_merge(parts), lower, upper, voxel)
        out = ReachabilityMap.empty(lower, upper, voxel)
        bar = _progress(int(samples), progress)
        for i, n in enumerate(sizes):
            out.add_sparse(_sampled_chunk_map(robot, i, n, seed, lower, upper, voxel, scene))
            if bar is not None:
                bar.update(n)
        if bar is not None:
            bar.close()
        return out
    if _is_dask(q):
        import dask

        blocks = q.rechunk({1: q.shape[1]}).to_delayed().ravel()
        parts = [dask.delayed(_chunk_map)(robot, b, lower, upper, voxel, scene) for b in blocks]
        return dask.delayed(_dense)(_tree_merge(parts), lower, upper, voxel)
    q = robot.check_q(q).reshape(-1, robot.dof)
    out = ReachabilityMap.empty(lower, upper, voxel)
    for s in range(0, len(q), chunk):
        out.add_sparse(_chunk_map(robot, q[s : s + chunk], lower, upper, voxel, scene))
    return out


def _merge2(a: SparseCounts, b: SparseCounts) -> SparseCounts:
    return a.merge(b)


def _tree_merge(parts: list):
    import dask

    while len(parts) > 1:  # pairwise: log-depth reduction, partial maps combined on the workers
        parts = [
            dask.delayed(_merge2)(parts[i], parts[i + 1]) if i + 1 < len(parts) else parts[i]
            for i in range(0, len(parts), 2)
        ]
    return parts[0]


def label(robot, q_log, frame: str | None = None, as_pose: bool = True):
    """TCP poses of a recorded joint log ``(n, dof)``: UR pose vectors ``(n, 6)`` (or 4×4s).

    A dask array gives a lazy dask array with the same chunks.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    q_log : array_like or dask array, shape (n, dof)
    frame : str, optional
    as_pose : bool

    Returns
    -------
    ndarray, shape (n, 6) or (n, 4, 4)
    """

    def f(block):
        T = robot.fk(block, frame=frame)
        return matrix_to_pose(T) if as_pose else T

    if _is_dask(q_log):
        q_log = q_log.rechunk({1: q_log.shape[1]})
        if as_pose:
            return q_log.map_blocks(f, chunks=(q_log.chunks[0], (6,)), dtype=float)
        return q_log.map_blocks(f, chunks=(q_log.chunks[0], (4,), (4,)), new_axis=2, dtype=float)
    q = robot.check_q(q_log)
    out = np.empty(q.shape[:-1] + ((6,) if as_pose else (4, 4)))
    flat_q = q.reshape(-1, robot.dof)
    flat_o = out.reshape((-1, 6) if as_pose else (-1, 4, 4))
    for s in range(0, len(flat_q), CHUNK):
        flat_o[s : s + CHUNK] = f(flat_q[s : s + CHUNK])
    return out


def ik_batch(robot, targets, **options):
    """Numerical IK of many targets ``(n, 4, 4)``; returns ``(q (n, dof), success (n,))``.

    A dask array of targets is solved chunk by chunk, lazily.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    targets : array_like or dask array, shape (n, 4, 4)
    **options
        Passed to :func:`kinematics.ik.solve`.

    Returns
    -------
    q : ndarray, shape (n, dof)
    success : ndarray, shape (n,)
    """

    def solve(block):
        r = robot.ik(block, **options)
        return np.concatenate([r.q, r.success[:, None].astype(float)], axis=1)

    if _is_dask(targets):
        targets = targets.rechunk({1: 4, 2: 4})
        res = targets.map_blocks(solve, drop_axis=2, chunks=(targets.chunks[0], (robot.dof + 1,)), dtype=float)
        return res[:, :-1], res[:, -1] > 0.5
    r = robot.ik(targets, **options)
    return r.q, r.success
