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

import sys

import numpy as np

from frames.rotations import matrix_to_pose
from kinematics.errors import KinematicsError
from kinematics.reachability_map import (
    ReachabilityMap,
    SparseCounts,
    direction_bins,
    grid_shape,
    nearest_direction,
)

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
    "direction_bins",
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


def _chunk_map(robot, q: np.ndarray, lower, upper, voxel: float, scene=None, k: int = 0) -> SparseCounts:
    if scene is not None:  # only configurations that collide with nothing in the cell count
        q = q[scene.collision_free(q, robot)]
    T = np.empty((len(q), 4, 4))
    J = robot.chain().jacobian(q, pose_out=T)
    bins = nearest_direction(T[:, :3, 2], direction_bins(k)) if k else None
    return SparseCounts.of(T[:, :3, 3], manipulability(J), lower, voxel, grid_shape(lower, upper, voxel), bins, k)


def _sampled_chunk_map(robot, i, n, seed, lower, upper, voxel, scene=None, k: int = 0) -> SparseCounts:
    return _chunk_map(robot, sample_joints(robot, n, seed, i), lower, upper, voxel, scene, k)


def _dense(part: SparseCounts, lower, upper, voxel: float, k: int = 0) -> ReachabilityMap:
    return ReachabilityMap.empty(lower, upper, voxel, k).add_sparse(part)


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
    directions: int = 0,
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
    directions : int
        Also record, per voxel, which of ``directions`` tool-direction bins (the tool's z axis,
        :func:`direction_bins`) reached it: a map with orientation (``direction_counts()``,
        ``direction_fraction()``, ``reachable(points, direction=...)``). 0 (default): none.
        50–200 suit most uses; each 64 bins cost 8 bytes a voxel.

    Returns
    -------
    ReachabilityMap or dask.delayed
    """
    lower, upper = (
        default_bounds(robot) if bounds is None else (np.asarray(bounds[0], float), np.asarray(bounds[1], float))
    )
    k = int(directions)
    ReachabilityMap.empty(lower, upper, voxel, k)  # checks the grid and the direction count up front
    if q is None:
        if samples is None:
            raise KinematicsError("reachability: give samples=N or q=array")
        sizes = [min(chunk, samples - s) for s in range(0, int(samples), chunk)]
        if use_dask:
            import dask

            parts = [
                dask.delayed(_sampled_chunk_map)(robot, i, n, seed, lower, upper, voxel, scene, k)
                for i, n in enumerate(sizes)
            ]
            return dask.delayed(_dense)(_tree_merge(parts), lower, upper, voxel, k)
        out = ReachabilityMap.empty(lower, upper, voxel, k)
        bar = _progress(int(samples), progress)
        for i, n in enumerate(sizes):
            out.add_sparse(_sampled_chunk_map(robot, i, n, seed, lower, upper, voxel, scene, k))
            if bar is not None:
                bar.update(n)
        if bar is not None:
            bar.close()
        return out
    if _is_dask(q):
        import dask

        blocks = q.rechunk({1: q.shape[1]}).to_delayed().ravel()
        parts = [dask.delayed(_chunk_map)(robot, b, lower, upper, voxel, scene, k) for b in blocks]
        return dask.delayed(_dense)(_tree_merge(parts), lower, upper, voxel, k)
    q = robot.check_q(q).reshape(-1, robot.dof)
    out = ReachabilityMap.empty(lower, upper, voxel, k)
    for s in range(0, len(q), chunk):
        out.add_sparse(_chunk_map(robot, q[s : s + chunk], lower, upper, voxel, scene, k))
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
