"""Pictures: 40 frames of a UR5e at 800×600, and one slider step of the viewer (off screen).

Side by side in one run: ``animate`` (one plotter, actors moved by their FK matrices) against
the naive loop a user would write (a new ``robot.plot`` and a screenshot per frame).
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

from ._timing import median_us, row


def run(quick: bool = False) -> None:
    try:
        from frames.viz.plot import check_opengl, screenshot

        check_opengl()
        from kinematics import ur
        from kinematics.viz.plot import animate
        from kinematics.viz.viewer import Viewer
    except Exception as exc:  # no pyvista or no OpenGL: say so, do not fail the other suites
        print(f"\npictures: not available ({exc})")
        return
    r = ur.model("ur5e")
    home = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
    n = 10 if quick else 40
    traj = np.linspace(home, home + np.array([1.2, 0.5, -0.6, 0.3, 0.4, 0.0]), n)
    print(f"\npictures: UR5e, {n} frames at 800x600, off screen (s, best of 2)")
    row("path", "wall s", "frames/s")
    with tempfile.TemporaryDirectory() as d:
        animate(r, traj[:2], os.path.join(d, "warm.gif"))  # imports and first-render set-up
        cases = [("animate -> GIF", ".gif"), ("animate -> MP4", ".mp4")]
        for name, ext in cases:
            best = np.inf
            for _ in range(2):
                t = time.perf_counter()
                try:
                    animate(r, traj, os.path.join(d, "a" + ext), window_size=(800, 600))
                except Exception as exc:
                    print(f"  {name:<44}not available ({exc})")
                    break
                best = min(best, time.perf_counter() - t)
            if np.isfinite(best):
                row(name, f"{best:.2f}", f"{n / best:.1f}")
        t = time.perf_counter()
        for q in traj:  # what a user writes without animate: a new plotter per frame
            pl = r.plot(q, off_screen=True, window_size=(800, 600), labels=False)
            screenshot(pl, os.path.join(d, "f.png"))
            pl.close()
        naive = time.perf_counter() - t
        row("new robot.plot + screenshot per frame", f"{naive:.2f}", f"{n / naive:.1f}")
    v = Viewer(r, home, off_screen=True, window_size=(800, 600))
    k = [0]

    def step():
        k[0] += 1
        v.set_joint(0, 0.01 * (k[0] % 100))
        v.plotter.render()
        v.plotter.screenshot(return_img=True)  # the pixels read back: the render has really finished

    row("viewer: one slider step to pixels", f"{median_us(step, 50) / 1e3:.1f} ms")
    v.plotter.close()
