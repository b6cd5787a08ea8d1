"""pyvista pictures of frame trees and points, and the pyvista helpers every layer's pictures use.

Extra ``viz``: ``pip install "framekin[viz]"``.

Frames are drawn as axis triads (x red, y green, z blue), left-handed frames
with a magenta ring at the origin, names as labels, thin grey lines from each
parent origin to its child. Off screen, a missing OpenGL library would make
VTK crash the whole process, so :func:`check_opengl` looks for one first and
raises :class:`RenderingUnavailable` with the packages to install.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from frames.errors import FrameError
from frames.viz.labels import add_labels
from frames.viz.render import (
    AXIS_COLORS,
    RenderingUnavailable,
    check_opengl,
    pyvista_module,
    quiet_vtk,
    world_to_display,
)

__all__ = [
    "plot_trajectory",
    "RenderingUnavailable",
    "check_opengl",
    "plot_tree",
    "plot_points",
    "screenshot",
    "world_to_pixel",
    "AXIS_COLORS",
    "pyvista_module",
    "new_plotter",
    "add_triad",
    "scene_scale",
    "triad_tips",
]

_LAST: dict = {}  # the plotter made last, for screenshot(path)


def new_plotter(plotter=None, off_screen: bool | None = None, window_size=(1024, 768)):
    """``plotter`` itself, or a new pyvista Plotter (off screen without a display; OpenGL checked first).

    Parameters
    ----------
    plotter : pyvista.Plotter, optional
    off_screen : bool, optional
        Default: off screen when there is no display (or under CI).
    window_size : (int, int)

    Returns
    -------
    pyvista.Plotter
    """
    if plotter is not None:
        return plotter
    pv = pyvista_module()
    if off_screen is None:
        off_screen = not os.environ.get("DISPLAY") or bool(os.environ.get("CI"))
    if off_screen:
        check_opengl()
        quiet_vtk()
    pl = pv.Plotter(off_screen=off_screen, window_size=list(window_size))
    _LAST["plotter"] = pl
    return pl


def add_triad(pl, T: np.ndarray, scale: float, name: str | None, label: bool, line_width: float = 5.0) -> bool:
    """Axes of the frame ``T`` (x red, y green, z blue), a magenta ring when left-handed, its name.

    Returns whether the frame is left-handed (for the legend).

    Parameters
    ----------
    pl : pyvista.Plotter
    T : ndarray, shape (4, 4)
        The frame's pose in the plotter's frame.
    scale : float
        Axis length (m).
    name : str or None
    label : bool
    line_width : float

    Returns
    -------
    bool
    """
    pv = pyvista_module()
    o = T[:3, 3]
    for i in range(3):
        tip = o + scale * T[:3, i]
        pl.add_mesh(pv.Line(o, tip), color=AXIS_COLORS[i], line_width=line_width, render_lines_as_tubes=True)
        pl.add_mesh(
            pv.Cone(center=tip, direction=T[:3, i], height=0.25 * scale, radius=0.08 * scale, resolution=16),
            color=AXIS_COLORS[i],
        )
    left = bool(np.linalg.det(T[:3, :3]) < 0)
    if left:  # left-handed: mark it so it cannot be mistaken (the legend explains it)
        ring = pv.Disc(center=o, inner=0.3 * scale, outer=0.5 * scale, normal=T[:3, 2], c_res=48)
        pl.add_mesh(ring, color="magenta", lighting=False)
        pl.add_mesh(ring.extract_feature_edges(), color="#800080", line_width=3)
    if label and name:
        add_labels(pl, [o], [name])
    return left


def scene_scale(points: np.ndarray) -> float:
    """A triad size that suits a scene spanning ``points`` (8% of its extent).

    Parameters
    ----------
    points : ndarray, shape (n, 3)

    Returns
    -------
    float
    """
    if len(points) < 2:
        return 0.1
    extent = float(np.max(points.max(0) - points.min(0)))
    return max(extent * 0.08, 1e-3)


def triad_tips(poses: np.ndarray, scale: float) -> np.ndarray:
    """Origins and axis tips ``(4 n, 3)`` of triads of length ``scale`` at ``poses (n, 4, 4)`` (what to frame).

    Parameters
    ----------
    poses : ndarray, shape (n, 4, 4)
    scale : float

    Returns
    -------
    ndarray, shape (4 n, 3)
    """
    o = poses[:, :3, 3]
    return np.concatenate([o] + [o + 1.25 * scale * poses[:, :3, i] for i in range(3)])  # the cones reach 1.25


def plot_tree(
    tree,
    joints: Mapping[str, Any] | None = None,
    frames: Iterable[str] | None = None,
    plotter=None,
    scale: float | None = None,
    labels: bool = True,
    reference: str | None = None,
    off_screen: bool | None = None,
    window_size=(1024, 768),
    title: str | None = None,
    floor: bool = True,
):
    """Draw ``tree`` (at ``joints``) in ``reference`` (default the root); returns the plotter.

    The picture gets a floor grid with a scale bar, a title, a legend and a camera framed on
    the frames (see :func:`frames.viz.scene.dress`).

    Parameters
    ----------
    tree : FrameTree
    joints : mapping, optional
        Joint values to draw the tree at.
    frames : iterable of str, optional
        Only these frames (default all).
    plotter : pyvista.Plotter, optional
        Draw into this plotter.
    scale : float, optional
        Triad length (m); from the scene's extent when omitted.
    labels : bool
    reference : str, optional
        The frame everything is drawn in (default the root).
    off_screen : bool, optional
    window_size : (int, int)
    title : str, optional
        Default: the number of frames and the reference frame.
    floor : bool
        Draw the floor grid and scale bar.

    Returns
    -------
    pyvista.Plotter
    """
    from frames.viz.scene import dress

    pv = pyvista_module()
    ref = reference or tree.root
    names = list(frames) if frames is not None else tree.names
    poses = {n: tree.lookup(ref, n, joints) for n in tree.names}
    pts = np.array([poses[n][:3, 3] for n in names])
    s = scale or scene_scale(pts)
    pl = new_plotter(plotter, off_screen, window_size)
    shown = set(names)
    left = False
    for n in names:
        p = tree.parent(n)
        if p is not None and p in shown and np.linalg.norm(poses[n][:3, 3] - poses[p][:3, 3]) > 1e-12:
            pl.add_mesh(pv.Line(poses[p][:3, 3], poses[n][:3, 3]), color="grey", line_width=1)
        left |= add_triad(pl, poses[n], s, n, labels)
    dress(
        pl,
        triad_tips(np.array([poses[n] for n in names]), s),
        title or f"{len(names)} frames, drawn in {ref!r}",
        floor=floor,
        left_handed=left,
    )
    return pl


def world_to_pixel(plotter, point) -> tuple[int, int]:
    """Pixel ``(row, column)`` of a world point in the plotter's screenshot.

    Parameters
    ----------
    plotter : pyvista.Plotter
    point : array_like, shape (3,)

    Returns
    -------
    (int, int)
    """
    x, y, _ = world_to_display(plotter.renderer, point)[0]
    h = plotter.window_size[1]
    return int(round(h - 1 - y)), int(round(x))


def screenshot(plotter_or_path, path=None, camera=None, plotter=None) -> np.ndarray:
    """Render off screen to a PNG; returns the image ``(h, w, 3)``.

    ``screenshot(plotter, "x.png")``, or ``screenshot("x.png")`` for the plotter
    that framekin made last (``plot_tree``, ``plot_robot``, ...); ``screenshot(plotter)``
    only returns the image (an animation's frames).

    Parameters
    ----------
    plotter_or_path : pyvista.Plotter or path
    path : path, optional
        The PNG to write (none: the image is only returned).
    camera : camera position, optional
    plotter : pyvista.Plotter, optional

    Returns
    -------
    ndarray, shape (h, w, 3)
    """
    if path is None and isinstance(plotter_or_path, (str, os.PathLike)):
        path, pl = plotter_or_path, plotter or _LAST.get("plotter")
        if pl is None:
            raise FrameError("screenshot(path): no plotter yet; draw something first (plot_tree, robot.plot)")
    else:
        pl = plotter_or_path
    if camera is not None:
        pl.camera_position = camera
    # pyvista's screenshot of an off-screen plotter returns the last rendered image; render what
    # changed since (moved actors, labels placed for this camera) first
    pl.render()
    img = pl.screenshot(None if path is None else os.fspath(path), return_img=True)
    return np.asarray(img)


def plot_points(
    points,
    scalars=None,
    path=None,
    label: str = "value",
    plotter=None,
    point_size: float = 6.0,
    off_screen: bool | None = None,
    window_size=(900, 700),
    title: str | None = None,
):
    """Points coloured by ``scalars`` (e.g. a reachability map); ``path`` writes a PNG.

    The colour bar is titled ``label`` (put the unit in it); the picture gets a floor grid,
    a scale bar and ``title``.

    Parameters
    ----------
    points : array_like, shape (n, 3)
    scalars : array_like, shape (n,), optional
    path : str, optional
        A PNG to write.
    label : str
        The colour bar's title.
    plotter : pyvista.Plotter, optional
    point_size : float
    off_screen : bool, optional
    window_size : (int, int)
    title : str, optional

    Returns
    -------
    pyvista.Plotter
    """
    pv = pyvista_module()
    pl = new_plotter(plotter, True if path is not None else off_screen, window_size)
    from frames.viz.scene import dress

    P = np.asarray(points, float).reshape(-1, 3)
    cloud = pv.PolyData(P)
    if scalars is not None:
        cloud[label] = np.asarray(scalars, float)
        bar = {"title": label, "vertical": True, "position_x": 0.86, "position_y": 0.25, "height": 0.5, "width": 0.06}
        bar |= {"color": "black", "fmt": "%.3g"}
        pl.add_mesh(
            cloud,
            scalars=label,
            point_size=point_size,
            render_points_as_spheres=True,
            cmap="viridis",
            scalar_bar_args=bar,
        )
    else:
        pl.add_mesh(cloud, point_size=point_size, render_points_as_spheres=True)
    dress(pl, P, title or f"{len(P)} points", legend=False)
    if path is not None:
        screenshot(pl, path)
    return pl


def plot_trajectory(
    source,
    frame: str | None = None,
    reference: str | None = None,
    times=None,
    every: int = 10,
    plotter=None,
    scale: float | None = None,
    color: str = "#8030c0",
    off_screen: bool | None = None,
    window_size=(1024, 768),
    title: str | None = None,
):
    """A frame's path through time: a polyline of its origin and an axis triad every ``every`` samples.

    Parameters
    ----------
    source : TransformBuffer or array_like, shape (n, 4, 4)
        A buffer (then ``frame``, ``reference`` and ``times`` say what to draw) or the poses themselves.
    frame, reference : str, optional
        With a buffer: the frame to follow and the frame to draw it in (``T_reference_frame``).
    times : array_like, shape (n,), optional
        With a buffer: the times to sample (default: 200 between the first and the newest common time).
    every : int
        A triad every this many samples (the first and the last always).
    plotter, scale, color, off_screen, window_size, title
        As :func:`plot_tree`.

    Returns
    -------
    pyvista.Plotter
    """
    from frames.buffer import TransformBuffer

    if isinstance(source, TransformBuffer):
        if frame is None or reference is None:
            raise FrameError("plot_trajectory of a buffer needs frame= and reference=")
        if times is None:
            t1 = source.latest_common_time(reference, frame)
            spans = [e["first"] for e in source.edges() if not e["static"] and e["first"] is not None]
            t0 = max(min(spans), t1 - 10.0) if spans else t1
            times = np.linspace(t0, t1, 200) if t1 > t0 else np.array([t1])
        poses = source.lookup(reference, frame, np.asarray(times, float))
    else:
        from frames.checks import as_array

        poses = as_array(source, (4, 4), "poses of plot_trajectory").reshape(-1, 4, 4)
    if every < 1:
        raise FrameError(f"every must be >= 1, got {every}")
    pv = pyvista_module()
    pts = poses[:, :3, 3]
    s = scale or scene_scale(pts)
    pl = new_plotter(plotter, off_screen, window_size)
    if len(pts) > 1:
        pl.add_mesh(pv.lines_from_points(pts), color=color, line_width=3)
    marks = sorted(set(range(0, len(poses), every)) | {len(poses) - 1})
    left = False
    for k in marks:
        left |= add_triad(pl, poses[k], s, None, False, line_width=3.0)
    from frames.viz.scene import dress

    if title is None:
        title = f"{frame} in {reference}: {len(poses)} poses" if frame else f"a path of {len(poses)} poses"
    dress(pl, np.concatenate([pts, triad_tips(poses[marks], s)]), title, left_handed=left)  # whole triads in view
    return pl
