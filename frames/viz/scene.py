"""What every picture gets around its subject: a floor grid with a metre scale, a title, a
legend and a camera framed on what is drawn (pyvista, extra ``viz``)."""

from __future__ import annotations

import numpy as np

from frames.viz.render import AXIS_COLORS, pyvista_module, world_to_display

__all__ = ["nice_step", "add_floor", "add_title", "add_legend", "fit_camera", "dress", "length_text"]

GRID_COLOR = "#c8c8c8"
SCALE_COLOR = "#202020"


def nice_step(length: float) -> float:
    """The largest of 1, 2 or 5 × 10^k that is at most ``length`` (a round grid or scale length).

    Parameters
    ----------
    length : float

    Returns
    -------
    float
    """
    if not np.isfinite(length) or length <= 0:
        return 1.0
    k = np.floor(np.log10(length))
    for m in (5.0, 2.0, 1.0):
        if m * 10**k <= length * (1 + 1e-9):
            return float(m * 10**k)
    return float(10**k)


def add_floor(pl, points, z: float | None = None, toward=None) -> dict:
    """A grid on the floor under ``points`` and a scale bar of round length along its front edge.

    The floor is at ``z`` (default: 0 when the scene spans it, else its lowest point). The grid
    step is a round length near a tenth of the scene; the bar is labelled with its length.

    Parameters
    ----------
    pl : pyvista.Plotter
    points : array_like, shape (n, 3)
        What is drawn (its extent sizes the grid).
    z : float, optional
    toward : array_like, shape (3,), optional
        The camera position: the scale bar goes on the grid edge nearest it.

    Returns
    -------
    dict
        ``step`` (grid spacing, m), ``bar`` (scale bar length, m), ``bar_ends`` (its end points),
        ``z``.
    """
    pv = pyvista_module()
    P = np.asarray(points, float).reshape(-1, 3)
    lo, hi = P.min(0), P.max(0)
    extent = max(float(np.max(hi[:2] - lo[:2])), float(hi[2] - lo[2]), 1e-3)
    step = nice_step(extent / 8)
    if z is None:  # the plane z = 0 (a robot's base, a world's ground) when the scene reaches it
        z = 0.0 if lo[2] <= 1e-9 <= hi[2] + 1e-9 else lo[2]
    z0 = float(z)
    a = np.floor((lo[:2] - 0.15 * extent) / step) * step
    b = np.ceil((hi[:2] + 0.15 * extent) / step) * step
    xs = np.arange(a[0], b[0] + step / 2, step)
    ys = np.arange(a[1], b[1] + step / 2, step)
    segs = [((x, a[1], z0), (x, b[1], z0)) for x in xs] + [((a[0], y, z0), (b[0], y, z0)) for y in ys]
    pts = np.array(segs, float).reshape(-1, 3)
    cells = np.column_stack([np.full(len(segs), 2), np.arange(0, 2 * len(segs), 2), np.arange(1, 2 * len(segs), 2)])
    pl.add_mesh(pv.PolyData(pts, lines=cells.ravel()), color=GRID_COLOR, line_width=1, name="floor_grid")
    bar = nice_step(0.5 * (b[0] - a[0]))
    # the bar lies along the x edge of what is drawn (not of the padded grid) nearest the camera
    y, x0, sign = lo[1], lo[0], 1.0
    if toward is not None:
        y = hi[1] if toward[1] > (lo[1] + hi[1]) / 2 else lo[1]
        x0, sign = (hi[0], -1.0) if toward[0] > (lo[0] + hi[0]) / 2 else (lo[0], 1.0)
    ends = np.array([[x0, y, z0], [x0 + sign * bar, y, z0]])
    pl.add_mesh(pv.Line(ends[0], ends[1]), color=SCALE_COLOR, line_width=6, name="scale_bar")
    return {"step": step, "bar": bar, "bar_ends": ends, "z": z0}


def length_text(m: float) -> str:
    """``0.5 m``, ``20 mm``, ``2 m``: a round length as a person writes it."""
    return f"{m * 1e3:g} mm" if m < 0.1 else f"{m:g} m"


def add_title(pl, text: str, font_size: int = 11) -> None:
    """A one-line title at the top edge, its font made smaller until it fits the window's width."""
    fit = int(0.95 * pl.window_size[0] / (1.4 * max(len(text), 1)))  # a character: about 1.4 font sizes wide
    pl.add_text(text, position="upper_edge", font_size=max(6, min(font_size, fit)), color="black", name="title")


def add_legend(pl, left_handed: bool = False, extra: list | None = None) -> None:
    """A small legend in the lower right corner: the axis colours, and the left-handed marker if shown.

    Parameters
    ----------
    pl : pyvista.Plotter
    left_handed : bool
        Explain the magenta ring (a left-handed frame).
    extra : list of (label, colour), optional
    """
    entries = [[f"{a} axis", tuple(c / 255 for c in rgb)] for a, rgb in zip("xyz", AXIS_COLORS)]
    if left_handed:
        entries.append(["left-handed frame (ring)", "magenta"])
    entries += [list(e) for e in extra or []]
    h = 0.035 * len(entries)
    pl.add_legend(entries, bcolor="white", border=True, size=(0.2, h), loc="lower right", face="rectangle")


def fit_camera(pl, points, view="iso", margin: float = 0.06) -> None:
    """Point the camera along ``view`` and zoom and pan until ``points`` fill the picture.

    pyvista's own reset fits a sphere around the scene and leaves wide borders; this fits the
    projected bounding box, within ``margin`` of the window on each side.

    Parameters
    ----------
    pl : pyvista.Plotter
    points : array_like, shape (n, 3)
    view : str or camera position
        ``"iso"``, ``"xy"``, ... or a pyvista camera position.
    margin : float
        Fraction of the window left free on each side.
    """
    P = np.asarray(points, float).reshape(-1, 3)
    lo, hi = P.min(0), P.max(0)
    pl.camera_position = view
    pl.reset_camera(bounds=(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
    ren, cam = pl.renderer, pl.camera
    w, h = pl.window_size
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for _ in range(3):  # perspective: the projected box changes with the zoom; three rounds settle it
        d = world_to_display(ren, corners)[:, :2]
        (x0, y0), (x1, y1) = d.min(0), d.max(0)
        bw, bh = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
        zoom = min(w * (1 - 2 * margin) / bw, h * (1 - 2 * margin) / bh)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2  # pan: the box's centre to the window's
        fp = np.array(cam.focal_point)
        fz = world_to_display(ren, fp)[0, 2]
        ren.SetDisplayPoint(cx, cy, fz)
        ren.DisplayToWorld()
        wp = np.array(ren.GetWorldPoint())
        shift = wp[:3] / wp[3] - fp
        cam.focal_point = tuple(fp + shift)
        cam.position = tuple(np.array(cam.position) + shift)
        cam.zoom(zoom)
        ren.ResetCameraClippingRange()


def dress(
    pl,
    points,
    title: str | None = None,
    floor: bool = True,
    legend: bool = True,
    left_handed: bool = False,
    view="iso",
    margin: float = 0.06,
) -> dict:
    """Add ``points`` to what the picture shows and (re)build its floor, scale, title, legend and camera.

    Each drawing function calls this once at its end; drawing more into the same plotter calls
    it again, and the floor, the scale bar and the camera then fit everything drawn so far. A
    camera the user has moved since is left alone.

    Parameters
    ----------
    pl : pyvista.Plotter
    points : array_like, shape (n, 3)
        What was just drawn.
    title : str, optional
        Replaces the title (the first one given stays otherwise).
    floor, legend : bool
    left_handed : bool
        A left-handed frame is drawn: the legend explains its ring.
    view : str or camera position
    margin : float

    Returns
    -------
    dict
        The scene: ``points``, ``floor`` (what :func:`add_floor` returned, or None), ...
    """
    from frames.viz.labels import add_labels, relabel

    sc = getattr(pl, "_framekin_scene", None)
    if sc is None:
        sc = {"points": np.zeros((0, 3)), "title": None, "left_handed": False, "floor": None, "cam": None}
        pl._framekin_scene = sc
    sc["points"] = np.vstack([sc["points"], np.asarray(points, float).reshape(-1, 3)])
    sc["left_handed"] |= bool(left_handed)
    P = sc["points"]
    if len(P) == 0:
        return sc
    cam = pl.renderer.GetActiveCamera()
    ours = sc["cam"] is None or cam.GetMTime() == sc["cam"]  # the user has not moved the camera
    if floor:
        if ours:
            fit_camera(pl, P, view, margin)  # first, to know which edge of the floor faces the camera
        info = add_floor(pl, P, toward=np.array(cam.GetPosition()))
        text, mid = length_text(info["bar"]), info["bar_ends"].mean(0)
        if sc["floor"] is None:
            sc["scale_label"] = add_labels(pl, [mid], [text], kind="scale")[0]
        else:
            relabel(pl, sc["scale_label"], mid, text)
        sc["floor"] = info
        P = np.vstack([P, info["bar_ends"]])
    if title is not None or sc["title"] is None:
        sc["title"] = title
        if title:
            add_title(pl, title)
    if legend:
        add_legend(pl, sc["left_handed"])
    if ours:
        fit_camera(pl, P, view, margin)
        sc["cam"] = cam.GetMTime()
    return sc
