"""kinematics: joints, robot models (Universal Robots built in), forward and inverse kinematics.

A :class:`Robot` is built once (a frame tree with joints); evaluate it at joint
arrays ``q`` of shape ``(..., dof)``.
"""

from kinematics import ur
from kinematics.errors import JointValueError, KinematicsError, ModelError, URDFError
from kinematics.ik import IKResult
from kinematics.joints import Fixed, Joint, Prismatic, Revolute
from kinematics.robot import Robot

__all__ = [
    "Robot",
    "Joint",
    "Revolute",
    "Prismatic",
    "Fixed",
    "ur",
    "IKResult",
    "KinematicsError",
    "JointValueError",
    "URDFError",
    "ModelError",
]
