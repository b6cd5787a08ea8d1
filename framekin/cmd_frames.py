"""Commands about frames and pictures: lookup (echo), render."""

from __future__ import annotations

import os

import numpy as np

from ._common import joint_values, load_robot, print_pose


def cmd_lookup(a) -> int:
    from frames import FrameTree

    t = FrameTree.load(a.tree)
    T = t.lookup(a.target, a.source)
    print_pose(T, a.json, target=a.target, source=a.source)
    return 0


def cmd_render(a) -> int:
    from frames.plot import plot_tree, screenshot

    out = a.output or f"{os.path.splitext(os.path.basename(a.what))[0]}.png"
    if a.what.endswith(".json"):
        from frames import FrameTree

        if a.q:
            raise ValueError("joint values are for robots; a tree file has its own joint values")
        pl = plot_tree(FrameTree.load(a.what), off_screen=True)
    else:
        r = load_robot(a.what)
        q = joint_values(r, a.q, a.deg) if a.q else np.zeros(r.dof)
        pl = r.plot(q, off_screen=True)
    pl.camera_position = "iso"
    screenshot(pl, out)
    pl.close()
    print(f"wrote {os.path.abspath(out)}")
    return 0
