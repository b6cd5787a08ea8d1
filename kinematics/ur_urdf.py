"""Old import path of :mod:`kinematics.ur.ros_urdf` (kept working)."""

from kinematics.ur.ros_urdf import *  # noqa: F403
from kinematics.ur.ros_urdf import __all__  # noqa: F401
