"""kinematics.ur: Universal Robots arms. The catalog (:mod:`kinematics.ur.catalog`: ``model``,
``models``, DH tables, calibration files), the arm class (:mod:`kinematics.ur.robot`), the analytic
IK (:mod:`kinematics.ur.analytic_ik`, as ``ur.ik``) and UR's ROS description as URDF
(:mod:`kinematics.ur.ros_urdf`).
"""

from kinematics.ur.catalog import *  # noqa: F403
from kinematics.ur.catalog import __all__  # noqa: F401
