"""Errors raised by framekin: one root, :class:`FramekinError`, and a branch per layer
(:class:`FrameError` here, ``kinematics.KinematicsError``, ``drivers.DriverError``); each error is
also the built-in it behaves like (``UnknownFrameError`` a KeyError, ``InvalidTransformError`` a
ValueError, ``LookupTimeoutError`` a TimeoutError, ...)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class FramekinError(Exception):
    """Base class of every framekin error: ``except FramekinError`` catches all of them."""


class FrameError(FramekinError):
    """Base class of the errors of frames (geometry, trees, time)."""


class _UnknownName(FrameError, KeyError):
    """A name that is not there; the message lists the closest known names."""

    kind = "name"

    def __init__(self, name: str, known: Iterable[str] = ()) -> None:
        self.name = name
        close = difflib.get_close_matches(str(name), list(known), n=3, cutoff=0.5)
        hint = f"; closest: {', '.join(repr(c) for c in close)}" if close else ""
        super().__init__(f"unknown {self.kind} {name!r}{hint}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class UnknownFrameError(_UnknownName):
    """A frame name that is not in the tree; the message lists the closest names."""

    kind = "frame"


class DuplicateFrameError(FrameError, ValueError):
    """A frame name that is already in the tree."""


class CycleError(FrameError, ValueError):
    """An edit that would make a frame its own ancestor."""


class InvalidTransformError(FrameError, ValueError):
    """A matrix, vector or angle that is malformed: shape, NaN, not orthonormal, zero length."""


class UnknownJointError(_UnknownName):
    """A joint name that no edge of the tree carries."""

    kind = "joint"


class FrameFileError(FrameError, ValueError):
    """A tree file or dictionary that is corrupt, truncated or of the wrong form."""


class ConnectivityError(FrameError, LookupError):
    """Both frames exist but no chain of transforms joins them (at the requested time)."""


class ExtrapolationError(FrameError, ValueError):
    """A lookup before the first or after the last sample of an edge (or between none).

    ``direction`` is ``"past"`` or ``"future"``; the message gives the requested time
    and the span of the data.
    """

    def __init__(self, message: str, direction: str) -> None:
        super().__init__(message)
        self.direction = direction


class LookupTimeoutError(FrameError, TimeoutError):
    """``wait_for`` ran out of time before the transform became available."""


class InvalidTimeError(InvalidTransformError):
    """A stamp, lookup time or timeout that is not a finite number of seconds in range (a bool, NaN,
    an infinity, beyond what int64 nanoseconds hold); also a ValueError."""
