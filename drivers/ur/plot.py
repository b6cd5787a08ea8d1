"""A picture of a monitor file: position and rotation error over time (pyvista, extra ``viz``)."""

from __future__ import annotations

import os

import numpy as np

from drivers.ur.monitor import read_monitor
from frames.viz.plot import new_plotter, pyvista_module

__all__ = ["plot_monitor"]


def plot_monitor(path, out, window_size=(1000, 500), robot: str | None = None) -> np.ndarray:
    """Write a PNG: position error (mm, top) and rotation error (mrad, bottom) against time.

    The y axes start at 0 (a band of 0.95–1.15 mm is noise, not a trend), each panel states
    the mean, 95th percentile and maximum of the ok rows, and the title names the robot and
    the duration. Gaps (dropped connections) and readings that are not ok are vertical red lines.
    Returns the image ``(h, w, 3)``.

    Parameters
    ----------
    path : str or path-like
        A monitor CSV or NPZ.
    out : str or path-like
        The PNG to write.
    window_size : (int, int)
    robot : str, optional
        For the title (default: the file name).
    """
    pv = pyvista_module()
    data = read_monitor(path)
    status = np.asarray(data["status"], dtype=str)
    ok = np.char.startswith(status, "ok")
    t = np.asarray(data["time"], float)
    pl = new_plotter(None, True, window_size)
    charts = []
    for i, (key, scale, label) in enumerate(
        (("position_error", 1e3, "position error (mm)"), ("rotation_error", 1e3, "rotation error (mrad)"))
    ):
        ch = pv.Chart2D(size=(1.0, 0.5), loc=(0.0, 0.5 - 0.5 * i), x_label="time (s)", y_label=label)
        y = np.asarray(data[key], float) * scale
        yo = y[ok & np.isfinite(y)]
        if ok.any():
            ch.line(t[ok], y[ok], color="b", width=2.0)
        top = float(yo.max()) if yo.size else 1.0
        top = top if top > 0 else 1.0
        for tb in t[~ok]:
            ch.line([tb, tb], [0.0, top], color="r", width=1.0)
        ch.y_range = [0.0, 1.15 * top]  # from 0: the size of the error, not its noise, is what shows
        if t.size:
            ch.x_range = [float(t.min()), float(max(t.max(), t.min() + 1e-9))]
        unit = label.split("(")[-1].rstrip(")")
        stats = (
            f"mean {yo.mean():.3g}, p95 {np.percentile(yo, 95):.3g}, max {yo.max():.3g} {unit}"
            if yo.size
            else "no ok rows"
        )
        duration = float(t.max() - t.min()) if t.size else 0.0
        who = robot or os.path.basename(os.fspath(path))
        ch.title = f"{who}: {duration:.1f} s, {int(ok.sum())} ok rows. {stats}" if i == 0 else stats
        pl.add_chart(ch)
        charts.append(ch)
    img = pl.screenshot(os.fspath(out), return_img=True)
    pl.close()
    return np.asarray(img)
