"""Old import path of :mod:`kinematics.io.dh` (kept working)."""

from kinematics.io.dh import *  # noqa: F403
from kinematics.io.dh import __all__  # noqa: F401
