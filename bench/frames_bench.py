"""FrameTree vs pytransform3d's TransformManager on a random 1000-frame tree (depth ≤ 20)."""

from __future__ import annotations

import time

import numpy as np

from frames import FrameTree

from ._timing import best_s, median_us, optional, row


def random_tree(n: int = 1000, max_depth: int = 20, seed: int = 0):
    rng = np.random.default_rng(seed)
    depth, parents, poses = [0], [-1], [np.eye(4)]
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for i in range(1, n):
        while True:
            p = int(rng.integers(i))
            if depth[p] < max_depth:
                break
        parents.append(p)
        depth.append(depth[p] + 1)
        x, y, z, w = q[i]
        P = np.eye(4)
        P[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        P[:3, 3] = rng.normal(size=3)
        poses.append(P)
    return parents, poses, max(depth)


def run(quick: bool = False) -> None:
    n = 1000
    parents, poses, depth = random_tree(n)
    rng = np.random.default_rng(1)
    pairs = [(int(rng.integers(n)), int(rng.integers(n))) for _ in range(2000)]
    names = [f"f{i}" for i in range(n)]
    print(f"\nframes: random tree of {n} frames, depth {depth}; medians over {len(pairs)} random pairs")
    row("", "build ms", "lookup µs", "set+lookup µs")

    def build_ours():
        t = FrameTree(names[0])
        for i in range(1, n):
            t.add_frame(names[i], names[parents[i]], poses[i])
        return t

    t = build_ours()
    b = best_s(build_ours, 5) * 1e3
    it = iter(pairs * 100)
    look = median_us(lambda: t.lookup(*(names[k] for k in next(it))), 2000)
    it2 = iter(pairs * 100)

    def set_look():
        a, c = next(it2)
        t.set_pose(names[max(a, 1)], poses[c if c else 1])
        t.lookup(names[a], names[c])

    sl = median_us(set_look, 2000)
    row("framekin FrameTree", f"{b:.2f}", f"{look:.2f}", f"{sl:.2f}")

    ptm = optional("pytransform3d.transform_manager")
    if ptm is None:
        row("pytransform3d", "not installed (pip install 'framekin[bench]')")
    else:
        for check in (False, True):
            if check and quick:
                row("pytransform3d check=True", "skipped (--quick)")
                continue
            s = time.perf_counter()
            tm = ptm.TransformManager(check=check)
            for i in range(1, n):
                tm.add_transform(names[i], names[parents[i]], poses[i])
            bt = (time.perf_counter() - s) * 1e3
            it3 = iter(pairs * 100)
            lk = median_us(lambda tm=tm, it3=it3: tm.get_transform(*(names[k] for k in next(it3))), 300)
            it4 = iter(pairs * 100)

            def set_look_ptm(tm=tm, it4=it4):
                a, c = next(it4)
                a = max(a, 1)
                tm.add_transform(names[a], names[parents[a]], poses[c if c else 1])
                tm.get_transform(names[a], names[c])

            sl2 = median_us(set_look_ptm, 300)
            row(f"pytransform3d TransformManager check={check}", f"{bt:.1f}", f"{lk:.1f}", f"{sl2:.1f}")

    pts = np.random.default_rng(2).normal(size=(1_000_000, 3))
    tp = best_s(lambda: t.transform_points(pts, "f5", "f9"), 5) * 1e3
    print(f"  transform_points of 1,000,000 points: {tp:.1f} ms")
