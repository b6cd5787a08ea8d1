"""pyvista pictures of robots: arms, animations and workspace maps (extra ``viz``).

Built on the helpers of :mod:`frames.plot` (plotter, triads, screenshots), which
stays free of anything robot-specific.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from frames.plot import RenderingUnavailable, add_triad, new_plotter, pyvista_module, scene_scale

from .errors import KinematicsError
from .joints import Prismatic, Revolute

__all__ = ["plot_robot", "animate", "plot_reachability"]


def plot_robot(
    robot,
    q=None,
    plotter=None,
    ghosts: Sequence | None = None,
    path=None,
    labels: bool = True,
    off_screen: bool | None = None,
    window_size=(1024, 768),
    color: str = "#f0a030",
    base_pose=None,
    style: str = "solid",
):
    """Draw ``robot`` at ``q``: links as tubes between joint origins, joint axes as arrows,
    base and tool triads; ``ghosts`` (more configurations) drawn translucent; ``path``
    (an ``(n, dof)`` trajectory) draws the tool path as a polyline. ``base_pose`` places
    the robot's base in the plotter's frame (e.g. ``world.lookup("world", "base")``).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (dof,), optional
        Joint values (rad); zeros when omitted.
    plotter : pyvista.Plotter, optional
    ghosts : sequence of (dof,) arrays, optional
    path : array_like, shape (n, dof), optional
    labels : bool
    off_screen : bool, optional
    window_size : (int, int)
    color : str
    base_pose : array_like, shape (4, 4), optional
    style : str
        ``"solid"`` (shaded tubes and joint axes) or ``"lines"`` (a stick figure).

    Returns
    -------
    pyvista.Plotter
    """
    if style not in ("solid", "lines"):
        raise KinematicsError(f"style must be 'solid' or 'lines', got {style!r}")
    pv = pyvista_module()
    q = np.zeros(robot.dof) if q is None else robot.check_q(q)
    W = np.eye(4) if base_pose is None else np.asarray(base_pose, float)

    def fk(qq, frame=None):  # the robot's poses, seen from the plotter's frame
        return W @ robot.fk(qq, frame)

    pl = new_plotter(plotter, off_screen, window_size)
    chain_frames = _chain_frames(robot)
    all_q = [q] + [robot.check_q(g) for g in (ghosts or [])]
    reach = scene_scale(np.array([robot.fk(q, f)[:3, 3] for f in chain_frames] + [[0, 0, 0]]))
    for k, qq in enumerate(all_q):
        poses = [fk(qq, f) for f in chain_frames]
        pts = np.array([P[:3, 3] for P in poses])
        opacity = 1.0 if k == 0 else 0.25
        if style == "lines":
            keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
            pl.add_mesh(pv.lines_from_points(pts[keep]), color=color, line_width=4, opacity=opacity)
            continue
        for a, b in zip(pts[:-1], pts[1:]):
            if np.linalg.norm(b - a) > 1e-9:
                pl.add_mesh(
                    pv.Tube(pointa=a, pointb=b, radius=0.25 * reach, n_sides=20),
                    color=color,
                    opacity=opacity,
                    smooth_shading=True,
                )
        if k == 0:
            for f in chain_frames:
                j = robot.tree.joint(f)
                if isinstance(j, (Revolute, Prismatic)):
                    T_prev = fk(qq, robot.tree.parent(f)) @ robot.tree.pose(f)
                    axis = T_prev[:3, :3] @ j.axis
                    point = j.point if isinstance(j, Revolute) else np.zeros(3)
                    start = T_prev[:3, :3] @ point + T_prev[:3, 3]
                    pl.add_mesh(
                        pv.Arrow(
                            start=start - axis * reach,
                            direction=axis,
                            scale=2.2 * reach,
                            tip_radius=0.15,
                            shaft_radius=0.05,
                        ),
                        color="#444444",
                    )
    add_triad(pl, fk(q, robot.base), 1.5 * reach, robot.base, labels)
    add_triad(pl, fk(q), 1.5 * reach, robot.tool, labels)
    if path is not None:
        P = fk(robot.check_q(path))[:, :3, 3]
        pl.add_mesh(pv.lines_from_points(P), color="#8030c0", line_width=3)
    return pl


def _chain_frames(robot) -> list[str]:
    """Frames from the base to the tool (inclusive), along the tree path."""
    return robot.tree.path(robot.base, robot.tool)


def animate(
    robot, trajectory, path, fps: float = 20.0, window_size=(640, 480), camera="iso", trail: bool = True
) -> int:
    """Write a joint trajectory ``(n, dof)`` as an animation; returns the number of frames.

    ``.gif`` is written with Pillow (a pyvista dependency); ``.mp4`` needs
    imageio with imageio-ffmpeg (``pip install imageio imageio-ffmpeg``).

    Parameters
    ----------
    robot : Robot
    trajectory : array_like, shape (n, dof)
    path : str or path-like
        ``.gif`` or ``.mp4``.
    fps : float
    window_size : (int, int)
    camera : str or camera position
    trail : bool
        Draw the tool path so far.

    Returns
    -------
    int
    """
    traj = robot.check_q(trajectory)
    if traj.ndim != 2 or len(traj) < 1:
        raise KinematicsError(f"animate: trajectory must be (n, {robot.dof}), got shape {traj.shape}")
    path = os.fspath(path)
    pv = pyvista_module()
    n = len(traj)
    chain_frames = _chain_frames(robot)
    joints = np.stack([robot.fk(traj, f)[:, :3, 3] for f in chain_frames], 1)  # (n, m, 3), batched FK
    tool = robot.fk(traj)[:, :3, 3]
    # One plotter for every frame: the scene (first pose drawn in full, camera fitted to the whole
    # motion) is built once; per frame only the arm's tubes, the trail and the counter are replaced.
    reach = scene_scale(joints.reshape(-1, 3))
    pl = new_plotter(None, True, window_size)
    add_triad(pl, robot.fk(traj[0], robot.base), 1.5 * reach, robot.base, False)
    pl.add_mesh(pv.lines_from_points(tool), color="#b0b0b0", line_width=1)  # the whole tool path, faint
    pl.add_mesh(pv.PolyData(joints.reshape(-1, 3)), opacity=0.0)  # invisible: fits the camera to the motion
    pl.camera_position = camera
    images = []
    bar = _progress(n)
    try:
        for k in range(n):
            pts = joints[k]
            keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
            arm = pv.lines_from_points(pts[keep]).tube(radius=0.25 * reach, n_sides=16) if keep.sum() > 1 else None
            if arm is not None:
                pl.add_mesh(arm, color="#f0a030", smooth_shading=True, name="arm", reset_camera=False, render=False)
            if trail and k:
                pl.add_mesh(
                    pv.lines_from_points(tool[: k + 1]),
                    color="#c02080",
                    line_width=4,
                    name="trail",
                    reset_camera=False,
                    render=False,
                )
            pl.add_text(f"frame {k + 1}/{n}   t = {k / fps:.2f} s", position="upper_left", font_size=10, name="counter")
            images.append(np.asarray(pl.screenshot(return_img=True)))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        pl.close()
    if path.endswith(".mp4"):
        try:
            import imageio.v2 as imageio

            with imageio.get_writer(path, fps=fps) as w:
                for im in images:
                    w.append_data(im)
        except ImportError:
            raise RenderingUnavailable(
                "MP4 needs imageio and imageio-ffmpeg: pip install imageio imageio-ffmpeg; or write a .gif"
            ) from None
    else:
        from PIL import Image

        # a fast octree palette per frame: Pillow's default (median cut) would take longer than the rendering
        frames = [Image.fromarray(im).quantize(colors=256, method=Image.Quantize.FASTOCTREE) for im in images]
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)
    return len(images)


def _progress(n: int):
    """A tqdm bar on a terminal (stderr), else None."""
    import sys

    if not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=n, unit="frame", file=sys.stderr)


def plot_reachability(m, path=None, **kw):
    """Occupied voxels of a :class:`~kinematics.workspace.ReachabilityMap` coloured by best manipulability.

    Parameters
    ----------
    m : ReachabilityMap
    path : str, optional
        A PNG to write.

    Returns
    -------
    pyvista.Plotter
    """
    from frames.plot import plot_points

    idx = np.argwhere(m.counts > 0)
    return plot_points(m.centers(), m.best[tuple(idx.T)], path=path, label="manipulability", **kw)
