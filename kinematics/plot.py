"""Old import path of :mod:`kinematics.viz.plot` (kept working)."""

from kinematics.viz.plot import *  # noqa: F403
from kinematics.viz.plot import __all__  # noqa: F401
