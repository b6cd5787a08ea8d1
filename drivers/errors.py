"""Errors of the driver layer (all are :class:`frames.FramekinError`)."""

from __future__ import annotations

from frames.errors import FramekinError


class DriverError(FramekinError):
    """Base class of driver errors."""


class DriverConnectionError(DriverError, ConnectionError):
    """The robot (or emulator) could not be reached, stopped answering, or dropped the connection."""


class DriverDataError(DriverError, ValueError):
    """A value read from the robot is malformed: NaN, wrong length, stale."""


class MissingDependencyError(DriverError, ImportError):
    """An optional package is not installed; the message says what to install."""
