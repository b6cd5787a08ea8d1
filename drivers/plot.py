"""A picture of a monitor file: position and rotation error over time (pyvista, extra ``viz``)."""

from __future__ import annotations

import os

import numpy as np

from frames.plot import new_plotter, pyvista_module

from .monitor import read_monitor

__all__ = ["plot_monitor"]


def plot_monitor(path, out, window_size=(1000, 500)) -> np.ndarray:
    """Write a PNG: position error (mm, top) and rotation error (mrad, bottom) against time.

    Gaps (dropped connections) and rejected readings are marked as vertical red lines.
    Returns the image ``(h, w, 3)``.

    Parameters
    ----------
    path : str or path-like
        A monitor CSV or NPZ.
    out : str or path-like
        The PNG to write.
    window_size : (int, int)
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
        if ok.any():
            ch.line(t[ok], y[ok], color="b", width=2.0)
        top = float(np.nanmax(y[ok])) if ok.any() else 1.0
        for tb in t[~ok]:
            ch.line([tb, tb], [0.0, top if top > 0 else 1.0], color="r", width=1.0)
        ch.title = os.path.basename(os.fspath(path)) if i == 0 else ""
        pl.add_chart(ch)
        charts.append(ch)
    img = pl.screenshot(os.fspath(out), return_img=True)
    pl.close()
    return np.asarray(img)
