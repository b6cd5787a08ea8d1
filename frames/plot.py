"""Old import path of :mod:`frames.viz.plot` (kept working)."""

from frames.viz.plot import *  # noqa: F403
from frames.viz.plot import __all__  # noqa: F401
