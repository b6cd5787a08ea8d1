"""Errors of the kinematics layer (all are :class:`frames.FramekinError`)."""

from __future__ import annotations

from frames.errors import FramekinError


class KinematicsError(FramekinError):
    """Base class of kinematics errors."""


class JointValueError(KinematicsError, ValueError):
    """Joint values of the wrong shape, NaN, or outside the limits where limits are enforced."""


class URDFError(KinematicsError, ValueError):
    """A URDF document that cannot be turned into a robot; the message names the element and line."""


class ModelError(KinematicsError, KeyError):
    """An unknown catalog model name or a malformed model description."""

    def __str__(self) -> str:
        return str(self.args[0])
