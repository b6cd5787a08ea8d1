"""frames.viz: pyvista pictures of frames (triads, trees, points, paths through time); pyvista is
imported only when a picture is made (extra ``viz``).

``frames.viz.plot`` holds the plotter, triads, screenshots and the tree pictures, ``labels`` the
on-screen labels, ``scene`` the framing of a scene (camera, floor grid), ``render`` pyvista's
import and the off-screen checks.
"""

from frames.viz.plot import *  # noqa: F403
from frames.viz.plot import __all__  # noqa: F401
