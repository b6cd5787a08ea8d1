"""What a robot builder returns: a frame tree with joints, the base and tool frames, the joint order.

Builders (:mod:`kinematics.io.dh`, :mod:`kinematics.io.urdf`) produce this plain data;
:class:`kinematics.Robot` wraps it. So no builder imports the robot class.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from frames import FrameTree

__all__ = ["RobotDescription"]


@dataclass
class RobotDescription:
    """A robot model as data.

    Attributes
    ----------
    tree : FrameTree
        Frames and joints (each edge ``pose @ joint.transform(q)``).
    base, tool : str
        The frame poses are expressed in, and the default frame of FK.
    joint_names : list of str
        The order of the entries of ``q``.
    name : str
        A label for messages.
    notes : list of str
        How the builder chose what the source did not say (e.g. which leaf is the tool).
    visuals : list of kinematics.viz.visuals.Visual
        What the links look like (a URDF's ``<visual>`` elements); empty for DH models.
    source_dir : str or None
        The folder of the source file, against which mesh file names are resolved.

    Attributes
    ----------
    tree : FrameTree
    base, tool : str
    joint_names : list[str]
    name : str
    notes : list[str]
    visuals : list[Any]
    source_dir : str, optional
    """

    tree: FrameTree
    base: str
    tool: str
    joint_names: list[str]
    name: str = "robot"
    notes: list[str] = field(default_factory=list)
    visuals: list[Any] = field(default_factory=list)
    source_dir: str | None = None
