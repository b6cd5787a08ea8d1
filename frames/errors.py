"""Errors raised by framekin. Every one is a :class:`FrameError`."""
from __future__ import annotations

import difflib
from collections.abc import Iterable


class FrameError(Exception):
    """Base class of every framekin error."""


class UnknownFrameError(FrameError, KeyError):
    """A frame name that is not in the tree; the message lists the closest names."""

    def __init__(self, name: str, known: Iterable[str] = ()) -> None:
        self.name = name
        close = difflib.get_close_matches(str(name), list(known), n=3, cutoff=0.5)
        hint = f"; closest: {', '.join(repr(c) for c in close)}" if close else ""
        super().__init__(f"unknown frame {name!r}{hint}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class DuplicateFrameError(FrameError, ValueError):
    """A frame name that is already in the tree."""


class CycleError(FrameError, ValueError):
    """An edit that would make a frame its own ancestor."""


class InvalidTransformError(FrameError, ValueError):
    """A matrix, vector or angle that is malformed: shape, NaN, not orthonormal, zero length."""


class UnknownJointError(FrameError, KeyError):
    """A joint name that no edge of the tree carries."""

    def __init__(self, name: str, known: Iterable[str] = ()) -> None:
        self.name = name
        close = difflib.get_close_matches(str(name), list(known), n=3, cutoff=0.5)
        hint = f"; closest: {', '.join(repr(c) for c in close)}" if close else ""
        super().__init__(f"unknown joint {name!r}{hint}")

    def __str__(self) -> str:
        return str(self.args[0])


class FrameFileError(FrameError, ValueError):
    """A tree file or dictionary that is corrupt, truncated or of the wrong form."""
