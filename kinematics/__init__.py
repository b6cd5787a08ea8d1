"""kinematics: joints, robot models (Universal Robots built in), forward and inverse kinematics.

A :class:`Robot` is built once (a frame tree with joints); evaluate it at joint
arrays ``q`` of shape ``(..., dof)``.
"""

from . import ur
from .errors import JointValueError, KinematicsError, ModelError, URDFError
from .ik import IKResult
from .joints import Fixed, Joint, Prismatic, Revolute
from .robot import Robot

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
