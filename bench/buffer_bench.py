"""TransformBuffer vs pytransform3d's TemporalTransformManager on the same time-stamped tree.

20 frames, depth 6, 10 dynamic edges sampled at 100 Hz over 60 s, the rest static.
"""

from __future__ import annotations

import time

import numpy as np

from frames import TransformBuffer

from ._timing import best_s, median_us, optional, row


def _tree(seed: int = 0):
    rng = np.random.default_rng(seed)
    parents, depth = [-1], [0]
    for i in range(1, 20):  # frames 1..6 form a spine of depth 6, the rest hang anywhere above it
        p = i - 1 if i <= 6 else int(rng.choice([k for k in range(i) if depth[k] < 6]))
        parents.append(p)
        depth.append(depth[p] + 1)
    dynamic = set(rng.choice(np.arange(1, 20), size=10, replace=False).tolist())
    t = np.arange(0, 60.0 + 1e-9, 0.01)
    data = {}
    for i in range(1, 20):
        n = len(t) if i in dynamic else 1
        # a smooth motion: turning at ~1 rad/s about a slowly wandering axis, moving at ~1 m/s
        axis = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0) + rng.normal(size=3)
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        angle = np.linspace(0, 60, n) * rng.uniform(0.5, 1.5) + rng.uniform(0, 6)
        q = np.concatenate([axis * np.sin(angle / 2)[:, None], np.cos(angle / 2)[:, None]], axis=1)
        p = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0) + rng.normal(size=3)
        data[i] = (p, q)
    return parents, dynamic, t, data, max(depth)


def _matrices(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    x, y, z, w = q.T
    T = np.zeros((len(p), 4, 4))
    T[:, :3, :3] = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )
    T[:, :3, 3] = p
    T[:, 3, 3] = 1.0
    return T


def run(quick: bool = False) -> None:
    parents, dynamic, t, data, depth = _tree()
    names = [f"f{i}" for i in range(20)]
    mats = {i: _matrices(*data[i]) for i in range(1, 20)}
    n_samples = len(dynamic) * len(t)
    print(f"\nbuffer: 20 frames, depth {depth}, {len(dynamic)} dynamic edges x {len(t)} samples (100 Hz, 60 s)")
    row("", "insert/s", "lookup (µs)", "10k times (ms)")

    # framekin: one sample per call, as a live publisher does, then the batched form
    b = TransformBuffer(cache_time=None)
    order = [(i, k) for k in range(len(t)) for i in sorted(dynamic)]
    if quick:
        order = order[: len(order) // 10]
    s = time.perf_counter()
    for i, k in order:
        b.set_transform(names[parents[i]], names[i], mats[i][k], t[k])
    rate_single = len(order) / (time.perf_counter() - s)
    b = TransformBuffer(cache_time=None)
    s = time.perf_counter()
    for i in range(1, 20):
        if i in dynamic:
            b.set_transform(names[parents[i]], names[i], mats[i], t)
        else:
            b.set_static(names[parents[i]], names[i], mats[i][0])
    rate_batch = n_samples / (time.perf_counter() - s)
    rng = np.random.default_rng(1)
    pairs = [(names[a], names[c]) for a, c in rng.integers(0, 20, size=(4000, 2))]
    times = rng.uniform(0.5, 59.5, size=4000)
    it = iter(range(10**9))

    def one():
        k = next(it) % 4000
        b.lookup(pairs[k][0], pairs[k][1], float(times[k]))

    lk = median_us(one, 2000)
    many = rng.uniform(0.5, 59.5, size=10_000)
    deep_a, deep_b = "f6", "f19"
    batch = best_s(lambda: b.lookup(deep_a, deep_b, many), 3) * 1e3
    row("framekin TransformBuffer (one sample a call)", f"{rate_single:,.0f}", f"{lk:.1f}", f"{batch:.1f}")
    row("framekin TransformBuffer (batched insert)", f"{rate_batch:,.0f}", "", "")
    # the same deepest path at one interpolated time against a cached FrameTree lookup of it
    tree = b.snapshot(30.0)
    it_deep = iter(range(10**9))
    one_deep = median_us(lambda: b.lookup(deep_a, deep_b, float(times[next(it_deep) % 4000])), 2000)
    tree_deep = median_us(lambda: tree.lookup(deep_a, deep_b), 2000)
    edges = len(tree.path(deep_a, deep_b)) - 1
    print(
        f"  one interpolated lookup {deep_a} <- {deep_b} ({edges} edges): {one_deep:.1f} µs; a cached FrameTree "
        f"lookup of the same path {tree_deep:.1f} µs: {one_deep / tree_deep:.1f}x (target <= 4)"
    )

    pt = optional("pytransform3d.transform_manager")
    if pt is None:
        row("pytransform3d TemporalTransformManager", "not installed")
        return
    s = time.perf_counter()
    tm = pt.TemporalTransformManager(check=False)
    for i in range(1, 20):
        p, q = data[i]
        pq = np.concatenate([p, q[:, [3, 0, 1, 2]]], axis=1)  # pytransform3d: (x, y, z, qw, qx, qy, qz)
        tr = pt.NumpyTimeseriesTransform(t, pq) if i in dynamic else pt.StaticTransform(mats[i][0])
        tm.add_transform(names[i], names[parents[i]], tr)  # "from" frame in "to" frame: child in parent
    build = n_samples / (time.perf_counter() - s)
    it2 = iter(range(10**9))

    def one_ptm():
        k = next(it2) % 4000
        tm.get_transform_at_time(pairs[k][1], pairs[k][0], float(times[k]))

    lk2 = median_us(one_ptm, 200 if quick else 500)
    batch2 = best_s(lambda: tm.get_transform_at_time(deep_b, deep_a, many), 1) * 1e3
    row("pytransform3d TemporalTransformManager", f"{build:,.0f} (build)", f"{lk2:.1f}", f"{batch2:.1f}")
    row("ratio (pytransform3d / framekin)", "", f"{lk2 / lk:.0f}x", f"{batch2 / batch:.0f}x")
