"""Frame labels that never cover each other (pyvista, extra ``viz``).

A label is text in a light box near its anchor point. Before every render, if the camera or
the window changed, the labels are placed again: each tries positions around its anchor
(nearest first, in eight directions) and takes the first whose box stays inside the window
and clear of the boxes placed before it and of the other anchors; a label moved away from
its anchor gets a thin leader line back to it.
"""

from __future__ import annotations

import numpy as np

from frames.viz.render import world_to_display

__all__ = ["add_labels", "relabel", "label_boxes", "layout_labels", "set_labels_visible"]

_RADII = (6.0, 18.0, 34.0, 54.0, 80.0, 115.0, 160.0)
_DIRECTIONS = ((1, 1), (1, 0), (0, 1), (-1, 1), (-1, 0), (1, -1), (0, -1), (-1, -1))


class _Labels:
    def __init__(self, pl) -> None:
        self.pl = pl
        self.items: list[dict] = []
        self.stamp: tuple = ()
        self.observer = pl.renderer.AddObserver("StartEvent", lambda *a: self.layout())

    def layout(self, force: bool = False) -> None:
        ren = self.pl.renderer
        stamp = (ren.GetActiveCamera().GetMTime(), tuple(ren.GetSize()), len(self.items))
        if stamp == self.stamp and not force:
            return
        self.stamp = stamp
        w, h = ren.GetSize()
        anchors = world_to_display(ren, [it["point"] for it in self.items])[:, :2]
        placed: list[tuple[float, float, float, float]] = []
        self.estimated = False
        order = sorted(range(len(self.items)), key=lambda i: (-anchors[i][1], anchors[i][0]))  # top first
        for i in order:
            it, a = self.items[i], anchors[i]
            bw, bh = _measure(ren, it)
            self.estimated |= (bw, bh) == it["size"]
            best, best_cost = None, np.inf
            for r in _RADII:
                for dx, dy in _DIRECTIONS:
                    x = a[0] + dx * r - (bw if dx < 0 else bw / 2 if dx == 0 else 0)
                    y = a[1] + dy * r - (bh if dy < 0 else bh / 2 if dy == 0 else 0)
                    box = (x, y, x + bw, y + bh)
                    cost = _overlap(box, placed) + _outside(box, w, h)
                    cost += sum(_contains(box, b, 3.0) for j, b in enumerate(anchors) if j != i) * 50.0
                    if cost < best_cost:
                        best, best_cost = box, cost
                    if cost == 0:
                        break
                if best_cost == 0:
                    break
            assert best is not None
            placed.append(best)
            it["box"] = best
            it["text"].SetDisplayPosition(int(round(best[0])), int(round(best[1])))
            near = np.clip(a, best[:2], best[2:])  # the box's point nearest the anchor
            leader = it["leader"]
            far = it["far"] = float(np.linalg.norm(near - a)) > 8.0
            leader.SetVisibility(far and not it.get("hidden", False))
            if far:
                pts = leader.GetMapper().GetInput().GetPoints()
                pts.SetPoint(0, a[0], a[1], 0.0)
                pts.SetPoint(1, near[0], near[1], 0.0)
                pts.Modified()
        if self.estimated:  # no font metrics before the first render: place them again at the next
            self.stamp = ()


def _measure(ren, it) -> tuple[float, float]:
    """The label's box in pixels as VTK draws it (font metrics), else the estimate from its length."""
    bb = [0.0, 0.0, 0.0, 0.0]
    try:
        it["text"].GetBoundingBox(ren, bb)
    except Exception:  # no render window yet
        return it["size"]
    w, h = bb[1] - bb[0], bb[3] - bb[2]
    return (w, h) if w > 0 and h > 0 else it["size"]


def _estimate(name: str, font_size: int) -> tuple[float, float]:
    """A label's box in pixels before VTK can measure it (no render yet): about 0.6 em a character."""
    return 0.6 * font_size * max(len(name), 1) + 8.0, 1.25 * font_size + 6.0


def _overlap(box, placed) -> float:
    x0, y0, x1, y1 = box
    s = 0.0
    for u0, v0, u1, v1 in placed:
        s += max(0.0, min(x1, u1) - max(x0, u0) + 2) * max(0.0, min(y1, v1) - max(y0, v0) + 2)
    return s


def _outside(box, w, h, pad: float = 4.0) -> float:
    x0, y0, x1, y1 = box  # the pad keeps the text's frame, drawn around the box, inside the window too
    return 1e3 * (max(0.0, pad - x0) + max(0.0, pad - y0) + max(0.0, x1 - w + pad) + max(0.0, y1 - h + pad))


def _contains(box, p, pad: float) -> bool:
    return bool(box[0] - pad <= p[0] <= box[2] + pad and box[1] - pad <= p[1] <= box[3] + pad)


def _store(pl) -> _Labels:
    s = getattr(pl, "_framekin_labels", None)
    if s is None:
        s = _Labels(pl)
        pl._framekin_labels = s
    return s


def add_labels(pl, points, names, font_size: int = 12, kind: str = "frame") -> list[dict]:
    """Add text labels for ``points`` (world coordinates) that the layout keeps apart.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    points : array_like, shape (n, 3)
        Points (m).
    names : sequence of str
    font_size : int
    kind : str
        A tag for :func:`label_boxes` (``"frame"``, ``"scale"``, ...).

    Returns
    -------
    list of dict
        The labels, for :func:`relabel`.
    """
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkRenderingCore import vtkActor2D, vtkPolyDataMapper2D, vtkTextActor

    s = _store(pl)
    made = []
    for p, name in zip(np.asarray(points, float).reshape(-1, 3), names):
        t = vtkTextActor()
        t.SetInput(str(name))
        prop = t.GetTextProperty()
        prop.SetFontSize(font_size)
        prop.SetColor(0.05, 0.05, 0.05)
        prop.SetBackgroundColor(1.0, 1.0, 1.0)
        prop.SetBackgroundOpacity(0.75)
        prop.SetFrame(True)
        prop.SetFrameColor(0.6, 0.6, 0.6)
        pts = vtkPoints()
        pts.SetNumberOfPoints(2)
        pts.SetPoint(0, 0, 0, 0)
        pts.SetPoint(1, 0, 0, 0)
        lines = vtkCellArray()
        lines.InsertNextCell(2)
        lines.InsertCellPoint(0)
        lines.InsertCellPoint(1)
        poly = vtkPolyData()
        poly.SetPoints(pts)
        poly.SetLines(lines)
        mapper = vtkPolyDataMapper2D()
        mapper.SetInputData(poly)
        leader = vtkActor2D()
        leader.SetMapper(mapper)
        leader.GetProperty().SetColor(0.35, 0.35, 0.35)
        leader.GetProperty().SetLineWidth(1.0)
        pl.renderer.AddViewProp(leader)
        pl.renderer.AddViewProp(t)
        size = _estimate(str(name), font_size)
        made.append({"point": tuple(p), "name": str(name), "kind": kind, "text": t, "leader": leader, "size": size})
    s.items += made
    s.stamp = ()
    return made


def relabel(pl, item: dict, point, name: str) -> None:
    """Move a label made by :func:`add_labels` and change its text.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    item : dict
    point : array_like, shape (3,)
    name : str
        A name.
    """
    item["point"], item["name"] = tuple(np.asarray(point, float)), str(name)
    item["text"].SetInput(str(name))
    item["size"] = _estimate(str(name), item["text"].GetTextProperty().GetFontSize())
    _store(pl).stamp = ()


def layout_labels(pl) -> None:
    """Place the labels for the current camera now (it also happens before every render).

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    """
    s = getattr(pl, "_framekin_labels", None)
    if s is not None:
        s.layout(force=True)


def label_boxes(pl) -> list[tuple[str, str, tuple[float, float, float, float]]]:
    """``(name, kind, (x0, y0, x1, y1))`` of every label, in display pixels (y up), as VTK draws it.

    The boxes come from VTK's own text metrics at the labels' current positions, not from the
    layout's bookkeeping, so a test of them checks what is on screen.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.

    Returns
    -------
    list[tuple[str, str, tuple[float, float, float, float]]]
    """
    s = getattr(pl, "_framekin_labels", None)
    if s is None:
        return []
    out = []
    for it in s.items:
        bb = [0.0, 0.0, 0.0, 0.0]
        it["text"].GetBoundingBox(pl.renderer, bb)  # the text's extent (with its frame) about its position
        x, y = it["text"].GetPositionCoordinate().GetComputedDisplayValue(pl.renderer)
        out.append((it["name"], it["kind"], (x + bb[0], y + bb[2], x + bb[1], y + bb[3])))
    return out


def set_labels_visible(pl, on: bool, kind: str | None = None) -> None:
    """Show or hide the labels (of one ``kind``, or all) and their leader lines.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    on : bool
    kind : str, optional
    """
    s = getattr(pl, "_framekin_labels", None)
    for it in s.items if s is not None else []:
        if kind is None or it["kind"] == kind:
            it["text"].SetVisibility(bool(on))
            it["leader"].SetVisibility(bool(on) and it.get("far", False))
            it["hidden"] = not on
