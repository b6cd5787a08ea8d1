"""Old import path of :mod:`kinematics.io.urdf` (kept working)."""

from kinematics.io.urdf import *  # noqa: F403
from kinematics.io.urdf import __all__  # noqa: F401
