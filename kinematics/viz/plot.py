"""pyvista pictures of robots: arms, animations and workspace maps (extra ``viz``).

Built on the helpers of :mod:`frames.viz.plot` (plotter, triads, screenshots), which
stays free of anything robot-specific.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from frames.viz.plot import RenderingUnavailable, add_triad, new_plotter, pyvista_module, scene_scale, screenshot
from kinematics.errors import KinematicsError
from kinematics.viz.reachability_plot import plot_reachability

__all__ = ["plot_robot", "animate", "plot_reachability"]


def _q_text(q) -> str:
    return "[" + ", ".join(f"{v:.2f}" for v in np.asarray(q).ravel()) + "]"


def _robot_title(robot, q, ghosts, path) -> str:
    """What a robot picture shows: the model at q, and what the pale arms and the line are."""
    text = f"{robot.name} at q = {_q_text(q)} rad"
    if ghosts is not None and len(ghosts) == 1:
        text += f"; pale: q = {_q_text(ghosts[0])}"
    elif ghosts is not None and len(ghosts) > 1:
        text += f"; pale: {len(ghosts)} more configurations"
    if path is not None:
        text += "; purple: the tool's path"
    return text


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
    title: str | None = None,
    floor: bool = True,
    mesh_path: Sequence = (),
):
    """Draw ``robot`` at ``q`` with base and tool triads, a floor grid, a scale bar and a title.

    ``style="solid"`` draws the URDF's visual geometry (meshes, boxes, cylinders, spheres)
    when the model has any, and otherwise cylinders and joint housings sized from the link
    lengths (the UR catalog arms); ``"shapes"`` always draws those; ``"lines"`` a stick
    figure. ``ghosts`` (more configurations) are drawn pale and translucent, without triads;
    ``path`` (an ``(n, dof)`` trajectory) draws the tool path. ``base_pose`` places the base
    in the plotter's frame (e.g. ``world.lookup("world", "base")``).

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
        ``"solid"``, ``"shapes"`` or ``"lines"``.
    title : str, optional
        Default: the model and ``q`` (in a plotter of its own; a given plotter keeps its title).
    floor : bool
    mesh_path : sequence of path-like
        Folders to find URDF mesh files in (besides the URDF's own folder).

    Returns
    -------
    pyvista.Plotter
    """
    from frames.viz.scene import dress
    from kinematics.viz.actors import RobotActors

    pyvista_module()
    q = np.zeros(robot.dof) if q is None else robot.check_q(q)
    if title is None and plotter is None:
        title = _robot_title(robot, q, ghosts, path)
    pl = new_plotter(plotter, off_screen, window_size)
    n_robots = getattr(pl, "_framekin_robots", 0)
    pl._framekin_robots = n_robots + 1
    tag = f"robot{n_robots}"
    arm = RobotActors(pl, robot, style, color, base_pose=base_pose, mesh_path=mesh_path, name=tag)
    P = arm.poses(q)
    arm.pose(poses=P)
    pts = [arm.points(P)]
    for k, g in enumerate(ghosts or []):  # pale, see-through, no triads: clearly not the arm itself
        ghost = RobotActors(pl, robot, style, "#d9cbb8", 0.3, base_pose, mesh_path, f"{tag}_ghost{k}", mono=True)
        G = ghost.poses(robot.check_q(g))
        ghost.pose(poses=G)
        pts.append(ghost.points(G))
    reach = scene_scale(np.concatenate(pts))
    left = add_triad(pl, P[robot.base], 1.5 * reach, robot.base, labels)
    left |= add_triad(pl, P[robot.tool], 2.0 * reach, robot.tool, labels)
    if path is not None:
        pv = pyvista_module()
        T = arm.W @ robot.fk(robot.check_q(path))
        pl.add_mesh(pv.lines_from_points(T[:, :3, 3]), color="#8030c0", line_width=3)
        pts.append(T[:, :3, 3])
    dress(pl, np.concatenate(pts), title, floor=floor, left_handed=left)  # a plotter's own title stays
    return pl


def _motion_title(robot, traj: np.ndarray, fps: float) -> str:
    """What an animation shows: which joints move, for how long, and what the magenta line is."""
    moving = [robot.joint_names[j] for j in np.flatnonzero(np.ptp(traj, axis=0) > 1e-12)]
    what = moving[0] if len(moving) == 1 else f"{len(moving)} of its {robot.dof} joints"
    return f"{robot.name} moving {what} over {len(traj) / fps:.1f} s; magenta: the tool's path so far"


def animate(
    robot,
    trajectory,
    path,
    fps: float = 20.0,
    window_size=(800, 600),
    camera="iso",
    trail: bool = True,
    style: str = "solid",
    title: str | None = None,
    mesh_path: Sequence = (),
) -> int:
    """Write a joint trajectory ``(n, dof)`` as an animation; returns the number of frames.

    One plotter serves every frame: the arm is built once and moved by its actors' matrices
    (FK of the whole trajectory in one batched call), with the floor, the whole tool path
    (faint), the tool's trail so far and a time/frame counter. A tqdm bar shows progress on a
    terminal. ``.gif`` is written with Pillow (a pyvista dependency); ``.mp4`` needs imageio
    with imageio-ffmpeg (``pip install "framekin[video]"``).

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
    style : str
        As :func:`plot_robot`.
    title : str, optional
        Default: the model, which joints move and for how long.
    mesh_path : sequence of path-like

    Returns
    -------
    int
    """
    from frames.viz.scene import dress
    from kinematics.viz.actors import RobotActors

    traj = robot.check_q(trajectory)
    if traj.ndim != 2 or len(traj) < 1:
        raise KinematicsError(f"animate: trajectory must be (n, {robot.dof}), got shape {traj.shape}")
    path = os.fspath(path)
    writer = _video_writer(path, fps)  # before rendering: a missing encoder is an error at once
    pv = pyvista_module()
    n = len(traj)
    pl = new_plotter(None, True, window_size)
    arm = RobotActors(pl, robot, style, mesh_path=mesh_path)
    P = arm.poses(traj)  # every drawn frame's pose at every step: one batched FK per frame
    tool = P[robot.tool][:, :3, 3]
    ends = [arm.points({f: T[k] for f, T in P.items()}) for k in (0, n // 2, n - 1)]
    pts = np.concatenate(ends + [tool])
    reach = scene_scale(pts)
    add_triad(pl, P[robot.base][0], 1.5 * reach, robot.base, False)
    if n > 1:
        pl.add_mesh(pv.lines_from_points(tool), color="#b0b0b0", line_width=1)  # the whole tool path, faint
    trail_line = pv.lines_from_points(np.repeat(tool[:1], 2, axis=0))
    if trail:
        pl.add_mesh(trail_line, color="#c02080", line_width=4, reset_camera=False)
    dress(pl, pts, title or _motion_title(robot, traj, fps), view=camera)
    counter = pl.add_text(" ", position=(10, window_size[1] - 50), font_size=10, color="black")
    bar = _progress(n)
    try:
        for k in range(n):
            arm.pose(poses={f: T[k] for f, T in P.items()})
            if trail and k:
                trail_line.copy_from(pv.lines_from_points(tool[: k + 1]))
            counter.SetInput(f"frame {k + 1}/{n}   t = {k / fps:.2f} s")
            writer.append(screenshot(pl))
            if bar is not None:
                bar.update(1)
        writer.close()
    finally:
        if bar is not None:
            bar.close()
        pl.close()
    return n


class _GifWriter:
    def __init__(self, path: str, fps: float) -> None:
        self.path, self.fps = path, fps
        self.frames: list = []

    def append(self, im: np.ndarray) -> None:
        from PIL import Image

        # a fast octree palette per frame: Pillow's default (median cut) would take longer than the rendering
        self.frames.append(Image.fromarray(im).quantize(colors=256, method=Image.Quantize.FASTOCTREE))

    def close(self) -> None:
        f = self.frames
        f[0].save(self.path, save_all=True, append_images=f[1:], duration=int(round(1000 / self.fps)), loop=0)


class _Mp4Writer:
    def __init__(self, path: str, fps: float) -> None:
        import imageio.v2 as imageio

        self.w = imageio.get_writer(path, fps=fps, macro_block_size=1)

    def append(self, im: np.ndarray) -> None:
        self.w.append_data(im)

    def close(self) -> None:
        self.w.close()


def _video_writer(path: str, fps: float):
    if path.lower().endswith(".mp4"):
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RenderingUnavailable(
                'MP4 needs imageio and imageio-ffmpeg: pip install "framekin[video]"; or write a .gif'
            ) from None
        return _Mp4Writer(path, fps)
    if not path.lower().endswith(".gif"):
        raise KinematicsError(f"animate: {path!r} must end in .gif or .mp4")
    return _GifWriter(path, fps)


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
