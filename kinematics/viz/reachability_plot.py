"""Pictures of reachability maps: the map cut open in 3D beside two slices through the base
(pyvista, extra ``viz``).

Voxels are drawn as the cubes they are (points of a fixed pixel size leave moiré gaps between
them); the slices are the voxel layers through the base's origin, seen square on, with the base
marked, a scale bar and the same colour scale as the 3D view.
"""

from __future__ import annotations

import numpy as np

from kinematics.errors import KinematicsError

__all__ = ["plot_reachability", "map_values"]

_BASE_COLOR = "#e0109a"


def map_values(m, value: str | None = None) -> tuple[np.ndarray, str]:
    """The value drawn per voxel ``(nx, ny, nz)`` and its colour-bar title.

    Parameters
    ----------
    m : ReachabilityMap
    value : {"manipulability", "directions", "counts"}, optional
        Default: the share of tool directions when the map records them, else the best
        manipulability.

    Returns
    -------
    values : ndarray, shape (nx, ny, nz)
    label : str
    """
    if value is None:
        value = "directions" if m.n_directions else "manipulability"
    if value == "manipulability":
        return m.best, "manipulability (m³)"
    if value == "directions":
        return m.direction_fraction(), f"tool directions\n(share of {m.n_directions})"
    if value == "counts":
        return m.counts.astype(float), "samples per voxel"
    raise KinematicsError(f"plot_reachability: value must be 'manipulability', 'directions' or 'counts', got {value!r}")


def _voxel_grid(m, values: np.ndarray, label: str, keep: np.ndarray):
    """The occupied voxels among ``keep (nx, ny, nz)`` as an unstructured grid of cubes with ``label`` data."""
    from frames.viz.plot import pyvista_module

    pv = pyvista_module()
    g = pv.ImageData(dimensions=np.array(m.shape) + 1, spacing=(m.voxel,) * 3, origin=m.lower)
    g.cell_data[label] = values.ravel(order="F")  # VTK orders cells x fastest
    return g.extract_cells(np.flatnonzero((keep & (m.counts > 0)).ravel(order="F")))


def _layer(m, axis: int) -> int:
    """The voxel layer along ``axis`` that holds the base's origin (clamped into the map)."""
    return int(np.clip(np.floor(-m.lower[axis] / m.voxel), 0, m.shape[axis] - 1))


def _slice_panel(pl, m, values, label: str, clim, axis: int, name: str) -> None:
    """One slice (the layer through the base across ``axis``), seen square on, base and scale marked."""
    from frames.viz.plot import pyvista_module
    from frames.viz.scene import add_title, fit_camera, length_text, nice_step

    pv = pyvista_module()
    keep = np.zeros(m.shape, bool)
    k = _layer(m, axis)
    keep[(slice(None),) * axis + (k,)] = True
    cells = _voxel_grid(m, values, label, keep)
    across = m.lower[axis] + (k + 0.5) * m.voxel
    if cells.n_cells:
        pl.add_mesh(cells, scalars=label, cmap="viridis", clim=clim, show_scalar_bar=False)
        lo, hi = np.array(cells.bounds).reshape(3, 2).T
    else:
        lo, hi = m.lower.copy(), m.lower + np.array(m.shape) * m.voxel
    base = np.zeros(3)
    base[axis] = across  # a ball wider than the layer: seen from either side
    pl.add_mesh(pv.Sphere(radius=0.8 * m.voxel, center=base), color=_BASE_COLOR)
    tag = base.copy()
    tag[[i for i in range(3) if i != axis][1]] += 2.5 * m.voxel  # above (or beside) the mark, not on it
    pl.add_point_labels([tag], ["base"], font_size=12, shape_opacity=0.7, always_visible=True, show_points=False)
    inplane = [i for i in range(3) if i != axis]
    bar = nice_step(0.4 * (hi[inplane[0]] - lo[inplane[0]]))
    a = lo.copy()
    a[inplane[1]] -= 2 * m.voxel  # a little below (or beside) the slice
    a[axis] = across
    b = a.copy()
    b[inplane[0]] += bar
    pl.add_mesh(pv.Line(a, b), color="black", line_width=5)
    mid = (a + b) / 2
    mid[inplane[1]] -= 1.5 * m.voxel
    pl.add_point_labels(
        [mid], [length_text(bar)], font_size=11, shape_opacity=0.7, always_visible=True, show_points=False
    )
    plane = "xyz"[axis]
    add_title(pl, f"{name}: layer {plane} = {across:+.2f} m", font_size=10)
    pl.enable_parallel_projection()
    view = {0: "yz", 1: "xz", 2: "xy"}[axis]
    pts = np.vstack([lo, hi, a, b, mid - m.voxel, base])
    fit_camera(pl, pts, view, margin=0.12)


def plot_reachability(
    m,
    path=None,
    cut: str | None = "y",
    value: str | None = None,
    slices: bool = True,
    title: str | None = None,
    window_size=None,
    off_screen: bool | None = None,
):
    """A :class:`~kinematics.workspace.ReachabilityMap` as voxels: cut open in 3D, with slices beside it.

    The 3D view shows the occupied voxels as cubes, cut open through the base axis (only
    voxels with ``y ≤ 0``; ``cut="x"``: ``x ≤ 0``; ``None``: all). With ``slices`` two panels
    on the right show the voxel layers through the base's origin square on: the side (plane
    ``y = 0``) and the top (plane ``z = 0``), the base marked in magenta, each with a scale bar.
    All panels share one colour scale: the best manipulability ``√det(J·Jᵀ)`` (m³ for six or
    more joints), or with a map built with ``directions=K`` the share of tool directions that
    reach each voxel (``value`` chooses).

    Parameters
    ----------
    m : ReachabilityMap
    path : str, optional
        A PNG to write.
    cut : {"y", "x", None}
    value : {"manipulability", "directions", "counts"}, optional
        See :func:`map_values`.
    slices : bool
        Draw the two slices beside the 3D view.
    title : str, optional
        Default: the samples, the voxels and the cut.
    window_size : (int, int), optional
        Default (1280, 640) with slices, (900, 700) without.
    off_screen : bool, optional

    Returns
    -------
    pyvista.Plotter
    """
    from frames.viz.plot import new_plotter, pyvista_module, screenshot
    from frames.viz.scene import dress

    if cut not in (None, "x", "y"):
        raise KinematicsError(f"plot_reachability: cut must be 'x', 'y' or None, got {cut!r}")
    values, label = map_values(m, value)
    pv = pyvista_module()
    size = window_size or ((1280, 640) if slices else (900, 700))
    if slices:
        new_plotter(None, True, (8, 8))  # checks OpenGL first, like every picture
        pl = pv.Plotter(off_screen=True if path is not None else off_screen, shape="1|2", window_size=list(size))
        pl.subplot(0)
    else:
        pl = new_plotter(None, True if path is not None else off_screen, size)
    reached = values[m.counts > 0]
    clim = (float(reached.min()), float(reached.max())) if reached.size else (0.0, 1.0)
    keep = np.ones(m.shape, bool)
    if cut is not None:
        ax = "xy".index(cut)
        centre = m.lower[ax] + (np.arange(m.shape[ax]) + 0.5) * m.voxel
        keep &= np.expand_dims(centre <= 0.5 * m.voxel, [i for i in range(3) if i != ax])
    cells = _voxel_grid(m, values, label, keep)
    bar = {"title": label, "vertical": True, "position_x": 0.82, "position_y": 0.2, "height": 0.5, "width": 0.05}
    bar |= {"color": "black", "fmt": "%.3g"}
    if cells.n_cells:
        pl.add_mesh(cells, scalars=label, cmap="viridis", clim=clim, scalar_bar_args=bar)
    samples = int(m.counts.sum()) + int(m.outside)
    how = f", cut at {cut} = 0" if cut else ""
    text = title or f"reachability: {samples:,} samples, {int((m.counts > 0).sum()):,} voxels ({m.voxel:g} m){how}"
    pts = np.array(cells.bounds).reshape(3, 2).T if cells.n_cells else np.zeros((1, 3))
    dress(pl, pts, text, legend=False, floor_z=float(pts[:, 2].min()))  # the floor under the map, not through it
    if slices:
        pl.subplot(1)
        _slice_panel(pl, m, values, label, clim, 1, "side")
        pl.subplot(2)
        _slice_panel(pl, m, values, label, clim, 2, "top")
        pl.subplot(0)
    if path is not None:
        screenshot(pl, path)
    return pl
