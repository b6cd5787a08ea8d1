"""Commands about frames and pictures: lookup (echo), render."""

from __future__ import annotations

import os
import sys

import numpy as np

from framekin.commands.common import joint_values, load_robot, print_pose


def cmd_lookup(a) -> int:
    from frames import FrameTree

    t = FrameTree.load(a.tree)
    T = t.lookup(a.target, a.source)
    print_pose(T, a.json, target=a.target, source=a.source)
    return 0


def cmd_render(a) -> int:
    from frames.viz.plot import plot_tree, screenshot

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
    screenshot(pl, out)
    pl.close()
    print(f"wrote {os.path.abspath(out)}")
    return 0


def cmd_view(a) -> int:
    from kinematics.viz.viewer import Viewer, show

    r = load_robot(a.model)
    q = joint_values(r, a.q, a.deg) if a.q else np.zeros(r.dof)
    if a.screenshot:
        from frames.viz.plot import screenshot

        v = Viewer(r, q, off_screen=True, style=a.style, mesh_path=a.mesh_path)
        screenshot(v.plotter, a.screenshot)
        v.plotter.close()
        print(f"wrote {os.path.abspath(a.screenshot)}")
        print(v.pose_text)
        return 0
    show(r, q, style=a.style, mesh_path=a.mesh_path)  # headless: writes a picture and says so
    return 0


def _is_tree(path: str) -> bool:
    return path.endswith(".json")


def load_buffer(path: str):
    """A TransformBuffer from a tree file (its edges static)."""
    from frames import FrameTree, TransformBuffer

    b = TransformBuffer(cache_time=None)
    b.add_tree(FrameTree.load(path))
    return b


def cmd_echo(a) -> int:
    if _is_tree(a.source_file):
        if a.follow or a.relative:
            raise ValueError("--follow and --relative are for bags; a tree file has no time")
        b = load_buffer(a.source_file)
        t = a.time if a.time is not None else b.latest_common_time(a.target, a.source)
        print_pose(b.lookup(a.target, a.source, t), a.json, target=a.target, source=a.source, time=t)
        return 0
    from frames.rosbag_stream import bag_start, buffer_near, follow

    start = bag_start(a.source_file) if a.relative else 0.0
    time = None if a.time is None else start + a.time
    if a.follow:
        for t, T in follow(a.source_file, a.target, a.source, a.rate, time):
            print_pose(T, a.json, target=a.target, source=a.source, time=t - start)
            sys.stdout.flush()
        return 0
    # a bag, streamed: only the samples around the time are kept (memory independent of its length)
    b, t = buffer_near(a.source_file, time, a.target, a.source)
    print_pose(b.lookup(a.target, a.source, t), a.json, target=a.target, source=a.source, time=t - start)
    return 0


def frames_dot(edges: list[dict]) -> str:
    """Graphviz text of a buffer's edges (:meth:`TransformBuffer.edges`): one edge per child,
    labelled static or with its rate and time span."""
    import json

    lines = ["digraph frames {", "  rankdir=TB;", "  node [shape=box];"]
    for e in edges:
        if e["static"]:
            label = "static"
        else:
            rate = f"{e['rate']:.4g} Hz" if e["rate"] else "1 sample"
            label = f"{rate}\n{e['first']:.3f} .. {e['last']:.3f} s ({e['samples']} samples)"
        lines.append(f"  {json.dumps(e['parent'])} -> {json.dumps(e['child'])} [label={json.dumps(label)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def cmd_view_frames(a) -> int:
    import shutil
    import subprocess

    if _is_tree(a.source_file):
        edges = load_buffer(a.source_file).edges()
    else:
        from frames.rosbag_stream import bag_edges

        edges = bag_edges(a.source_file)  # streamed
    text = frames_dot(edges)
    out = a.output
    stem, ext = os.path.splitext(out)
    dot_path = out if ext == ".dot" else stem + ".dot"
    with open(dot_path, "w", encoding="utf-8") as fh:
        fh.write(text)
    if ext == ".dot":
        print(f"wrote {os.path.abspath(dot_path)}")
        return 0
    if ext not in (".png", ".pdf", ".svg"):
        raise ValueError(f"-o must end in .dot, .png, .pdf or .svg, got {out!r}")
    exe = shutil.which("dot")
    if exe is None:
        raise RuntimeError(
            f"Graphviz 'dot' is not installed (apt-get install graphviz); the graph text is in "
            f"{os.path.abspath(dot_path)}"
        )
    subprocess.run([exe, f"-T{ext[1:]}", dot_path, "-o", out], check=True, capture_output=True, timeout=60)
    print(f"wrote {os.path.abspath(out)} (and {os.path.abspath(dot_path)})")
    return 0
