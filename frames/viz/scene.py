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
    covers the footprint of ``points`` (their x-y extent) and one grid step around it, with a
    step of a round length near a tenth of that footprint; the bar, labelled with its length,
    lies on the grid's edge nearest the camera, outside what is drawn.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    points : array_like, shape (n, 3)
        What is drawn (its footprint sizes the grid).
    z : float, optional
    toward : array_like, shape (3,), optional
        The camera position: the scale bar goes on the grid edge nearest it.

    Returns
    -------
    dict
        ``step`` (grid spacing, m), ``bar`` (scale bar length, m), ``bar_ends`` (its end points),
        ``z``, ``corners`` (the grid's four corners).
    """
    pv = pyvista_module()
    P = np.asarray(points, float).reshape(-1, 3)
    lo, hi = P.min(0), P.max(0)
    footprint = max(float(np.max(hi[:2] - lo[:2])), 1e-3)
    step = nice_step(footprint / 8)
    if z is None:  # the plane z = 0 (a robot's base, a world's ground) when the scene reaches it
        z = 0.0 if lo[2] <= 1e-9 <= hi[2] + 1e-9 else lo[2]
    z0 = float(z)
    a = np.floor(lo[:2] / step) * step - step
    b = np.ceil(hi[:2] / step) * step + step
    xs = np.arange(a[0], b[0] + step / 2, step)
    ys = np.arange(a[1], b[1] + step / 2, step)
    segs = [((x, a[1], z0), (x, b[1], z0)) for x in xs] + [((a[0], y, z0), (b[0], y, z0)) for y in ys]
    pts = np.array(segs, float).reshape(-1, 3)
    cells = np.column_stack([np.full(len(segs), 2), np.arange(0, 2 * len(segs), 2), np.arange(1, 2 * len(segs), 2)])
    pl.add_mesh(pv.PolyData(pts, lines=cells.ravel()), color=GRID_COLOR, line_width=1, name="floor_grid")
    bar = nice_step(0.5 * (b[0] - a[0]))
    # on the grid's x edge nearest the camera, from its corner: one step away from what is drawn
    y, x0, sign = a[1], a[0], 1.0
    if toward is not None:
        y = b[1] if toward[1] > (lo[1] + hi[1]) / 2 else a[1]
        x0, sign = (b[0], -1.0) if toward[0] > (lo[0] + hi[0]) / 2 else (a[0], 1.0)
    ends = np.array([[x0, y, z0], [x0 + sign * bar, y, z0]])
    pl.add_mesh(pv.Line(ends[0], ends[1]), color=SCALE_COLOR, line_width=6, name="scale_bar")
    corners = np.array([[a[0], a[1], z0], [b[0], a[1], z0], [a[0], b[1], z0], [b[0], b[1], z0]])
    return {"step": step, "bar": bar, "bar_ends": ends, "z": z0, "corners": corners}


def length_text(m: float) -> str:
    """``0.5 m``, ``20 mm``, ``2 m``: a round length as a person writes it.

    Parameters
    ----------
    m : float

    Returns
    -------
    str
    """
    return f"{m * 1e3:g} mm" if m < 0.1 else f"{m:g} m"


def add_title(pl, text: str, font_size: int = 11) -> None:
    """A title at the top edge, its font made smaller until it fits the window's (or subplot's) width;
    a title too long even at the smallest font is broken after its "; " parts onto more lines.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    text : str
    font_size : int, optional
    """
    vx0, _, vx1, _ = pl.renderer.GetViewport()  # a subplot's title fits the subplot
    width = pl.window_size[0] * (vx1 - vx0)

    def fit(lines: list[str]) -> int:  # a character: about 1.4 font sizes wide
        return int(0.95 * width / (1.4 * max(max(len(x) for x in lines), 1)))

    lines = [text]
    if fit(lines) < 6 and "; " in text:
        parts, lines = text.split("; "), []
        for part in parts:
            if lines and fit([lines[-1] + "; " + part]) >= 6:
                lines[-1] += "; " + part
            else:
                lines.append(part)
    size = max(6, min(font_size, fit(lines)))
    pl.add_text("\n".join(lines), position="upper_edge", font_size=size, color="black", name="title")


def add_legend(pl, left_handed: bool = False, extra: list | None = None) -> None:
    """A small legend in the lower right corner: the axis colours, and the left-handed marker if shown.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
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
        The plotter to draw into.
    points : array_like, shape (n, 3)
        Points (m).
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
    W, H = pl.window_size
    vx0, vy0, vx1, vy1 = ren.GetViewport()  # a subplot's share of the window
    w, h = W * (vx1 - vx0), H * (vy1 - vy0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for _ in range(3):  # perspective: the projected box changes with the zoom; three rounds settle it
        d = world_to_display(ren, corners)[:, :2]
        (x0, y0), (x1, y1) = d.min(0), d.max(0)
        bw, bh = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
        zoom = min(w * (1 - 2 * margin) / bw, h * (1 - 2 * margin) / bh)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2  # pan: the box's centre to the viewport's (the focal point's)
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
    floor_z: float | None = None,
) -> dict:
    """Add ``points`` to what the picture shows and (re)build its floor, scale, title, legend and camera.

    Each drawing function calls this once at its end; drawing more into the same plotter calls
    it again, and the floor, the scale bar and the camera then fit everything drawn so far. A
    camera the user has moved since is left alone.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    points : array_like, shape (n, 3)
        What was just drawn.
    title : str, optional
        Replaces the title (the first one given stays otherwise).
    floor, legend : bool
    left_handed : bool
        A left-handed frame is drawn: the legend explains its ring.
    view : str or camera position
    margin : float
        A clearance that counts as contact (m).
    floor_z : float, optional
        The floor's height (default: see :func:`add_floor`).

    Returns
    -------
    dict
        The scene: ``points``, ``floor`` (what :func:`add_floor` returned, or None), ...
    """
    from frames.viz.labels import add_labels, relabel

    scenes = pl.__dict__.setdefault("_framekin_scenes", {})  # one per subplot (renderer)
    sc = scenes.get(id(pl.renderer))
    if sc is None:
        sc = {"points": np.zeros((0, 3)), "title": None, "left_handed": False, "floor": None, "cam": None}
        scenes[id(pl.renderer)] = sc
        pl.__dict__.setdefault("_framekin_scene", sc)  # the first subplot's, for callers and tests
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
        info = add_floor(pl, P, floor_z, toward=np.array(cam.GetPosition()))
        text, mid = length_text(info["bar"]), info["bar_ends"].mean(0)
        if sc["floor"] is None:
            sc["scale_label"] = add_labels(pl, [mid], [text], kind="scale")[0]
        else:
            relabel(pl, sc["scale_label"], mid, text)
        sc["floor"] = info
        P = np.vstack([P, info["corners"], info["bar_ends"]])  # the grid is in the picture, never cut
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
