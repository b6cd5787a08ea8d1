"""The pyvista module, the OpenGL check and the axis colours: what every picture module shares.

Kept apart from :mod:`frames.viz.plot` so that the scene and label helpers can use it without
importing the drawing functions (no import circle).
"""

from __future__ import annotations

import ctypes.util

import numpy as np

from frames.errors import FrameError

__all__ = ["AXIS_COLORS", "RenderingUnavailable", "pyvista_module", "check_opengl", "quiet_vtk", "world_to_display"]

AXIS_COLORS = ((230, 40, 40), (40, 200, 40), (40, 80, 240))  # x red, y green, z blue (RGB)


class RenderingUnavailable(FrameError, RuntimeError):
    """pyvista is missing or no OpenGL library can be found for off-screen rendering."""


def pyvista_module():
    """The pyvista module, or :class:`RenderingUnavailable` saying how to install it."""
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
        "Install one: apt-get install libegl1 libgl1-mesa-dri (Debian/Ubuntu)"
    )


def quiet_vtk() -> None:
    # Off screen, VTK still probes for an X display and logs "bad X server connection" to the
    # terminal; only errors are worth showing there.
    try:
        from vtkmodules.vtkCommonCore import vtkLogger, vtkObject
    except ImportError:  # pragma: no cover - pyvista always brings vtk
        return
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    vtkObject.GlobalWarningDisplayOff()


def world_to_display(renderer, points) -> np.ndarray:
    """Display coordinates ``(n, 3)`` (x, y in pixels from the lower left, and depth) of world points.

    Parameters
    ----------
    renderer : vtkRenderer
    points : array_like, shape (n, 3)

    Returns
    -------
    ndarray, shape (n, 3)
    """
    P = np.asarray(points, float).reshape(-1, 3)
    out = np.empty((len(P), 3))
    for i, (x, y, z) in enumerate(P.tolist()):
        renderer.SetWorldPoint(x, y, z, 1.0)
        renderer.WorldToDisplay()
        out[i] = renderer.GetDisplayPoint()
    return out
