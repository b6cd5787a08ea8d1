"""pyvista pictures of frame trees and arms (extra ``viz``: ``pip install "framekin[viz]"``).

Frames are drawn as axis triads (x red, y green, z blue), left-handed frames
with a magenta ring at the origin, names as labels, thin grey lines from each
parent origin to its child. Off screen, a missing OpenGL library would make
VTK crash the whole process, so :func:`check_opengl` looks for one first and
raises :class:`RenderingUnavailable` with the packages to install.
"""
from __future__ import annotations

import ctypes.util
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .errors import FrameError

__all__ = ["RenderingUnavailable", "check_opengl", "plot_tree", "plot_robot", "screenshot", "world_to_pixel", "animate",
           "AXIS_COLORS"]

AXIS_COLORS = ((230, 40, 40), (40, 200, 40), (40, 80, 240))  # x red, y green, z blue (RGB)


class RenderingUnavailable(FrameError, RuntimeError):
    """pyvista is missing or no OpenGL library can be found for off-screen rendering."""


def _pyvista():
    try:
        import pyvista as pv
    except ImportError:
        raise RenderingUnavailable('pictures need pyvista: pip install "framekin[viz]"') from None
    return pv


def check_opengl() -> str:
    """Name the OpenGL library off-screen rendering will use, or raise RenderingUnavailable."""
    for lib in ("EGL", "OSMesa", "GL"):
        found = ctypes.util.find_library(lib)
        if found:
            return found
    raise RenderingUnavailable(
        "no OpenGL library found (looked for libEGL, libOSMesa, libGL); VTK would crash without one. "
        "Install one: apt-get install libegl1 libgl1-mesa-dri (Debian/Ubuntu)")


_LAST: dict = {}  # the plotter made last, for screenshot(path)


def _plotter(plotter=None, off_screen: bool | None = None, window_size=(1024, 768)):
    if plotter is not None:
        return plotter
    pv = _pyvista()
    if off_screen is None:
        off_screen = not os.environ.get("DISPLAY") or bool(os.environ.get("CI"))
    if off_screen:
        check_opengl()
    pl = pv.Plotter(off_screen=off_screen, window_size=list(window_size))
    _LAST["plotter"] = pl
    return pl


def _add_triad(pl, T: np.ndarray, scale: float, name: str | None, label: bool, line_width: float = 5.0):
    pv = _pyvista()
    o = T[:3, 3]
    for i in range(3):
        tip = o + scale * T[:3, i]
        pl.add_mesh(pv.Line(o, tip), color=AXIS_COLORS[i], line_width=line_width, render_lines_as_tubes=True)
        pl.add_mesh(pv.Cone(center=tip, direction=T[:3, i], height=0.25 * scale, radius=0.08 * scale,
                            resolution=16), color=AXIS_COLORS[i])
    if np.linalg.det(T[:3, :3]) < 0:  # left-handed: mark it so it cannot be mistaken
        pl.add_mesh(pv.Disc(center=o, inner=0.18 * scale, outer=0.3 * scale, normal=T[:3, 2], c_res=32),
                    color="magenta")
    if label and name:
        pl.add_point_labels(np.array([o]), [name], font_size=12, point_size=1, shape_opacity=0.3,
                            always_visible=True)


def _scene_scale(points: np.ndarray) -> float:
    if len(points) < 2:
        return 0.1
    extent = float(np.max(points.max(0) - points.min(0)))
    return max(extent * 0.08, 1e-3)


def plot_tree(tree, joints: Mapping[str, Any] | None = None, frames: Iterable[str] | None = None,
              plotter=None, scale: float | None = None, labels: bool = True, reference: str | None = None,
              off_screen: bool | None = None, window_size=(1024, 768)):
    """Draw ``tree`` (at ``joints``) in ``reference`` (default the root); returns the plotter."""
    pv = _pyvista()
    ref = reference or tree.root
    names = list(frames) if frames is not None else tree.names
    poses = {n: tree.lookup(ref, n, joints) for n in tree.names}
    pts = np.array([poses[n][:3, 3] for n in names])
    s = scale or _scene_scale(pts)
    pl = _plotter(plotter, off_screen, window_size)
    shown = set(names)
    for n in names:
        p = tree.parent(n)
        if p is not None and p in shown and np.linalg.norm(poses[n][:3, 3] - poses[p][:3, 3]) > 1e-12:
            pl.add_mesh(pv.Line(poses[p][:3, 3], poses[n][:3, 3]), color="grey", line_width=1)
        _add_triad(pl, poses[n], s, n, labels)
    return pl


def plot_robot(robot, q=None, plotter=None, ghosts: Sequence | None = None, path=None, labels: bool = True,
               off_screen: bool | None = None, window_size=(1024, 768), color: str = "#f0a030", base_pose=None):
    """Draw ``robot`` at ``q``: links as tubes between joint origins, joint axes as arrows,
    base and tool triads; ``ghosts`` (more configurations) drawn translucent; ``path``
    (an ``(n, dof)`` trajectory) draws the tool path as a polyline. ``base_pose`` places
    the robot's base in the plotter's frame (e.g. ``world.lookup("world", "base")``)."""
    pv = _pyvista()
    q = np.zeros(robot.dof) if q is None else robot.check_q(q)
    W = np.eye(4) if base_pose is None else np.asarray(base_pose, float)

    def fk(qq, frame=None):  # the robot's poses, seen from the plotter's frame
        return W @ robot.fk(qq, frame)
    pl = _plotter(plotter, off_screen, window_size)
    chain_frames = _chain_frames(robot)
    all_q = [q] + [robot.check_q(g) for g in (ghosts or [])]
    reach = _scene_scale(np.array([robot.fk(q, f)[:3, 3] for f in chain_frames] + [[0, 0, 0]]))
    for k, qq in enumerate(all_q):
        poses = [fk(qq, f) for f in chain_frames]
        pts = np.array([P[:3, 3] for P in poses])
        opacity = 1.0 if k == 0 else 0.25
        for a, b in zip(pts[:-1], pts[1:]):
            if np.linalg.norm(b - a) > 1e-9:
                pl.add_mesh(pv.Tube(pointa=a, pointb=b, radius=0.25 * reach, n_sides=20), color=color,
                            opacity=opacity, smooth_shading=True)
        if k == 0:
            for f in chain_frames:
                j = robot.tree.joint(f)
                if j is not None and hasattr(j, "axis"):
                    T_prev = fk(qq, robot.tree.parent(f)) @ robot.tree.pose(f)
                    axis = T_prev[:3, :3] @ j.axis
                    start = T_prev[:3, :3] @ getattr(j, "point", np.zeros(3)) + T_prev[:3, 3]
                    pl.add_mesh(pv.Arrow(start=start - axis * reach, direction=axis, scale=2.2 * reach,
                                         tip_radius=0.15, shaft_radius=0.05), color="#444444")
    _add_triad(pl, fk(q, robot.base), 1.5 * reach, robot.base, labels)
    _add_triad(pl, fk(q), 1.5 * reach, robot.tool, labels)
    if path is not None:
        P = fk(robot.check_q(path))[:, :3, 3]
        pl.add_mesh(pv.lines_from_points(P), color="#8030c0", line_width=3)
    return pl


def _chain_frames(robot) -> list[str]:
    """Frames from the base to the tool (inclusive), along the tree path."""
    return robot.tree.path(robot.base, robot.tool)


def world_to_pixel(plotter, point) -> tuple[int, int]:
    """Pixel ``(row, column)`` of a world point in the plotter's screenshot."""
    r = plotter.renderer
    r.SetWorldPoint(float(point[0]), float(point[1]), float(point[2]), 1.0)
    r.WorldToDisplay()
    x, y, _ = r.GetDisplayPoint()
    h = plotter.window_size[1]
    return int(round(h - 1 - y)), int(round(x))


def screenshot(plotter_or_path, path=None, camera=None, plotter=None) -> np.ndarray:
    """Render off screen to a PNG; returns the image ``(h, w, 3)``.

    ``screenshot(plotter, "x.png")``, or ``screenshot("x.png")`` for the plotter
    that framekin made last (``plot_tree``, ``plot_robot``, ...).
    """
    if path is None and isinstance(plotter_or_path, (str, os.PathLike)):
        path, pl = plotter_or_path, plotter or _LAST.get("plotter")
        if pl is None:
            raise FrameError("screenshot(path): no plotter yet; draw something first (plot_tree, robot.plot)")
    else:
        pl = plotter_or_path
    if camera is not None:
        pl.camera_position = camera
    img = pl.screenshot(os.fspath(path), return_img=True)
    return np.asarray(img)


def animate(robot, trajectory, path, fps: float = 20.0, window_size=(640, 480), camera="iso",
            trail: bool = True) -> int:
    """Write a joint trajectory ``(n, dof)`` as an animation; returns the number of frames.

    ``.gif`` is written with Pillow (a pyvista dependency); ``.mp4`` needs
    imageio with imageio-ffmpeg (``pip install imageio imageio-ffmpeg``).
    """
    traj = robot.check_q(trajectory)
    if traj.ndim != 2 or len(traj) < 1:
        raise FrameError(f"animate: trajectory must be (n, {robot.dof}), got shape {traj.shape}")
    path = os.fspath(path)
    images = []
    # One fixed camera for all frames: fit it to the whole motion first.
    pl0 = plot_robot(robot, traj[0], ghosts=[traj[-1]], path=traj, labels=False, off_screen=True,
                     window_size=window_size)
    pl0.camera_position = camera
    cam = pl0.camera_position
    pl0.close()
    for k in range(len(traj)):
        pl = plot_robot(robot, traj[k], path=traj[: k + 1] if trail and k else None, labels=False,
                        off_screen=True, window_size=window_size)
        pl.camera_position = cam
        images.append(np.asarray(pl.screenshot(return_img=True)))
        pl.close()
    if path.endswith(".mp4"):
        try:
            import imageio.v2 as imageio
            with imageio.get_writer(path, fps=fps) as w:
                for im in images:
                    w.append_data(im)
        except ImportError:
            raise RenderingUnavailable("MP4 needs imageio and imageio-ffmpeg: pip install imageio imageio-ffmpeg; "
                                       "or write a .gif") from None
    else:
        from PIL import Image
        frames = [Image.fromarray(im) for im in images]
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)
    return len(images)


def plot_points(points, scalars=None, path=None, label: str = "value", plotter=None, point_size: float = 6.0,
                off_screen: bool | None = None, window_size=(900, 700)):
    """Points coloured by ``scalars`` (e.g. a reachability map); ``path`` writes a PNG."""
    pv = _pyvista()
    pl = _plotter(plotter, True if path is not None else off_screen, window_size)
    cloud = pv.PolyData(np.asarray(points, float))
    if scalars is not None:
        cloud[label] = np.asarray(scalars, float)
        pl.add_mesh(cloud, scalars=label, point_size=point_size, render_points_as_spheres=True, cmap="viridis")
    else:
        pl.add_mesh(cloud, point_size=point_size, render_points_as_spheres=True)
    pl.add_axes()
    if path is not None:
        pl.camera_position = "iso"
        screenshot(pl, path)
    return pl
